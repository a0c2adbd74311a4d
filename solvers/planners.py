"""The formulations of problem P1 as planners of the method registry.

``mst-socp`` (:class:`MSTSOCPPlanner`), ``misocp`` (:class:`MISOCPPlanner`) and ``nlp``
(:class:`NLPPlanner`) adapt :mod:`solvers.tree_socp`, :mod:`solvers.misocp` and
:mod:`solvers.nlp` to :class:`usnet_opt.methods.base.Planner`, so that
``usnet-opt plan --method misocp --time-limit 60 --json`` and the simulator can use them. Each
plan carries the solver's typed account (``plan.solver``, a
:class:`usnet_opt.methods.base.SolverOutcome`: status, objective, proven lower bound, gap,
backend and the formulation's facts); the plan itself is re-checked by ``Planner.plan``. They
are registered with the core through the ``usnet_opt.methods`` entry-point group
(``pyproject.toml``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from usnet_opt._validation import check_int, check_positive
from usnet_opt.errors import InvalidParameterError, SolverError, parameter_message
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import Planner, Proposal

from solvers.result import SolverResult
from solvers.tree_socp import DEFAULT_TIME_BUDGET_S

if TYPE_CHECKING:
    from solvers.misocp.options import MisocpOptions

__all__ = ["MSTSOCPPlanner", "MISOCPPlanner", "NLPPlanner"]


def _proposal(result: SolverResult, name: str) -> Proposal:
    if result.targets is None:
        raise SolverError(f"The {name} planner produced no plan (status {result.status.value}): {result.log[-500:]}")
    return Proposal(result.targets, {}, result)


class MSTSOCPPlanner(Planner):
    """Tree SOCP on the Euclidean MST (and, with ``improve``, the improvement heuristic).

    Parameters
    ----------
    improve : bool
        Run :func:`solvers.tree_socp.improved_tree_socp` instead of the plain MST plan.
    max_rounds : int
        Rounds of the heuristic.
    time_limit : float
        Seconds for the heuristic (> 0; :data:`solvers.tree_socp.DEFAULT_TIME_BUDGET_S` by
        default). It then returns its best plan with the gap it reached.
    """

    name: ClassVar[str] = "mst-socp"
    label: ClassVar[str] = "MST-SOCP"
    colour: ClassVar[str] = "#000000"
    display_order: ClassVar[int] = 100
    information_used: ClassVar[str] = "global positions of the remaining UAVs"

    def __init__(self, *, improve: bool = False, max_rounds: int = 10, time_limit: float = DEFAULT_TIME_BUDGET_S) -> None:
        self.improve = bool(improve)
        self.max_rounds = check_int(max_rounds, "max_rounds", "MSTSOCPPlanner", minimum=0)
        self.time_limit = check_positive(time_limit, "time_limit", "MSTSOCPPlanner")

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "improve": self.improve, "max_rounds": self.max_rounds, "time_limit": self.time_limit}

    def _targets(self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> Proposal:
        from solvers.tree_socp import improved_tree_socp, mst_socp

        if self.improve:
            result = improved_tree_socp(
                positions, link_model=link_model, max_rounds=self.max_rounds, time_limit=self.time_limit
            )
        else:
            result = mst_socp(positions, link_model=link_model)
        return _proposal(result, self.name)


class MISOCPPlanner(Planner):
    """The exact MISOCP solved by SCIP (:func:`solvers.misocp.solve_misocp`).

    Parameters
    ----------
    options : MisocpOptions, optional
        Every setting of the solve (:class:`solvers.misocp.MisocpOptions`); its defaults when
        omitted.
    **option_fields
        Fields of :class:`solvers.misocp.MisocpOptions` that replace those of ``options``:
        ``time_limit`` (seconds, > 0), ``gap_limit``, ``prune``, ``warm_start``,
        ``tree_search`` (share of the time for the tree branch and bound, 0: SCIP only), and
        every other one (``connectivity``, ``cuts``, ``bisection``, ``workers``, ...), so that
        ``usnet-opt plan --method misocp --option connectivity=cuts`` reaches the solver.

    Raises
    ------
    InvalidParameterError
        An unknown option name or a bad value, naming the option.

    Examples
    --------
    >>> planner = MISOCPPlanner(time_limit=20, tree_search=0)
    >>> planner.describe()["time_limit"], planner.describe()["connectivity"]
    (20.0, 'single-flow')
    """

    name: ClassVar[str] = "misocp"
    label: ClassVar[str] = "MISOCP"
    colour: ClassVar[str] = "#bcbd22"
    display_order: ClassVar[int] = 110
    information_used: ClassVar[str] = "global positions of the remaining UAVs"

    def __init__(self, *, options: MisocpOptions | None = None, **option_fields: Any) -> None:
        from solvers.misocp.solve import resolve_options

        self.options = resolve_options(options, option_fields)
        if self.options.scip_parameters:
            from solvers.misocp.scip_bridge import check_scip_params

            # Here, not at the solve: a bad name is refused in the words of the option that gave it.
            check_scip_params(self.options.scip_parameters)

    def describe(self) -> dict[str, Any]:
        """Name, kind and the whole :meth:`MisocpOptions.to_dict`."""
        return {**super().describe(), **self.options.to_dict()}

    def _targets(self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> Proposal:
        from solvers.misocp import solve_misocp

        result = solve_misocp(positions, link_model=link_model, options=self.options)
        return _proposal(result, self.name)


class NLPPlanner(Planner):
    """CasADi NLP: IPOPT on the improved tree with the exact CLEC, or Bonmin on the MINLP.

    Parameters
    ----------
    solver : {"ipopt", "bonmin"}
    time_limit : float
        Seconds (> 0).
    """

    name: ClassVar[str] = "nlp"
    label: ClassVar[str] = "NLP"
    colour: ClassVar[str] = "#e377c2"
    display_order: ClassVar[int] = 120
    information_used: ClassVar[str] = "global positions of the remaining UAVs"

    def __init__(self, *, solver: str = "ipopt", time_limit: float = 60.0) -> None:
        if solver not in ("ipopt", "bonmin"):
            raise InvalidParameterError(parameter_message("solver", "NLPPlanner", "'ipopt' or 'bonmin'", solver))
        self.solver = solver
        self.time_limit = check_positive(time_limit, "time_limit", "NLPPlanner")

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "solver": self.solver, "time_limit": self.time_limit}

    def _targets(self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> Proposal:
        from solvers.nlp import solve_minlp, solve_nlp

        if self.solver == "bonmin":
            result = solve_minlp(positions, link_model=link_model, time_limit=self.time_limit)
        else:
            result = solve_nlp(positions, link_model=link_model, time_limit=self.time_limit)
        return _proposal(result, self.name)
