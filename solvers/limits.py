"""The physical limit of recovery: a certified bracket on the best possible recovery time.

With speed v per step, a UAV has moved at most v t by step t, so a configuration that is
connected at step t is a plan of problem P1 with J_s <= v t: no method can reconnect before
step ``ceil(J_s* / v)``, and a certified lower bound L <= J_s* gives the earliest step
``ceil(L / v)``. Flying every UAV straight to a certified connected plan of J_s = U, each at
speed v, puts every UAV on its target by step ``ceil(U / v)``, so the best method reconnects no
later than that. The two give :class:`LimitBracket`: steps in the toolkit's convention (the
first step t >= 1 after the moves at which the swarm is one cluster, as
``SimulationResult.steps_to_connect``; 0 when the destruction did not disconnect it).

Both sides are certified: the lower bound by :mod:`solvers.bounds` or by the exact solve's
proof, the plan by the core graph code's connectivity re-check (:func:`usnet_opt.methods.base.checked_plan`).

Examples
--------
>>> import numpy as np
>>> bracket = certified_limit(np.array([[0.0, 0, 0], [200, 0, 0], [400, 0, 0]]), time_limit=5, workers=1)
>>> round(bracket.lower_bound_m, 6), round(bracket.plan_J_s_m, 3), bracket.steps(1.0)
(80.0, 80.0, (80, 81))
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from usnet_opt._validation import as_positions, check_int, check_positive
from usnet_opt.errors import InvalidParameterError, SolverError, TooFewUAVsError, parameter_message
from usnet_opt.graph import is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

from solvers.result import relative_gap

__all__ = ["LimitBracket", "recovery_steps", "certified_limit"]


def recovery_steps(lower_bound_m: float, plan_J_s_m: float, speed_m_per_step: float) -> tuple[int, int]:
    """The bracket [earliest, latest] on the best possible recovery step at ``speed_m_per_step``.

    ``earliest = ceil(L / v)`` (0 when L = 0) and ``latest = ceil(U / v)``; a tolerance of 1e-9
    steps keeps a plan that lands exactly on a whole step from being pushed to the next.

    Raises
    ------
    InvalidParameterError
        For a speed that is not positive or a bound above the plan.

    Examples
    --------
    >>> recovery_steps(27.99, 28.5, 1.0)
    (28, 29)
    >>> recovery_steps(0.0, 0.0, 2.0)
    (0, 0)
    """
    speed = check_positive(speed_m_per_step, "speed_m_per_step", "recovery_steps")
    if not (math.isfinite(lower_bound_m) and math.isfinite(plan_J_s_m)) or lower_bound_m > plan_J_s_m + 1e-9:
        raise InvalidParameterError(parameter_message(
            "lower_bound_m", "recovery_steps", f"a finite bound at most the plan's J_s ({plan_J_s_m})", lower_bound_m))
    return (max(0, math.ceil(lower_bound_m / speed - 1e-9)), max(0, math.ceil(plan_J_s_m / speed - 1e-9)))


@dataclass(frozen=True)
class LimitBracket:
    """A certified lower bound and a certified plan of P1 for one instance.

    Attributes
    ----------
    lower_bound_m : float
        Proven: no plan has a smaller J_s.
    lower_bound_name : str
        Which argument proved it.
    plan_J_s_m : float
        J_s of ``targets``, recomputed from them.
    plan_name : str
        Which method found the plan.
    targets : ndarray (n, 3)
        The plan, re-checked connected.
    gap : float
        ``(plan - bound) / bound`` with SCIP's definition (:func:`solvers.result.relative_gap`).
    status : str
        ``optimal`` when the gap is at most 1e-4, else ``time_limit``.
    wall_time_s : float
    """

    lower_bound_m: float
    lower_bound_name: str
    plan_J_s_m: float
    plan_name: str
    targets: np.ndarray
    gap: float
    status: str
    wall_time_s: float

    def steps(self, speed_m_per_step: float) -> tuple[int, int]:
        """The bracket on the best possible recovery step at this speed (:func:`recovery_steps`)."""
        return recovery_steps(self.lower_bound_m, self.plan_J_s_m, speed_m_per_step)

    def to_dict(self, *, speed_m_per_step: float | None = None) -> dict[str, Any]:
        """JSON-ready copy without the targets; with a speed, the step bracket too."""
        out: dict[str, Any] = {
            "lower_bound_m": self.lower_bound_m, "lower_bound_name": self.lower_bound_name,
            "plan_J_s_m": self.plan_J_s_m, "plan_name": self.plan_name,
            "gap": self.gap if math.isfinite(self.gap) else None, "status": self.status,
            "wall_time_s": self.wall_time_s,
        }
        if speed_m_per_step is not None:
            earliest, latest = self.steps(speed_m_per_step)
            out.update(speed_m_per_step=float(speed_m_per_step), earliest_step=earliest, latest_step=latest)
        return out


#: Share of the time limit for the merges and ruins of the exact solve once its tree search
#: stalls (:class:`solvers.misocp.MisocpOptions` ``merges``; the solver's default is 0.2). Where
#: the tree search stalls, the remaining UAVs are sparse and the plan is far from the bound:
#: on the N = 1,000 benchmark's first 950-destroyed case the ruins took the plan from 340.9 to
#: 281.5 m in 35 s of one core (issue 29), while SCIP's proof round of a plan 60% above the bound
#: finishes nothing.
LIMIT_MERGES = 0.5

#: From this many remaining UAVs up, no MISOCP is built (SCIP's model of thousands of candidate
#: pairs does not finish a round in a minute, and its process took one of the two cores): the
#: heuristic plan, the ruins of one region at a time in both processes, and the tree search's
#: bound between them (:func:`_large_limit`). Every case of the N = 1,000 benchmark with more
#: UAVs left (D <= 550) is proven by the a-priori bound and the heuristic plan alone.
LARGE_SWARM = 400


def _ruins_worker(positions: np.ndarray, link_range: float, objective: float, targets: np.ndarray,
                  tree: list[tuple[int, int]], seconds: float, seed: int) -> tuple[float, np.ndarray, list] | None:
    """The second process of :func:`_large_limit`: the ruins of one region at a time from the same plan."""
    from solvers.merge_heuristic import LOCAL_REGION, ruin_and_recreate
    from solvers.tree_search import ForestOracle

    found = ruin_and_recreate(ForestOracle(positions, link_range), objective=objective, targets=targets, tree=tree,
                              seconds=seconds, seed=seed, region=LOCAL_REGION)
    return None if found.objective is None else (found.objective, found.positions, found.tree)


def _large_limit(positions: np.ndarray, link_model: LinkModel, deadline: float, seed: int, workers: int,
                 bound: float) -> tuple[float, np.ndarray, str, float, str | None]:
    """Plan and bound for a large remnant (:data:`LARGE_SWARM`): (J_s, targets, plan's part, bound, bound's name or None).

    The heuristic plan of the exact solve (:func:`solvers.misocp.solve.starting_plan`, at most
    10% of the time); with two workers a spawned process runs the ruins of one region at a time
    (:func:`solvers.merge_heuristic.ruin_and_recreate` with a region, another seed) from it for the rest of the time,
    while this one runs them for 40% of what is left, then the tree search of
    :mod:`solvers.tree_search` (its bound; 30%, and it stops after 10% without progress), then
    the ruins again until the deadline. The better plan of the two processes is returned.
    """
    from solvers.merge_heuristic import LOCAL_REGION, ruin_and_recreate
    from solvers.misocp.solve import starting_plan
    from solvers.tree_search import ForestOracle, tree_branch_and_bound

    link_range = float(link_model.range)
    heuristic = starting_plan(positions, link_model=link_model, lower_bound=bound,
                              time_limit=max(0.1 * (deadline - time.perf_counter()), 1e-3))
    objective, targets, source = float(heuristic.J_s_m), np.asarray(heuristic.targets), "tree-socp heuristic"
    tree = [tuple(int(v) for v in edge) for edge in heuristic.details.edges]
    if relative_gap(objective, bound) <= 1e-4:
        return objective, targets, source, bound, None
    helper = None
    if workers >= 2:
        import concurrent.futures
        import multiprocessing

        helper = concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"))
        future = helper.submit(_ruins_worker, positions, link_range, objective, targets, tree,
                               max(deadline - time.perf_counter() - 2.0, 1e-3), seed + 1)
    oracle = ForestOracle(positions, link_range)

    def ruins(seconds: float) -> None:
        nonlocal objective, targets, tree, source
        found = ruin_and_recreate(oracle, objective=objective, targets=targets, tree=tree, seconds=max(seconds, 1e-3),
                                  seed=seed, region=LOCAL_REGION)
        if found.objective is not None and found.objective < objective:
            objective, targets, tree, source = found.objective, found.positions, found.tree, "local ruins"

    ruins(0.4 * (deadline - time.perf_counter()))
    left = deadline - time.perf_counter()
    searched = tree_branch_and_bound(positions, link_range=link_range, upper_objective=objective,
                                     upper_positions=targets, upper_tree=tree, lower_bound=bound,
                                     time_limit=max(0.3 * left, 1e-3), stall_time=max(0.1 * left, 1e-3), oracle=oracle)
    name = "tree-search" if searched.lower_bound > bound else None
    bound = max(bound, searched.lower_bound)
    if searched.objective < objective:
        objective, targets, tree, source = searched.objective, searched.positions, searched.tree, "tree search"
    if relative_gap(objective, bound) > 1e-4:
        ruins(deadline - time.perf_counter() - (2.0 if helper is not None else 0.5))
    if helper is not None:
        try:
            other = future.result(timeout=max(deadline - time.perf_counter(), 0.0) + 5.0)
        except Exception:  # the helper's plan is advice: this process's plan stands
            other = None
        helper.shutdown(wait=False, cancel_futures=True)
        if other is not None and other[0] < objective:
            objective, targets, source = other[0], np.asarray(other[1]), "local ruins (second process)"
    return objective, targets, source, bound, name


def certified_limit(
    positions: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    time_limit: float = 60.0,
    seed: int = 0,
    workers: int | None = None,
) -> LimitBracket:
    """The certified bracket on J_s* for the remaining UAVs at ``positions``.

    The a-priori bounds of :mod:`solvers.bounds` (the cut, projection and star bounds), then the
    exact MISOCP (:func:`solvers.misocp.solve_misocp`: its tree search beside SCIP's rounds,
    and when the search stalls, the merges and ruins of :mod:`solvers.merge_heuristic` for
    :data:`LIMIT_MERGES` of the time) in the time left of ``time_limit``; the best proven
    bound and the best re-checked plan are kept.

    Parameters
    ----------
    positions : ndarray (n, 3)
        The remaining UAVs right after the destruction, n >= 2.
    link_model : LinkModel
    time_limit : float
        Seconds for the whole call, bounds included (> 0).
    seed : int
        Seed of the projection bound's directions and of the merges and ruins (>= 0).
    workers : int, optional
        Processes of the exact solve (its default: 2).

    Returns
    -------
    LimitBracket
        ``lower_bound_name`` names the a-priori bound or the part of the exact solve that proved
        the bound; ``plan_name`` is ``misocp/`` and the part that found the plan.

    Raises
    ------
    TooFewUAVsError
        With fewer than 2 UAVs.
    InvalidParameterError
        For bad positions, a time limit that is not positive or a negative seed.
    """
    from solvers.bounds import lower_bounds
    from solvers.misocp import solve_misocp
    from solvers.misocp.solve import resolve_options

    start = time.perf_counter()
    positions = as_positions(positions, "certified_limit")
    if positions.shape[0] < 2:
        raise TooFewUAVsError(parameter_message("positions", "certified_limit", "at least 2 UAVs", f"{positions.shape[0]} UAVs"))
    time_limit = check_positive(time_limit, "time_limit", "certified_limit")
    seed = check_int(seed, "seed", "certified_limit", minimum=0)
    if is_connected(positions, link_model):
        return LimitBracket(0.0, "connected", 0.0, "connected", positions.copy(), 0.0, "optimal",
                            time.perf_counter() - start)
    report = lower_bounds(positions, link_model=link_model, seed=seed)
    bound, bound_name = report.value, report.name
    if positions.shape[0] >= LARGE_SWARM:
        from solvers.misocp.parallel import parallel_workers

        objective, targets, source, proven, proven_name = _large_limit(
            positions, link_model, start + time_limit, seed, parallel_workers(workers), bound)
        if proven_name is not None and proven > bound:
            bound, bound_name = proven, proven_name
        return _bracket(positions, targets, link_model, bound, bound_name, f"large/{source}", start)
    fields: dict[str, Any] = {"time_limit": max(time_limit - (time.perf_counter() - start), 1e-3), "seed": seed,
                              "merges": LIMIT_MERGES}
    if workers is not None:
        fields["workers"] = workers
    result = solve_misocp(positions, link_model=link_model, options=resolve_options(None, fields))
    if result.targets is None:
        raise SolverError(f"certified_limit: the exact solve returned no plan (status {result.status}).")
    if result.certifies and result.lower_bound_m > bound:
        bound, bound_name = float(result.lower_bound_m), str(result.lower_bound_name or "misocp")
    plan_source = getattr(result.details, "plan_source", None) or "tree-socp heuristic"
    return _bracket(positions, np.asarray(result.targets, dtype=float), link_model, bound, bound_name,
                    f"misocp/{plan_source}", start)


def _bracket(positions: np.ndarray, targets: np.ndarray, link_model: LinkModel, bound: float, bound_name: str,
             plan_name: str, start: float) -> LimitBracket:
    """The bracket of a plan re-checked by the core graph code and a proven bound."""
    from usnet_opt.methods.base import checked_plan

    plan = checked_plan(positions, targets, method=plan_name, link_model=link_model, wall_time_s=0.0)
    if not plan.connected:
        raise SolverError(f"certified_limit: the plan of {plan_name} fails the connectivity re-check.")
    bound = min(bound, plan.J_s_m)  # rounding: a proof never exceeds the plan it brackets
    gap = relative_gap(plan.J_s_m, bound)
    return LimitBracket(float(bound), bound_name, float(plan.J_s_m), plan_name, plan.targets, gap,
                        "optimal" if gap <= 1e-4 else "time_limit", time.perf_counter() - start)
