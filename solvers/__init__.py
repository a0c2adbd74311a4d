"""Formulations of problem P1 (minimise the largest displacement that reconnects the swarm).

* :mod:`solvers.bounds` -- certified lower bounds, each with its proof;
* :mod:`solvers.tree_socp` -- the fixed-topology SOCP (Clarabel via cvxpy) and its heuristic;
* :mod:`solvers.misocp` -- the exact MISOCP (cvxpy model, SCIP) with pruning, warm start, gap;
* :mod:`solvers.nlp` -- CasADi/IPOPT with the exact CLEC, and Bonmin on the MINLP;
* :mod:`solvers.result` -- the shared result type and status enum;
* :mod:`solvers.planners` -- the registry adapters ``mst-socp``, ``misocp``, ``nlp``.

Submodules import their solvers lazily; importing this package is cheap.
"""

from __future__ import annotations

from solvers.result import SolverResult, Status

__all__ = ["SolverResult", "Status"]
