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
* :mod:`validation.experiments` -- one module per experiment: trials, trial function, ``Record``.

Builds on ``usnet_opt`` (and ``solvers``); nothing here is imported by ``usnet_opt`` at import time.
"""

from validation.properties import PropertyVerdict

__all__ = ["PropertyVerdict"]
