"""Exact mixed-integer SOCP of problem P1 (eq. optimization_single), built with cvxpy, solved by SCIP.

One idea per module, in the order a solve uses them:

* :mod:`solvers.misocp.options` -- :class:`MisocpOptions`, every setting as one frozen,
  validated object that travels whole (planner -> orchestrator -> rounds -> SCIP's process);
* :mod:`solvers.misocp.formulation` -- the model (edge choice plus flow- or cut-based spanning
  connectivity, pruning and big-M from the bounds) as :func:`build_misocp` and its
  :func:`recover_misocp` step (cvxpy's build/invert pair), with the warm-start vector;
* :mod:`solvers.misocp.scip_bridge` -- cvxpy's conic data loaded into PySCIPOpt, SCIP's
  parameters, log and bounds, and the one map of SCIP's statuses onto :class:`solvers.result.Status`;
* :mod:`solvers.misocp.plugins` -- the forest propagator and the cut constraint handler;
* :mod:`solvers.misocp.rounds` -- one SCIP round, and the bound-raising sequence of rounds;
* :mod:`solvers.misocp.parallel` -- SCIP's rounds in a spawned process beside the tree search;
* :mod:`solvers.misocp.solve` -- :func:`solve_misocp`, the orchestrator.

Use of the bounds (:mod:`solvers.bounds` and :mod:`solvers.tree_socp`): U is the J_s of the
improved tree-SOCP plan, LB the a-priori lower bound; pairs farther apart than R + 2U are
pruned, big-M is built on U, and the tree-SOCP plan is SCIP's starting solution. The chosen tree
is also re-solved by the tree SOCP ("polished"); the best of the polished plan, the raw SCIP plan
and the heuristic plan that passes the exact connectivity re-check is returned.

Examples
--------
>>> import numpy as np
>>> result = solve_misocp(np.array([[0, 0, 0], [200, 0, 0], [400, 0, 0.0]]), options=MisocpOptions(time_limit=10))
>>> result.status.value, round(result.J_s_m, 3), result.lower_bound_m <= result.J_s_m
('optimal', 80.0, True)
"""

from __future__ import annotations

from solvers.misocp.formulation import build_misocp, candidate_pairs, recover_misocp, tree_flow_values, warm_start_vector
from solvers.misocp.options import CONNECTIVITIES, CUTS, MisocpOptions
from solvers.misocp.scip_bridge import SCIP_DEFAULTS, SCIP_STATUS_MAP
from solvers.misocp.solve import solve_misocp

__all__ = [
    "MisocpOptions",
    "CONNECTIVITIES",
    "CUTS",
    "candidate_pairs",
    "build_misocp",
    "recover_misocp",
    "tree_flow_values",
    "warm_start_vector",
    "solve_misocp",
    "SCIP_DEFAULTS",
    "SCIP_STATUS_MAP",
]
