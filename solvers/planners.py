"""The formulations of problem P1 as planners of the method registry.

``mst-socp`` (:class:`MSTSOCPPlanner`), ``misocp`` (:class:`MISOCPPlanner`) and ``nlp``
(:class:`NLPPlanner`) adapt :mod:`solvers.tree_socp`, :mod:`solvers.misocp` and
:mod:`solvers.nlp` to :class:`usnet_opt.methods.base.Planner`, so that
``usnet-opt plan --method misocp --time-limit 60 --json`` and the simulator can use them. Each
plan's ``info`` carries ``status``, ``objective``, ``lower_bound``, ``gap``, ``solver`` (and the
formulation's own facts); the plan itself is re-checked by ``Planner.plan``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from usnet_opt._validation import check_in_range, check_int, check_positive
from usnet_opt.errors import InvalidParameterError, SolverError, parameter_message
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import Planner

from solvers.result import SolverResult

__all__ = ["MSTSOCPPlanner", "MISOCPPlanner", "NLPPlanner", "plan_info"]


def plan_info(result: SolverResult) -> dict[str, Any]:
    """The JSON-ready facts a planner reports (``status``, ``lower_bound``, ``gap``, ``solver``, ...)."""
    info = result.to_dict()
    # Targets and trees are large; the plan already holds the targets.
    for key in ("edges", "edge_duals", "scip_tree", "bonmin_tree"):
        info.pop(key, None)
    return info


def _targets_of(result: SolverResult, name: str) -> tuple[np.ndarray, dict[str, Any]]:
    if result.positions is None:
        raise SolverError(f"The {name} planner produced no plan (status {result.status.value}): {result.log[-500:]}")
    return result.positions, plan_info(result)


class MSTSOCPPlanner(Planner):
    """Tree SOCP on the Euclidean MST (and, with ``improve``, the improvement heuristic).

    Parameters
    ----------
    improve : bool
        Run :func:`solvers.tree_socp.improved_tree_socp` instead of the plain MST plan.
    max_rounds : int
        Rounds of the heuristic.
    time_limit : float
        Seconds for the heuristic (> 0).
    """

    name: ClassVar[str] = "mst-socp"
    information_used: ClassVar[str] = "global positions of the remaining UAVs"

    def __init__(self, *, improve: bool = False, max_rounds: int = 10, time_limit: float = 60.0) -> None:
        self.improve = bool(improve)
        self.max_rounds = check_int(max_rounds, "max_rounds", "MSTSOCPPlanner", minimum=0)
        self.time_limit = check_positive(time_limit, "time_limit", "MSTSOCPPlanner")

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "improve": self.improve, "max_rounds": self.max_rounds, "time_limit": self.time_limit}

    def _targets(self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> tuple[np.ndarray, dict[str, Any]]:
        from solvers.tree_socp import improved_tree_socp, mst_socp

        if self.improve:
            result = improved_tree_socp(
                positions, link_model=link_model, max_rounds=self.max_rounds, time_limit=self.time_limit
            )
        else:
            result = mst_socp(positions, link_model=link_model)
        return _targets_of(result, self.name)


class MISOCPPlanner(Planner):
    """The exact MISOCP solved by SCIP (:func:`solvers.misocp.solve_misocp`).

    Parameters
    ----------
    time_limit : float
        Seconds (> 0).
    gap_limit : float
        Relative gap at which SCIP stops.
    prune, warm_start : bool
    tree_search : float
        Share of the time limit for the tree branch and bound first (0: SCIP only); see
        :func:`solvers.misocp.solve_misocp`.
    """

    name: ClassVar[str] = "misocp"
    information_used: ClassVar[str] = "global positions of the remaining UAVs"

    def __init__(
        self,
        *,
        time_limit: float = 60.0,
        gap_limit: float = 1e-4,
        prune: bool = True,
        warm_start: bool = True,
        tree_search: float = 0.5,
    ) -> None:
        self.time_limit = check_positive(time_limit, "time_limit", "MISOCPPlanner")
        self.gap_limit = float(gap_limit)
        self.prune = bool(prune)
        self.warm_start = bool(warm_start)
        self.tree_search = check_in_range(tree_search, "tree_search", "MISOCPPlanner", 0.0, 0.95)

    def describe(self) -> dict[str, Any]:
        return {
            **super().describe(),
            "time_limit": self.time_limit,
            "gap_limit": self.gap_limit,
            "prune": self.prune,
            "tree_search": self.tree_search,
        }

    def _targets(self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> tuple[np.ndarray, dict[str, Any]]:
        from solvers.misocp import solve_misocp

        result = solve_misocp(
            positions,
            link_model=link_model,
            time_limit=self.time_limit,
            gap_limit=self.gap_limit,
            prune=self.prune,
            warm_start=self.warm_start,
            tree_search=self.tree_search,
        )
        return _targets_of(result, self.name)


class NLPPlanner(Planner):
    """CasADi NLP: IPOPT on the improved tree with the exact CLEC, or Bonmin on the MINLP.

    Parameters
    ----------
    solver : {"ipopt", "bonmin"}
    time_limit : float
        Seconds (> 0).
    """

    name: ClassVar[str] = "nlp"
    information_used: ClassVar[str] = "global positions of the remaining UAVs"

    def __init__(self, *, solver: str = "ipopt", time_limit: float = 60.0) -> None:
        if solver not in ("ipopt", "bonmin"):
            raise InvalidParameterError(parameter_message("solver", "NLPPlanner", "'ipopt' or 'bonmin'", solver))
        self.solver = solver
        self.time_limit = check_positive(time_limit, "time_limit", "NLPPlanner")

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "solver": self.solver, "time_limit": self.time_limit}

    def _targets(self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> tuple[np.ndarray, dict[str, Any]]:
        from solvers.nlp import solve_minlp, solve_nlp

        if self.solver == "bonmin":
            result = solve_minlp(positions, link_model=link_model, time_limit=self.time_limit)
        else:
            result = solve_nlp(positions, link_model=link_model, time_limit=self.time_limit)
        return _targets_of(result, self.name)
