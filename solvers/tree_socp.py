"""Fixed-topology relaxation of problem P1: a second-order cone program per spanning tree.

For a spanning tree T of the remaining UAVs, P1 restricted to "the links of T must hold" is

    min t  s.t.  ||x_i - p_i|| <= t  (all i),   ||x_i - x_j|| <= R'  ((i, j) in T),

a convex SOCP (solved by Clarabel through cvxpy). Any solution is a connected plan, so its value
is an upper bound on the optimum of P1 (eq. optimization_single). The Euclidean MST of the
current positions gives a fast plan (:func:`mst_socp`); :func:`improved_tree_socp` re-solves on
other trees built from the solution itself (its own MST, the MST of the midpoints between the
current and the planned positions) and keeps the best.

Tolerance. Interior-point solutions satisfy ||x_i - x_j|| <= R only up to the solver's tolerance
(about 1e-8 relative), so the model uses the slightly shrunk range
R' = R (1 - 1e-6) - min(1e-6, 1e-3 R) (:func:`shrunk_range`); the plan then passes the exact
re-check with the core graph code, at a cost of at most about 1e-4 m on J_s at R = 120 m.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from typing import Any, Callable

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

from usnet_opt._validation import as_positions, check_int, check_positive
from usnet_opt.errors import InvalidParameterError, SolverError, SolverUnavailableError, TooFewUAVsError
from usnet_opt.errors import parameter_message
from usnet_opt.graph import is_connected, minimum_spanning_tree_edges
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

from solvers.result import DETAILS_BY_FORMULATION, SolverResult, Status, TreeSocpDetails, finalize

__all__ = [
    "shrunk_range",
    "check_edges",
    "incidence_matrix",
    "build_tree_socp",
    "recover_tree_socp",
    "solve_tree_socp",
    "mst_socp",
    "improved_tree_socp",
    "connected_result",
    "closest_crossing_pairs",
    "DEFAULT_TIME_BUDGET_S",
]

#: Seconds the improvement heuristic may spend by default; it then returns its best plan and the
#: gap to the certified bound (a 199-UAV remnant took 29 s without a budget).
DEFAULT_TIME_BUDGET_S = 10.0


def shrunk_range(link_range: float) -> float:
    """R' = R (1 - 1e-6) - min(1e-6, 1e-3 R): the range used inside convex models (see module doc).

    Examples
    --------
    >>> round(shrunk_range(120.0), 7)
    119.999879
    """
    link_range = check_positive(link_range, "link_range", "shrunk_range")
    return link_range * (1.0 - 1e-6) - min(1e-6, 1e-3 * link_range)


def _require_positions(positions: np.ndarray, owner: str) -> np.ndarray:
    positions = as_positions(positions, owner)
    if positions.shape[0] < 2:
        raise TooFewUAVsError(parameter_message("positions", owner, "at least 2 UAVs", f"{positions.shape[0]} UAVs"))
    return positions


def check_edges(edges: Any, n: int, owner: str) -> np.ndarray:
    """Return ``edges`` as an (m, 2) int array of pairs that connect all n UAVs, or raise."""
    try:
        array = np.asarray(edges, dtype=int).reshape(-1, 2)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(parameter_message("edges", owner, "an (m, 2) array of UAV indices", edges)) from exc
    if array.size and (array.min() < 0 or array.max() >= n or np.any(array[:, 0] == array[:, 1])):
        raise InvalidParameterError(
            parameter_message("edges", owner, f"pairs of distinct indices in [0, {n})", "out-of-range or self pairs")
        )
    graph = sparse.coo_matrix((np.ones(len(array)), (array[:, 0], array[:, 1])), shape=(n, n))
    if csgraph.connected_components(graph, directed=False)[0] != 1:
        raise InvalidParameterError(
            parameter_message("edges", owner, "a set of pairs that connects every UAV", f"{len(array)} pairs that do not")
        )
    return array


def incidence_matrix(edges: np.ndarray, n: int) -> sparse.csr_matrix:
    """Edge-node incidence matrix E (m, n): (E X)_e = x_i - x_j for edge e = (i, j)."""
    m = len(edges)
    rows = np.concatenate([np.arange(m), np.arange(m)])
    cols = np.concatenate([edges[:, 0], edges[:, 1]])
    data = np.concatenate([np.ones(m), -np.ones(m)])
    return sparse.csr_matrix((data, (rows, cols)), shape=(m, n))


def build_tree_socp(positions: np.ndarray, edges: np.ndarray, *, link_range: float) -> tuple[Any, dict[str, Any]]:
    """Build the SOCP of a fixed topology (module doc) with cvxpy.

    The cone constraints are written directly as ``cvxpy.SOC`` with affine arguments, which
    compiles without auxiliary variables (about 10 ms for 190 UAVs).

    Returns
    -------
    (cvxpy.Problem, dict)
        The problem and what :func:`recover_tree_socp` needs (the variables).
    """
    import cvxpy as cp

    n = positions.shape[0]
    x = cp.Variable((n, 3), name="x")
    t = cp.Variable(name="t")
    radius = shrunk_range(link_range)
    constraints = [cp.SOC(t * np.ones(n), (x - positions).T, axis=0)]
    if len(edges):
        incidence = incidence_matrix(edges, n)
        constraints.append(cp.SOC(np.full(len(edges), radius), (incidence @ x).T, axis=0))
    problem = cp.Problem(cp.Minimize(t), constraints)
    return problem, {"x": x, "t": t, "edges": edges, "radius": radius, "constraints": constraints}


def recover_tree_socp(problem: Any, data: dict[str, Any]) -> np.ndarray | None:
    """Targets from a solved :func:`build_tree_socp` problem (None when there is no solution)."""
    value = data["x"].value
    return None if value is None else np.asarray(value, dtype=float)


def connected_result(positions: np.ndarray, *, link_model: LinkModel, formulation: str, start: float) -> SolverResult:
    """The trivial answer for an already connected swarm: stay put, J_s = 0, optimal."""
    return finalize(
        positions,
        positions.copy(),
        link_model=link_model,
        status=Status.OPTIMAL,
        lower_bound=0.0,
        gap=0.0,
        wall_time_s=time.perf_counter() - start,
        solver="none",
        formulation=formulation,
        log="already connected: no UAV needs to move",
        lower_bound_name="connected",
        details=DETAILS_BY_FORMULATION[formulation](),
    )


def _lower_bound(positions: np.ndarray, link_model: LinkModel, lower_bound: float | None) -> tuple[float, str]:
    if lower_bound is not None:
        return float(lower_bound), "given"
    from solvers.bounds import best_lower_bound

    return best_lower_bound(positions, link_model=link_model)


#: cvxpy's status word after a conic solve (Clarabel by default) onto the shared status; every
#: other word is an error. A fixed tree's optimum is only a feasible plan of P1 (:func:`finalize`
#: promotes it when the bound closes the gap), and "optimal_inaccurate" keeps its plan because
#: the plan is re-checked anyway.
_STATUS_MAP: dict[str, Status] = {"optimal": Status.FEASIBLE, "optimal_inaccurate": Status.FEASIBLE}


def _solve(problem: Any, solver: str) -> None:
    import cvxpy as cp

    if solver not in cp.installed_solvers():
        raise SolverUnavailableError(
            f"The solver {solver!r} is not installed for cvxpy (installed: {cp.installed_solvers()})."
        )
    try:
        with warnings.catch_warnings():
            # "Solution may be inaccurate": the status (optimal_inaccurate) is kept in the
            # result and the plan is re-checked anyway.
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver=solver)
    except cp.error.SolverError as exc:
        raise SolverError(f"{solver} failed on the tree SOCP: {exc}") from exc


def solve_tree_socp(
    positions: np.ndarray,
    edges: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    lower_bound: float | None = None,
    solver: str = "CLARABEL",
) -> SolverResult:
    """Solve the fixed-topology SOCP of P1 on ``edges`` (a connected spanning edge set).

    Parameters
    ----------
    positions : array (n, 3), n >= 2
    edges : array (m, 2)
        Pairs that must be linked at the end; must connect all UAVs.
    link_model : LinkModel
        Its ``range`` is R (shrunk by :func:`shrunk_range` inside the model).
    lower_bound : float, optional
        A certified lower bound on P1 (computed with :mod:`solvers.bounds` when omitted).
    solver : str
        A cvxpy conic solver (Clarabel by default).

    Returns
    -------
    SolverResult
        ``feasible`` (``optimal`` when the certified bound closes the gap to 1e-4).

    Raises
    ------
    TooFewUAVsError, InvalidPositionsError, InvalidParameterError, SolverUnavailableError
    """
    start = time.perf_counter()
    positions = _require_positions(positions, "solve_tree_socp")
    edges = check_edges(edges, positions.shape[0], "solve_tree_socp")
    bound, bound_name = _lower_bound(positions, link_model, lower_bound)
    problem, data = build_tree_socp(positions, edges, link_range=link_model.range)
    _solve(problem, solver)
    targets = recover_tree_socp(problem, data)
    status = _STATUS_MAP.get(problem.status, Status.ERROR)
    ok = status is not Status.ERROR
    duals = _edge_duals(data) if ok else None
    return finalize(
        positions,
        targets if ok else None,
        link_model=link_model,
        status=status,
        lower_bound=bound,
        wall_time_s=time.perf_counter() - start,
        solver=solver,
        formulation="tree-socp",
        log=f"{solver}: status={problem.status} iterations={problem.solver_stats.num_iters} "
        f"solve_time={problem.solver_stats.solve_time}",
        lower_bound_name=bound_name,
        details=TreeSocpDetails(
            solver_status=problem.status,
            edges=edges.tolist(),
            edge_duals=None if duals is None else duals.tolist(),
        ),
    )


def _edge_duals(data: dict[str, Any]) -> np.ndarray | None:
    # Multiplier of each link cone: how much J_s would drop per metre of extra range on that
    # tree edge; the heuristic tries to replace the edges with the largest ones.
    if len(data["constraints"]) < 2:
        return None
    dual = data["constraints"][1].dual_value
    if dual is None:
        return None
    return np.abs(np.asarray(dual[0] if isinstance(dual, (list, tuple)) else dual, dtype=float)).ravel()


def mst_socp(
    positions: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    lower_bound: float | None = None,
    solver: str = "CLARABEL",
) -> SolverResult:
    """The fast plan: the tree SOCP on a Euclidean MST of the current positions.

    An already connected swarm is returned unchanged (J_s = 0, optimal).

    Examples
    --------
    >>> result = mst_socp(np.array([[0, 0, 0], [200.0, 0, 0]]))
    >>> result.status.value, round(result.J_s_m, 3)
    ('optimal', 40.0)
    """
    start = time.perf_counter()
    positions = _require_positions(positions, "mst_socp")
    if is_connected(positions, link_model):
        return connected_result(positions, link_model=link_model, formulation="tree-socp", start=start)
    edges, _ = minimum_spanning_tree_edges(positions)
    result = solve_tree_socp(positions, edges, link_model=link_model, lower_bound=lower_bound, solver=solver)
    details = dataclasses.replace(result.details, tree="mst") if result.details is not None else None
    return result.replace(wall_time_s=time.perf_counter() - start, details=details)


def _tree_key(edges: np.ndarray) -> frozenset:
    return frozenset(map(tuple, np.sort(edges, axis=1).tolist()))


def closest_crossing_pairs(positions: np.ndarray, left: np.ndarray, right: np.ndarray, count: int) -> list[tuple[int, int]]:
    """The ``count`` closest pairs (i, j), i < j, with one end in ``left`` and one in ``right``.

    A KD-tree on the smaller side answers the k = ``count`` nearest points of it for each point
    of the other side: each of the ``count`` closest crossing pairs is among those (a pair
    outside its end's k nearest has k closer pairs), so no |left| x |right| array is built.

    Examples
    --------
    >>> points = np.array([[0, 0, 0], [1, 0, 0], [5, 0, 0], [7, 0, 0.0]])
    >>> closest_crossing_pairs(points, np.array([0, 1]), np.array([2, 3]), 2)
    [(1, 2), (0, 2)]
    """
    small, large = (left, right) if len(left) <= len(right) else (right, left)
    k = min(count, len(small))
    distances, nearest = cKDTree(positions[small]).query(positions[large], k=k)
    distances = np.asarray(distances).reshape(len(large), k)
    nearest = np.asarray(nearest).reshape(len(large), k)
    flat = np.argsort(distances, axis=None, kind="stable")[:count]
    rows, columns = np.unravel_index(flat, distances.shape)
    ends = zip(large[rows].tolist(), small[nearest[rows, columns]].tolist())
    return [(min(a, b), max(a, b)) for a, b in ends]


def _swap_candidates(
    positions: np.ndarray, plan: SolverResult, *, swaps: int, per_cut: int
) -> list[np.ndarray]:
    """Trees obtained from the plan's tree by replacing one of its most binding edges.

    Removing a tree edge splits the UAVs into two sides; the replacement is one of the
    ``per_cut`` closest crossing pairs, measured at the planned positions and at the current
    ones.
    """
    edges = np.asarray(plan.details.edges, dtype=int)
    duals = plan.details.edge_duals
    if duals is None or len(edges) == 0:
        return []
    n = positions.shape[0]
    order = np.argsort(np.asarray(duals))[::-1][:swaps]
    trees = []
    for index in order:
        if duals[index] <= 1e-9:
            break
        rest = np.delete(edges, index, axis=0)
        graph = sparse.coo_matrix((np.ones(len(rest)), (rest[:, 0], rest[:, 1])), shape=(n, n))
        _, side = csgraph.connected_components(graph, directed=False)
        left = np.flatnonzero(side == side[edges[index, 0]])
        right = np.flatnonzero(side != side[edges[index, 0]])
        chosen: set[tuple[int, int]] = set()
        removed = tuple(sorted(edges[index].tolist()))
        for anchor in (plan.targets, positions):
            for pair in closest_crossing_pairs(anchor, left, right, per_cut + 1):
                if pair != removed:
                    chosen.add(pair)
        for pair in sorted(chosen):
            trees.append(np.vstack([rest, np.array(pair)[None, :]]))
    return trees


def improved_tree_socp(
    positions: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    max_rounds: int = 10,
    swaps: int = 10,
    per_cut: int = 2,
    first_improvement: bool = False,
    time_limit: float | None = DEFAULT_TIME_BUDGET_S,
    lower_bound: float | None = None,
    solver: str = "CLARABEL",
    clock: Callable[[], float] = time.perf_counter,
) -> SolverResult:
    """Improvement heuristic: start from :func:`mst_socp`, then re-solve on neighbouring trees.

    Each round takes the best plan x so far (with tree T) and tries: the Euclidean MST of x
    (the links the plan wants to use), the MST of the midpoints (p + x) / 2, and, for each of
    the ``swaps`` edges of T with the largest cone multipliers (the binding links), the trees
    T - e + f for the ``per_cut`` closest pairs f across the cut that removing e opens (closest
    at the planned and at the current positions). Trees already solved are skipped; the first
    (or, without ``first_improvement``, the best) better candidate replaces x. The search stops after ``max_rounds`` rounds, after
    a round without improvement, when the certified lower bound is reached, or at
    ``time_limit`` seconds (checked between solves, so one solve may overrun it). The result
    is never worse than :func:`mst_socp`; its ``gap`` is the relative gap reached to the
    certified bound, and ``details.stopped_by`` says why the search ended (``"optimal"``,
    ``"no improvement"``, ``"max_rounds"`` or ``"time_limit"``).

    Parameters
    ----------
    positions : array (n, 3), n >= 2
    link_model : LinkModel
    max_rounds : int
        At most this many rounds (>= 0; 0 returns the MST plan).
    swaps, per_cut : int
        Edges tried per round, and replacements tried per edge and per anchor.
    first_improvement : bool
        Move to the first better tree of a round (candidates in the order above) instead of
        evaluating the whole round and taking the best.
    time_limit : float or None
        Seconds (> 0; :data:`DEFAULT_TIME_BUDGET_S` by default, None for no limit).
    lower_bound : float, optional
        A certified lower bound (computed when omitted).
    solver : str
    clock : callable, optional
        The seconds ``time_limit`` and ``wall_time_s`` are read on (``time.perf_counter`` by
        default; it is read before each candidate tree). A test gives a clock that ticks once
        per reading, so that the limit comes after a count of candidates on any machine.

    Examples
    --------
    >>> result = improved_tree_socp(np.array([[0, 0, 0], [200, 0, 0], [400, 0, 0.0]]), time_limit=5)
    >>> result.status.value, round(result.J_s_m, 3), result.details.stopped_by
    ('optimal', 80.0, 'optimal')
    """
    start = clock()
    positions = _require_positions(positions, "improved_tree_socp")
    max_rounds = check_int(max_rounds, "max_rounds", "improved_tree_socp", minimum=0)
    swaps = check_int(swaps, "swaps", "improved_tree_socp", minimum=0)
    per_cut = check_int(per_cut, "per_cut", "improved_tree_socp", minimum=1)
    if time_limit is not None:
        time_limit = check_positive(time_limit, "time_limit", "improved_tree_socp")
    if is_connected(positions, link_model):
        return connected_result(positions, link_model=link_model, formulation="tree-socp", start=start)
    bound, bound_name = _lower_bound(positions, link_model, lower_bound)
    best = mst_socp(positions, link_model=link_model, lower_bound=bound, solver=solver)
    if best.targets is None or not best.connected:
        return best
    first_objective = best.J_s_m
    seen = {_tree_key(np.asarray(best.details.edges))}
    rounds = solves = 0
    out_of_time = False
    stopped_by = "max_rounds"
    for rounds in range(1, max_rounds + 1):
        if best.status is Status.OPTIMAL:
            break
        candidates = [minimum_spanning_tree_edges(best.targets)[0]]
        candidates.append(minimum_spanning_tree_edges(0.5 * (best.targets + positions))[0])
        candidates += _swap_candidates(positions, best, swaps=swaps, per_cut=per_cut)
        round_best = best
        for edges in candidates:
            if time_limit is not None and clock() - start > time_limit:
                out_of_time = True
                break
            key = _tree_key(edges)
            if key in seen:
                continue
            seen.add(key)
            candidate = solve_tree_socp(positions, edges, link_model=link_model, lower_bound=bound, solver=solver)
            solves += 1
            if candidate.connected and candidate.J_s_m < round_best.J_s_m * (1.0 - 1e-9):
                round_best = candidate
                if first_improvement:
                    break
        improved = round_best is not best
        best = round_best
        if out_of_time:
            stopped_by = "time_limit"
            break
        if not improved:
            stopped_by = "no improvement"
            break
    if best.status is Status.OPTIMAL:
        stopped_by = "optimal"
    details = dataclasses.replace(
        best.details,
        tree="improved",
        stopped_by=stopped_by,
        time_limit_s=time_limit,
        rounds=rounds,
        extra_socp_solves=solves,
        mst_J_s_m=first_objective,
        improvement=(first_objective - best.J_s_m) / first_objective if first_objective > 0 else 0.0,
    )
    return best.replace(wall_time_s=clock() - start, lower_bound_name=bound_name, details=details)
