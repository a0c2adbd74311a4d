"""Formulations of problem P1 (minimise the largest displacement that reconnects the swarm).

* :mod:`solvers.bounds` -- certified lower bounds, each with its proof;
* :mod:`solvers.tree_socp` -- the fixed-topology SOCP (Clarabel via cvxpy) and its heuristic;
* :mod:`solvers.tree_search` -- branch and bound over spanning trees (tree SOCPs as bounds);
* :mod:`solvers.misocp` -- the exact MISOCP as a package: options, formulation (build/recover),
  the SCIP bridge and its plugins, the bound-raising rounds, the parallel SCIP member;
* :mod:`solvers.nlp` -- CasADi/IPOPT with the exact CLEC, and Bonmin on the MINLP;
* :mod:`solvers.result` -- builds the one result type and its status enum (defined in the core,
  :mod:`usnet_opt.methods.solver_result`, which a plan carries) and re-checks every plan;
* :mod:`solvers.planners` -- the planners ``mst-socp``, ``misocp``, ``nlp``, registered with the
  core through the ``usnet_opt.methods`` entry-point group.

Submodules import their solvers lazily; importing this package is cheap.
"""

from __future__ import annotations

from solvers.result import SolverResult, Status

__all__ = ["SolverResult", "Status"]
