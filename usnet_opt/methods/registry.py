"""The method registry: restoration methods by name.

Three sources, looked up in this order:

1. methods registered at run time with :func:`register_method` (tests, notebooks);
2. the core's own methods (CEN, GCO, CR-MGC, GCN-2017, HERO, SIDR, CSDS, CR-MGCM, CR-MGCM_glob,
   the MDSG repository's MDSG-GC, MDSG-APF and DEMD, and ML-DAGL);
3. the entry-point group ``usnet_opt.methods`` of every installed package: the ``solvers``
   package registers its planners there (``mst-socp``, ``misocp``, ``nlp``) and so can any
   third-party package, so that ``--method``, campaigns and reports find its methods.

Entries are lazy ("module:attribute" strings or entry points), so ``usnet_opt`` never imports
``solvers`` at import time, and torch is imported only when a GCN method is asked for.

Examples
--------
>>> from usnet_opt.methods.registry import get_method, method_style
>>> get_method("cen").name
'cen'
>>> method_style("crmgc").label
'CR-MGC'
"""

from __future__ import annotations

import importlib
from functools import lru_cache
from importlib.metadata import entry_points
from typing import Any, Callable, Union

from usnet_opt.errors import NoSuchMethodError
from usnet_opt.methods.base import MethodStyle, RestorationMethod

__all__ = [
    "ENTRY_POINT_GROUP",
    "register_method",
    "unregister_method",
    "get_method",
    "available_methods",
    "method_entry",
    "method_style",
]

#: The entry-point group through which installed packages add methods.
ENTRY_POINT_GROUP = "usnet_opt.methods"

Factory = Callable[..., RestorationMethod]
_Entry = Union[str, Factory]

_CORE: dict[str, str] = {
    "cen": "usnet_opt.methods.cen:CEN",
    "gco": "usnet_opt.methods.gco:GCOPlanner",
    "crmgc": "usnet_opt.methods.crmgc:CRMGC",
    "gcn2017": "usnet_opt.methods.gcn2017:GCN2017",
    "hero": "usnet_opt.methods.hero:HERO",
    "sidr": "usnet_opt.methods.sidr:SIDR",
    "csds": "usnet_opt.methods.csds:CSDS",
    "crmgcm": "usnet_opt.methods.crmgcm:CRMGCM",
    "crmgcm-glob": "usnet_opt.methods.crmgcm:CRMGCMGlobal",
    # The MDSG repository's methods (arXiv 2411.11342; issue 15).
    "mdsg-gc": "usnet_opt.methods.mdsg_gc:MDSGGC",
    "mdsg-apf": "usnet_opt.methods.mdsg_apf:MDSGAPF",
    "demd": "usnet_opt.methods.demd:DEMD",
    "morphica": "usnet_opt.methods.morphica:MORPHICA",  # MORPHICA's controller (issue 28)
    "ml-dagl": "usnet_opt.methods.ml_dagl:MLDAGL",  # ML-DAGL's bipartite GCN (issue 28)
}

_RUNTIME: dict[str, Factory | str] = {}


@lru_cache(maxsize=1)
def _installed() -> dict[str, str]:
    # Read once per process: the installed distributions do not change while it runs. Only the
    # "module:attribute" text is kept: the importlib_metadata backport (which dask installs) adds
    # a finder whose entry points are of its own class, so the objects themselves differ.
    found: dict[str, str] = {}
    for entry in entry_points(group=ENTRY_POINT_GROUP):
        found.setdefault(entry.name, entry.value)
    return found


def _entries() -> dict[str, _Entry]:
    return {**_installed(), **_CORE, **_RUNTIME}


def register_method(name: str, factory: str | Factory, *, replace: bool = False) -> None:
    """Register ``factory`` (a callable or a "module:attribute" string) under ``name``.

    Parameters
    ----------
    name : str
    factory : callable or str
    replace : bool
        Allow ``name`` to shadow a method that is already registered.

    Raises
    ------
    ValueError
        When ``name`` is taken and ``replace`` is False.

    See Also
    --------
    unregister_method : forget a method registered here.
    """
    if not replace and name in _entries():
        raise ValueError(
            f"The 'name' parameter of register_method must be a new method name. Got {name!r}, which is taken; "
            "pass replace=True to shadow it."
        )
    _RUNTIME[name] = factory


def unregister_method(name: str) -> None:
    """Forget a method registered with :func:`register_method` (the core's and installed
    packages' methods cannot be removed)."""
    if name not in _RUNTIME:
        raise NoSuchMethodError(
            f"The 'name' parameter of unregister_method must be a method registered at run time, one of "
            f"{sorted(_RUNTIME)}. Got {name!r} instead."
        )
    del _RUNTIME[name]


def _resolve(name: str, entry: _Entry) -> Factory:
    try:
        if isinstance(entry, str):
            module_name, _, attributes = entry.partition(":")
            found: Any = importlib.import_module(module_name.strip())
            for attribute in attributes.strip().split("."):
                found = getattr(found, attribute)
            return found
    except (ImportError, AttributeError, ValueError) as exc:
        raise NoSuchMethodError(f"The method {name!r} is registered but cannot be loaded: {exc}") from exc
    return entry


def method_entry(name: str) -> Factory:
    """Resolve the factory registered under ``name``.

    Raises
    ------
    NoSuchMethodError
        When no method has that name (the message lists them) or its module cannot be imported.
    """
    entries = _entries()
    try:
        entry = entries[name]
    except KeyError:
        raise NoSuchMethodError(
            f"The 'method' parameter must be one of {sorted(entries)}. Got {name!r} instead."
        ) from None
    return _resolve(name, entry)


def get_method(name: str, **options: Any) -> RestorationMethod:
    """Instantiate the method registered under ``name`` with keyword ``options``."""
    return method_entry(name)(**options)


def available_methods() -> list[str]:
    """Names of all registered methods (whether or not their module imports here)."""
    return sorted(_entries())


def method_style(name: str) -> MethodStyle:
    """How the reports show the method registered under ``name`` (label, colour, order).

    A factory that is not a :class:`RestorationMethod` class (a plain function) is shown under
    its registered name, in grey, after the others.
    """
    factory = method_entry(name)
    style = getattr(factory, "style", None)
    if isinstance(factory, type) and issubclass(factory, RestorationMethod) and callable(style):
        return style()
    return MethodStyle(label=name, colour=RestorationMethod.colour, order=RestorationMethod.display_order)
