"""validation: checks of the paper's claims against the toolkit.

* :mod:`validation.properties` -- property checks as plain functions returning a
  :class:`~validation.properties.PropertyVerdict` (usable from pytest, hypothesis and the
  claims ledger);
* :mod:`validation.strategies` -- hypothesis strategies for swarms, virtual graphs, signals and
  adversarial small graphs (needs the ``test`` extra; not imported here).

Builds on ``usnet_opt`` (and ``solvers``); nothing here is imported by ``usnet_opt`` at import time.
"""

from validation.properties import PropertyVerdict

__all__ = ["PropertyVerdict"]
