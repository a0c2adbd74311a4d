"""validation: checks of the paper's claims against the toolkit.

* :mod:`validation.properties` -- property checks as plain functions returning a
  :class:`~validation.properties.PropertyVerdict` (usable from pytest, hypothesis and the
  claims ledger);
* :mod:`validation.instances` -- plain builders of swarms and small graphs (no hypothesis), for
  the ledger and the strategies;
* :mod:`validation.strategies` -- hypothesis strategies for swarms, virtual graphs, signals and
  adversarial small graphs (needs the ``test`` extra; not imported here);
* :mod:`validation.claims` (with :mod:`validation.claim_helpers`) -- the ledger of the paper's
  claims, each with a verdict per setting and its evidence;
* :mod:`validation.gaps` -- every planner on every instance against the certified lower bound;
* :mod:`validation.check` -- :func:`~validation.check.check_plan`, one plan made anywhere re-checked
  and certified (a :class:`~validation.check.PlanCheck`; ``usnet-opt check`` on the command line);
* :mod:`validation.experiments` -- one module per experiment: trials, trial function, ``Record``.

Builds on ``usnet_opt`` (and ``solvers``); nothing here is imported by ``usnet_opt`` at import time.
"""

from typing import Any

__all__ = ["PropertyVerdict", "PlanCheck", "check_plan"]

#: Loaded on first use: the pytest plugin imports this package in every pytest run of the
#: environment, which must not pay for NumPy and SciPy until a check runs.
_LAZY = {"PropertyVerdict": "validation.properties", "PlanCheck": "validation.check", "check_plan": "validation.check"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'validation' has no attribute {name!r}")
