"""The method registry: restoration methods by name.

Entries are lazy ("module:attribute" strings) so that ``usnet_opt`` never imports ``solvers``
at import time, and so that torch is imported only when a GCN method is asked for.

Examples
--------
>>> from usnet_opt.methods.registry import get_method
>>> get_method("cen").name
'cen'
"""

from __future__ import annotations

import importlib
from typing import Any, Callable

from usnet_opt.errors import NoSuchMethodError
from usnet_opt.methods.base import RestorationMethod

__all__ = ["register_method", "get_method", "available_methods", "method_entry"]

_REGISTRY: dict[str, str | Callable[..., RestorationMethod]] = {
    "cen": "usnet_opt.methods.cen:CEN",
    "gco": "usnet_opt.methods.gco:GCOPlanner",
    "crmgc": "usnet_opt.methods.crmgc:CRMGC",
    "gcn2017": "usnet_opt.methods.gcn2017:GCN2017",
    "hero": "usnet_opt.methods.hero:HERO",
    "sidr": "usnet_opt.methods.sidr:SIDR",
    "csds": "usnet_opt.methods.csds:CSDS",
    "crmgcm": "usnet_opt.methods.crmgcm:CRMGCM",
    "crmgcm-glob": "usnet_opt.methods.crmgcm:CRMGCMGlobal",
    # Adapters over the optimisation formulations of the solvers package (resolved lazily).
    "mst-socp": "solvers.planners:MSTSOCPPlanner",
    "misocp": "solvers.planners:MISOCPPlanner",
    "nlp": "solvers.planners:NLPPlanner",
}


def register_method(name: str, factory: str | Callable[..., RestorationMethod]) -> None:
    """Register ``factory`` (a callable or a "module:attribute" string) under ``name``."""
    _REGISTRY[name] = factory


def method_entry(name: str) -> Callable[..., RestorationMethod]:
    """Resolve the factory registered under ``name``."""
    try:
        entry = _REGISTRY[name]
    except KeyError:
        raise NoSuchMethodError(
            f"The 'method' parameter of get_method must be one of {sorted(_REGISTRY)}. Got {name!r} instead."
        ) from None
    if isinstance(entry, str):
        module_name, attribute = entry.split(":")
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            raise NoSuchMethodError(
                f"The method {name!r} is registered but its module {module_name!r} is not available: {exc}"
            ) from exc
        entry = getattr(module, attribute)
    return entry


def get_method(name: str, **options: Any) -> RestorationMethod:
    """Instantiate the method registered under ``name`` with keyword ``options``."""
    return method_entry(name)(**options)


def available_methods() -> list[str]:
    """Names of all registered methods (whether or not their module imports here)."""
    return sorted(_REGISTRY)
