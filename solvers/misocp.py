"""Exact mixed-integer SOCP of problem P1 (eq. optimization_single), built with cvxpy, solved by SCIP.

Model (threshold link of range R; the CLEC of eq. (CL) through its range, see below)::

    min t
    s.t. ||x_i - p_i|| <= t                                  every UAV i
         ||x_i - x_j|| <= R' + M_ij (1 - y_ij)                every candidate pair (i, j)
         sum y = n - 1,  sum_{j} y_ij >= 1                    (spanning-tree size, no isolated UAV)
         f_a >= 0,  f_a <= (n - 1) y_e(a)                    arcs a of both directions
         out-flow - in-flow = n - 1 at UAV 0, = -1 elsewhere  (single-commodity flow)
         LB <= t <= U,  y binary

The flow sends one unit from UAV 0 to every other UAV along arcs of chosen pairs only, so the
chosen pairs connect all UAVs; with n - 1 of them they form a spanning tree, and any connected
final network contains one, so the model is exact for P1 with the links "distance <= R'".
(For a CLEC link model, R is the model's ``range``: the CLEC holds at every distance in
(0, range], so a plan whose tree links are within the range is connected under the CLEC.)

Options: ``connectivity="multi-flow"`` (one unit flow per UAV, tighter but n - 1 times larger)
and ``connectivity="cuts"`` (no flow; SCIP adds the cut inequalities sum_{delta(S)} y >= 1
lazily through a constraint handler, exactly separated on fractional points by a Gomory-Hu
tree). The two-hop inequalities 2t >= (d_ik - 2R')(y_ij + y_jk - 1) are on by default
(``cuts=("two-hop",)``; ``cuts=()`` is the earlier model).

Use of the bounds (:mod:`solvers.bounds` and :mod:`solvers.tree_socp`):

* U is the J_s of the improved tree-SOCP plan, LB the best certified lower bound;
* pruning: a pair with ||p_i - p_j|| > R + 2U cannot be linked by any plan with t <= U
  (||x_i - x_j|| >= ||p_i - p_j|| - 2t > R), so it is left out;
* big-M: ||x_i - x_j|| <= ||p_i - p_j|| + 2t <= d_ij + 2U, so M_ij = d_ij + 2U - R' makes the
  constraint void when y_ij = 0 and is the tightest such constant;
* the tree-SOCP plan is handed to SCIP as a starting solution.

cvxpy 1.9's SCIP interface builds the SCIP model inside ``solve_via_data`` without a way to add
a starting solution, and maps SCIP's ``timelimit`` to ``OPTIMAL_INACCURATE`` (which cvxpy
users read as optimal). So the problem is compiled by cvxpy (``Problem.get_problem_data``) and
its conic data are loaded into PySCIPOpt here exactly as cvxpy's interface does it (one
auxiliary variable per cone entry, ``sum s_k^2 <= s_0^2``); the time limit, the starting
solution, SCIP's status, primal and dual bounds and gap are then read from PySCIPOpt directly,
and the solution is mapped back through cvxpy's own inverse chain (``Problem.unpack_results``).

Tree search and SCIP (``tree_search=0.5``, ``workers=None``, the defaults). The branch and
bound over spanning trees of :mod:`solvers.tree_search` branches on which link crosses a cut and
bounds each node with the tree SOCP of its forced links, much tighter than the big-M relaxation;
on most instances it closes the gap by itself in a second or two (SCIP's answer is then not
needed and ``info["lower_bound_name"]`` is ``"tree-search"``). Where it stalls on a plateau of
equal bounds, SCIP's rounds below (with the forest propagator) are stronger. With two cores
(``workers=2``) both run side by side for the whole time limit, SCIP in a spawned process, each
stopping the other when it proves the optimum; the better plan and the higher bound are kept.
With one (``workers=1``) the tree search gets up to ``tree_search`` of the time (less when it has
not progressed for 10% of the limit) and SCIP's rounds start from its plan and bound.
``tree_search=0`` is the SCIP-only solve.

Forest propagator (``propagate=True``, the default). SCIP gets a propagator plugin that, at
every node, solves the tree SOCP of the links fixed to 1 (through the cached oracle of
:mod:`solvers.tree_search`): the node is cut off when that bound exceeds the round's upper
bound (or SCIP's incumbent), and a free pair is fixed to 0 when joining its two components
would, or when it would close a cycle. The model is unchanged; only SCIP's search is pruned.

Bound raising (``bisection=True``, the default). The big-M relaxation is weak (on 20-UAV
instances SCIP's dual bound hardly moves above the certified bound), but a model restricted to
t <= tau is much tighter: pairs farther apart than R + 2 tau are pruned and M is built on tau.
So :func:`solve_misocp`, after a short round (10% of the time) on the full model, runs rounds
on tau = LB + s (U - LB), s = 1/2 (halved, down to 1/8, after a round that times out without an
answer), until 75% of the time limit: SCIP proving the restricted model infeasible certifies
LB = tau (every plan with t <= tau would be a solution of it); a solution lowers U; a round's
dual bound D certifies min(D, tau) (plans with t <= tau have t >= D, the others t > tau).
Then the full model (t <= U, warm start) gets the remaining time. The reported gap is
relative_gap(U, LB), or SCIP's own gap of the final round when larger; each round's SCIP
status, bounds, gap and node count are listed in ``info["scip_rounds"]``.

Tolerance: R' is halfway between :func:`solvers.tree_socp.shrunk_range` (R) and R (about
R - 6e-5 m at R = 120 m). SCIP checks the cones in squared form, where the warm start's 1e-8 m
error of the tree SOCP would be amplified 2R times; the half-step keeps it strictly feasible.
The chosen tree is also re-solved by the tree SOCP ("polished"); the best of the polished plan,
the raw SCIP plan and the heuristic plan that passes the exact connectivity re-check is returned.
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
import time
from typing import Any

import numpy as np
from scipy import sparse
from scipy.spatial.distance import pdist

from usnet_opt._validation import as_positions, check_in_range, check_positive
from usnet_opt.errors import InvalidParameterError, SolverError, SolverUnavailableError, TooFewUAVsError
from usnet_opt.errors import parameter_message
from usnet_opt.graph import is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

from solvers.output_capture import captured_descriptor, read_text
from solvers.result import OPTIMALITY_GAP, SolverResult, Status, finalize, relative_gap
from solvers.tree_socp import connected_result, improved_tree_socp, shrunk_range, solve_tree_socp

#: Connectivity formulations of :func:`build_misocp`.
CONNECTIVITIES = ("cuts", "single-flow", "multi-flow")

__all__ = ["candidate_pairs", "build_misocp", "tree_flow_values", "warm_start_vector", "solve_misocp", "SCIP_DEFAULTS"]


def candidate_pairs(
    positions: np.ndarray, *, link_range: float, upper_bound: float, prune: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i < j) that a plan with J_s <= ``upper_bound`` could link, and their distances.

    With ``prune`` only pairs with d_ij <= R + 2U are kept (module doc); a relative slack of
    1e-9 keeps the pairs of the warm-start tree whose links are tight.
    """
    n = positions.shape[0]
    rows, cols = np.triu_indices(n, k=1)
    distances = pdist(positions)
    keep = np.ones(distances.shape, dtype=bool)
    if prune:
        keep = distances <= (link_range + 2.0 * upper_bound) * (1.0 + 1e-9) + 1e-9
    return np.column_stack([rows[keep], cols[keep]]), distances[keep]


def _two_hop_pairs(positions: np.ndarray, pairs: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index pairs (a, b) of candidate pairs sharing a UAV whose far ends are > 2R' apart."""
    n = positions.shape[0]
    incident: list[list[int]] = [[] for _ in range(n)]
    for index, (i, j) in enumerate(pairs.tolist()):
        incident[i].append(index)
        incident[j].append(index)
    rows_a, rows_b, gains = [], [], []
    for centre, edges in enumerate(incident):
        for position, a in enumerate(edges):
            far_a = pairs[a, 0] + pairs[a, 1] - centre
            for b in edges[position + 1 :]:
                far_b = pairs[b, 0] + pairs[b, 1] - centre
                gain = float(np.linalg.norm(positions[far_a] - positions[far_b])) - 2.0 * radius
                if gain > 0:
                    rows_a.append(a)
                    rows_b.append(b)
                    gains.append(gain)
    return np.array(rows_a, dtype=int), np.array(rows_b, dtype=int), np.array(gains)


def build_misocp(
    positions: np.ndarray,
    *,
    link_range: float,
    upper_bound: float,
    lower_bound: float = 0.0,
    prune: bool = True,
    connectivity: str = "single-flow",
    two_hop: bool = False,
    coupled_cones: bool = False,
) -> tuple[Any, dict[str, Any]]:
    """Build the MISOCP (module doc) with cvxpy.

    Parameters
    ----------
    positions : array (n, 3)
    link_range : float
        R (shrunk to R' inside).
    upper_bound : float
        U, the J_s of a known connected plan (used for pruning, big-M and t <= U).
    lower_bound : float
        A certified lower bound (t >= LB).
    prune : bool
        Leave out the pairs that no plan with t <= U can link.
    connectivity : {"single-flow", "multi-flow", "cuts"}
        How spanning connectivity is written: one flow of n - 1 units from UAV 0 with arc
        capacities (n - 1) y (compact, weak relaxation), or one unit flow per other UAV with
        capacities y (n - 1 times larger, much tighter relaxation: its projection on y is the
        cut relaxation of the spanning tree, every cut crossed by total weight >= 1), or no
        flow at all ("cuts"): the cut inequalities are then added lazily by a SCIP constraint
        handler (:func:`_attach_cut_handler`, attached by :func:`solve_misocp`'s rounds; the
        cvxpy problem alone lacks connectivity and is only a relaxation of P1).
    two_hop : bool
        Add the valid inequalities 2t >= (d_ik - 2R') (y_ij + y_jk - 1) for pairs sharing a UAV.
    coupled_cones : bool
        Add the valid cones ||x_i - x_j|| <= (1 - y) d_ij + y (2R' - d_ij) + 2t (see code).

    Returns
    -------
    (cvxpy.Problem, dict)
        The problem and its variables and candidate pairs.
    """
    import cvxpy as cp

    n = positions.shape[0]
    # Halfway between the tree SOCP's shrunk range and R: the warm start (tight at the shrunk
    # range up to Clarabel's ~1e-8) then satisfies the squared cones SCIP checks with margin,
    # and SCIP's own solutions (accurate to ~1e-8 m) still link under R.
    radius = 0.5 * (shrunk_range(link_range) + link_range)
    pairs, distances = candidate_pairs(positions, link_range=link_range, upper_bound=upper_bound, prune=prune)
    m = len(pairs)
    # Slack so that the warm start (feasible to solver tolerance) stays inside the bounds.
    upper = upper_bound * (1.0 + 1e-7) + 1e-7
    big_m = np.maximum(distances + 2.0 * upper - radius, 0.0) + 1e-6
    arange = np.arange(m)
    # Edge-node incidence: (E x)_e = x_i - x_j.
    incidence = sparse.csr_matrix(
        (np.r_[np.ones(m), -np.ones(m)], (np.r_[arange, arange], np.r_[pairs[:, 0], pairs[:, 1]])), shape=(m, n)
    )
    # Node-arc incidence of the 2m arcs (i->j for a < m, j->i for a >= m): +1 at the tail.
    tails = np.r_[pairs[:, 0], pairs[:, 1]]
    heads = np.r_[pairs[:, 1], pairs[:, 0]]
    arcs = np.arange(2 * m)
    flow_matrix = sparse.csr_matrix(
        (np.r_[np.ones(2 * m), -np.ones(2 * m)], (np.r_[tails, heads], np.r_[arcs, arcs])), shape=(n, 2 * m)
    )
    degree_matrix = abs(incidence).T.tocsr()
    supply = np.full(n, -1.0)
    supply[0] = n - 1.0

    if connectivity not in CONNECTIVITIES:
        raise InvalidParameterError(
            parameter_message("connectivity", "build_misocp", "'cuts', 'multi-flow' or 'single-flow'", connectivity)
        )
    x = cp.Variable((n, 3), name="x")
    t = cp.Variable(name="t")
    y = cp.Variable(m, boolean=True, name="y")
    yy = cp.hstack([y, y])
    constraints = [
        cp.SOC(t * np.ones(n), (x - positions).T, axis=0),
        cp.SOC(radius + cp.multiply(big_m, 1 - y), (incidence @ x).T, axis=0),
        cp.sum(y) == n - 1,
        degree_matrix @ y >= 1,
        t >= lower_bound,
        t <= upper,
    ]
    # A chosen pair (i, j) needs d_ij <= ||x_i - x_j|| + 2t <= R' + 2t: linear in (t, y_ij) and
    # much tighter than the big-M cone when y_ij is fractional.
    far = distances > radius
    if np.any(far):
        constraints.append(2.0 * t >= cp.multiply(distances[far] - radius, y[np.flatnonzero(far)]))
    if coupled_cones:
        # ||x_i - x_j|| <= (1 - y) d_ij + y (2R' - d_ij) + 2t holds at y = 0 by the triangle
        # inequality (||x_i - x_j|| <= d_ij + 2t) and at y = 1 because ||x_i - x_j|| <= R' and
        # d_ij <= R' + 2t there; with y fractional it is much tighter than the big-M cone
        # (R' + 2t instead of about R' + t + U at y = 1/2), and it couples t to the link.
        constraints.append(
            cp.SOC(
                distances + cp.multiply(2.0 * radius - 2.0 * distances, y) + 2.0 * t,
                (incidence @ x).T,
                axis=0,
            )
        )
    if two_hop:
        # Two chosen pairs (i, j), (j, k) put x_i and x_k within 2R' of each other, so
        # d_ik <= 2R' + 2t: 2t >= (d_ik - 2R') (y_ij + y_jk - 1), void unless both are chosen.
        rows_a, rows_b, gains = _two_hop_pairs(positions, pairs, radius)
        if len(gains):
            constraints.append(2.0 * t >= cp.multiply(gains, y[rows_a] + y[rows_b] - 1))
    f = None
    if connectivity == "cuts":
        # No flow: connectivity is enforced by SCIP through the cut constraint handler of
        # :func:`_attach_cut_handler` (cut inequalities sum_{e in delta(S)} y_e >= 1, added lazily).
        pass
    elif connectivity == "single-flow":
        f = cp.Variable(2 * m, name="f")
        constraints += [f >= 0, f <= (n - 1) * yy, flow_matrix @ f == supply]
    else:
        # Commodity k (one per UAV k >= 1) carries one unit from UAV 0 to UAV k.
        f = cp.Variable((2 * m, n - 1), name="f")
        demand = np.zeros((n, n - 1))
        demand[0, :] = 1.0
        demand[np.arange(1, n), np.arange(n - 1)] = -1.0
        constraints += [f >= 0, f <= cp.reshape(yy, (2 * m, 1), order="F") @ np.ones((1, n - 1)), flow_matrix @ f == demand]
    problem = cp.Problem(cp.Minimize(t), constraints)
    return problem, {
        "x": x,
        "t": t,
        "y": y,
        "f": f,
        "pairs": pairs,
        "distances": distances,
        "radius": radius,
        "upper_bound": upper,
        "connectivity": connectivity,
    }


def tree_flow_values(pairs: np.ndarray, tree: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Values of y and of both flow formulations for a spanning ``tree`` over candidate ``pairs``.

    The single flow on the arc parent -> child of the tree rooted at UAV 0 is the size of the
    child's subtree; commodity k follows the tree path 0 -> k. Arc a < m is pairs[a] in its
    stored direction (i -> j), arc a + m the reverse. Returns None when a tree edge is not a
    candidate pair.
    """
    index = {tuple(pair): k for k, pair in enumerate(np.asarray(pairs).tolist())}
    m = len(index)
    y = np.zeros(m)
    neighbours: list[list[int]] = [[] for _ in range(n)]
    for i, j in np.sort(np.asarray(tree, dtype=int), axis=1).tolist():
        if (i, j) not in index:
            return None
        y[index[(i, j)]] = 1.0
        neighbours[i].append(j)
        neighbours[j].append(i)
    parent = np.full(n, -1)
    order = [0]
    parent[0] = 0
    for node in order:  # breadth-first order from the root
        for other in neighbours[node]:
            if parent[other] < 0:
                parent[other] = node
                order.append(other)
    size = np.ones(n)
    single = np.zeros(2 * m)
    multi = np.zeros((2 * m, n - 1))
    arc_of = np.zeros(n, dtype=int)
    for node in order[1:]:
        a, b = parent[node], node
        edge = index[(min(a, b), max(a, b))]
        arc_of[node] = edge if a < b else edge + m
    for node in reversed(order[1:]):
        size[parent[node]] += size[node]
        single[arc_of[node]] = size[node]
    for k in range(1, n):
        node = k
        while node != 0:
            multi[arc_of[node], k - 1] = 1.0
            node = parent[node]
    return y, single, multi


def warm_start_vector(
    data: dict[str, Any], problem_data: dict[str, Any], targets: np.ndarray, tree: np.ndarray
) -> np.ndarray | None:
    """The column vector of cvxpy's conic form for a plan (targets on a spanning ``tree``).

    Returns None when a tree edge is not a candidate pair.
    """
    n = targets.shape[0]
    values_of_tree = tree_flow_values(data["pairs"], tree, n)
    if values_of_tree is None:
        return None
    y, single, multi = values_of_tree
    values = {
        data["x"].id: np.asarray(targets, dtype=float).ravel(order="F"),
        data["t"].id: np.array([float(np.linalg.norm(targets - data["positions"], axis=1).max())]),
        data["y"].id: y,
    }
    if data["f"] is not None:
        f = single if data["connectivity"] == "single-flow" else multi
        values[data["f"].id] = f.ravel(order="F")
    columns = problem_data["param_prob"].var_id_to_col
    vector = np.zeros(len(problem_data["c"]))
    for var_id, column in columns.items():
        vector[column : column + values[var_id].size] = values[var_id]
    return vector


def _scip_from_conic(problem_data: dict[str, Any]) -> tuple[Any, list, list[tuple[list, np.ndarray]]]:
    """Load cvxpy's conic data (A x = b, A x <= b, b - A x in SOC) into a PySCIPOpt model."""
    from pyscipopt import Model, quicksum

    c = np.asarray(problem_data["c"], dtype=float)
    matrix = sparse.csr_matrix(problem_data["A"])
    b = np.asarray(problem_data["b"], dtype=float)
    dims = problem_data["dims"]
    binaries = set(problem_data["bool_vars_idx"])
    integers = set(problem_data["int_vars_idx"])
    lower = problem_data.get("lower_bounds")
    upper = problem_data.get("upper_bounds")
    model = Model("p1-misocp")
    variables = []
    for k, cost in enumerate(c):
        if k in binaries:
            variables.append(model.addVar(name=f"v{k}", vtype="B", obj=float(cost)))
            continue
        lb = None if lower is None or not np.isfinite(lower[k]) else float(lower[k])
        ub = None if upper is None or not np.isfinite(upper[k]) else float(upper[k])
        variables.append(model.addVar(name=f"v{k}", vtype="I" if k in integers else "C", lb=lb, ub=ub, obj=float(cost)))

    def row(r: int):
        start, end = matrix.indptr[r], matrix.indptr[r + 1]
        return quicksum(float(v) * variables[j] for v, j in zip(matrix.data[start:end], matrix.indices[start:end]))

    for r in range(dims.zero):
        model.addCons(row(r) == float(b[r]))
    for r in range(dims.zero, dims.zero + dims.nonneg):
        model.addCons(row(r) <= float(b[r]))
    cones = []
    r = dims.zero + dims.nonneg
    for size in dims.soc:
        rows = np.arange(r, r + size)
        entries = [model.addVar(name=f"s{k}", lb=0.0 if k == r else None, ub=None) for k in rows]
        for entry, k in zip(entries, rows):
            model.addCons(entry == float(b[k]) - row(int(k)))
        model.addCons(quicksum(e * e for e in entries[1:]) <= entries[0] * entries[0])
        cones.append((entries, rows))
        r += size
    if dims.exp or dims.psd or dims.p3d:
        raise SolverError("The MISOCP compiled to cones other than second-order cones; this is a bug.")
    return model, variables, cones


def _check_solver() -> None:
    try:
        import pyscipopt  # noqa: F401
    except ImportError as exc:
        raise SolverUnavailableError(
            "The MISOCP needs SCIP through PySCIPOpt; install it with `pip install pyscipopt`."
        ) from exc


def _check_scip_params(scip_params: dict[str, Any] | None) -> None:
    """Refuse unknown SCIP parameters or bad values before any work (SCIP raises a bare KeyError)."""
    from pyscipopt import Model

    model = Model()
    for name, value in dict(scip_params or {}).items():
        try:
            model.setParam(name, value)
        except (KeyError, LookupError, TypeError, ValueError) as exc:
            raise InvalidParameterError(
                parameter_message("scip_params", "solve_misocp", "SCIP parameters by name with valid values", f"{name}={value!r}")
            ) from exc


#: SCIP settings used by default. Without a cap SCIP spends whole time limits in the root
#: node adding outer-approximation cuts of the cones (thousands of rounds on n = 20).
#: Five root rounds rather than 20: with the forest propagator, on 20 seeded instances each of
#: n = 15 and n = 20 (benchmarks/bench_solvers.py's instances, 60 s), 19/20 and 19/20 were proven
#: optimal against 18/20 and 19/20 with 20 rounds.
SCIP_DEFAULTS: dict[str, Any] = {"separating/maxroundsroot": 5, "separating/maxrounds": 2}

_LIMIT_STATUSES = {"nodelimit", "totalnodelimit", "stallnodelimit", "memlimit", "sollimit", "bestsollimit", "restartlimit"}


def solve_misocp(
    positions: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    time_limit: float = 60.0,
    gap_limit: float = OPTIMALITY_GAP,
    prune: bool = True,
    warm_start: bool = True,
    use_bounds: bool = True,
    shortcut: bool = True,
    connectivity: str = "single-flow",
    cuts: tuple[str, ...] = ("two-hop",),
    bisection: bool = True,
    tree_search: float = 0.5,
    propagate: bool = True,
    workers: int | None = None,
    scip_params: dict[str, Any] | None = None,
    verbose: bool = False,
) -> SolverResult:
    """Solve P1 exactly (up to ``gap_limit``) with the MISOCP of the module doc.

    Parameters
    ----------
    positions : array (n, 3), n >= 2
    link_model : LinkModel
        Its ``range`` is R.
    time_limit : float
        Seconds (> 0) for the whole call; SCIP gets what the bounds and the heuristic leave.
    gap_limit : float
        SCIP's ``limits/gap`` (relative gap at which it stops), in [0, 1].
    prune : bool
        Leave out the pairs farther apart than R + 2U.
    warm_start : bool
        Hand the improved tree-SOCP plan to SCIP.
    use_bounds : bool
        Add t >= LB with the certified lower bound of :mod:`solvers.bounds` (U is always used).
    shortcut : bool
        Return the heuristic plan without calling SCIP when the certified bound already proves
        it optimal (gap <= ``gap_limit``).
    connectivity : {"single-flow", "multi-flow", "cuts"}
        Connectivity formulation (see :func:`build_misocp`).
    cuts : tuple of {"two-hop", "coupled-cones"}
        Valid inequalities of :func:`build_misocp`. Default ("two-hop",): with bound raising,
        the two-hop inequalities let the restricted rounds (t <= tau) prove infeasibility or
        find better plans much sooner (benchmarks/bench_solvers.py, n = 20, 60 s: 3/5
        instances proven optimal instead of 2/5, 4/5 within 5% instead of 2/5). ``cuts=()``
        is the previous default; "coupled-cones" slowed SCIP down without raising its bound.
    bisection : bool
        Raise the lower bound first (module doc, "Bound raising"): repeatedly solve the model
        restricted to t <= tau = LB + s (U - LB) (s = 1/2, halved down to 1/8 after a round that
        ends without an answer), after a first round of 10% of the time on the full model and
        until 75% of the time limit; "infeasible" sets LB = tau, a solution lowers U. A last
        round on the full model (t <= U, warm start) gets what time is left. Without it, one
        round on the full model.
    tree_search : float
        In [0, 0.95]. 0: no tree search (SCIP only). Otherwise the branch and bound over spanning
        trees of :mod:`solvers.tree_search` runs too (module doc): side by side with SCIP for the
        whole time (``workers=2``), or first, for this share of the time, with SCIP's rounds
        starting from its plan and bound (``workers=1``). When it closes the gap,
        ``info["lower_bound_name"] == "tree-search"``.
    propagate : bool
        Give SCIP the forest propagator (:func:`_attach_forest_propagator`): at every node the
        tree SOCP of the links fixed to 1 cuts the node off or fixes pairs to 0. On the n = 20
        instance seed 14 of the benchmark, the round restricted to t <= 160 is proven
        infeasible in 5.0 s and 119 nodes instead of 12.5 s and 805 nodes, and the round
        t <= 170 is solved (168.76) in 23 s where it timed out at 30 s without.
    workers : {None, 1, 2}
        2: the tree search (in this process, for the whole time) and SCIP's rounds (in a spawned
        process) run side by side, and the better plan and the higher bound are kept; 1: one
        after the other (the tree search for its share, then SCIP). None (default): 2 where two
        cores are available, unless this is a daemonic process or the environment variable
        ``USNET_OPT_SOLVER_PROCESSES`` is ``1`` (campaign workers set it). A script that uses 2
        needs the usual ``if __name__ == "__main__":`` guard of spawned processes; when SCIP's
        process fails, its rounds run in this process in the time left
        (``info["scip_process_error"]`` says why).
    scip_params : dict, optional
        Extra SCIP parameters, applied after the defaults of :data:`SCIP_DEFAULTS`.
    verbose : bool
        Print SCIP's log (it is always kept in ``result.log``).

    Returns
    -------
    SolverResult
        Always the best plan found (SCIP's incumbent, polished, or the heuristic plan), SCIP's
        dual bound (``lower_bound``) and gap: SCIP's reported gap, or the gap of the returned
        plan to SCIP's dual bound when that is larger (both are in ``info``). ``optimal`` only when SCIP closed the gap to ``gap_limit`` (or the
        certified bound did); ``time_limit`` when the time ran out, never ``optimal``.

    Raises
    ------
    TooFewUAVsError, InvalidPositionsError, InvalidParameterError, SolverUnavailableError

    Examples
    --------
    >>> result = solve_misocp(np.array([[0, 0, 0], [200, 0, 0], [400, 0, 0.0]]), time_limit=10)
    >>> result.status.value, round(result.objective, 3)
    ('optimal', 80.0)
    """
    start = time.perf_counter()
    positions = as_positions(positions, "solve_misocp")
    if positions.shape[0] < 2:
        raise TooFewUAVsError(
            parameter_message("positions", "solve_misocp", "at least 2 UAVs", f"{positions.shape[0]} UAVs")
        )
    time_limit = check_positive(time_limit, "time_limit", "solve_misocp")
    gap_limit = check_in_range(gap_limit, "gap_limit", "solve_misocp", 0.0, 1.0)
    tree_search = check_in_range(tree_search, "tree_search", "solve_misocp", 0.0, 0.95)
    if workers not in (None, 1, 2):
        raise InvalidParameterError(parameter_message("workers", "solve_misocp", "None, 1 or 2", workers))
    unknown = set(cuts) - {"two-hop", "coupled-cones"}
    if unknown:
        raise InvalidParameterError(
            parameter_message("cuts", "solve_misocp", "a subset of ('two-hop', 'coupled-cones')", sorted(unknown))
        )
    _check_solver()
    _check_scip_params(scip_params)
    if is_connected(positions, link_model):
        return connected_result(positions, link_model=link_model, formulation="misocp", start=start)

    from solvers.bounds import best_lower_bound

    bound, bound_name = best_lower_bound(positions, link_model=link_model)
    # Every tree edge is a swap candidate here: a good U prunes pairs and tightens big-M.
    heuristic = improved_tree_socp(
        positions,
        link_model=link_model,
        lower_bound=bound,
        swaps=positions.shape[0] - 1,
        per_cut=3,
        max_rounds=50,
        first_improvement=False,
        time_limit=max(0.25 * time_limit, 1e-3),
    )
    if heuristic.positions is None or not heuristic.connected:
        raise SolverError("The tree-SOCP heuristic gave no connected plan to start the MISOCP from.")
    upper = heuristic.objective
    info: dict[str, Any] = {
        "certified_bound": bound,
        "certified_bound_name": bound_name,
        "heuristic_objective": upper,
        "prune": prune,
        "warm_start": warm_start,
        "connectivity": connectivity,
    }

    def proven_without_scip(targets: np.ndarray, proven: float, log: str, **details: Any) -> SolverResult:
        # Clarabel's plans and certified bounds closed the gap: SCIP's answer is not needed.
        return finalize(
            positions,
            targets,
            link_model=link_model,
            status=Status.OPTIMAL,
            lower_bound=proven,
            wall_time_s=time.perf_counter() - start,
            solver="CLARABEL",
            formulation="misocp",
            log=log,
            info={**info, **details, "scip_status": None},
        )

    if shortcut and relative_gap(upper, bound) <= gap_limit:
        return proven_without_scip(
            heuristic.positions,
            bound,
            "the tree-SOCP plan meets the certified lower bound; SCIP was not needed",
            lower_bound_name=bound_name,
        )

    best_objective, best_targets, source = heuristic.objective, heuristic.positions, "tree-socp heuristic"
    best_tree = np.asarray(heuristic.info["edges"], dtype=int)
    lower = bound if use_bounds else 0.0
    options = {
        "link_model": link_model,
        "prune": prune,
        "connectivity": connectivity,
        "cuts": cuts,
        "gap_limit": gap_limit,
        "scip_params": scip_params,
        "verbose": verbose,
        "certified_bound": bound,
    }
    info["propagate"] = propagate
    deadline = start + time_limit
    parallel = tree_search > 0 and _parallel_workers(workers) == 2
    info["workers"] = 2 if parallel else 1
    member = None
    if parallel:
        # SCIP's rounds in a second process, side by side with the tree search: each is
        # stronger on other instances (the search on steady progress, SCIP on plateaus).
        member = _ScipMember.start(
            positions,
            options=options,
            propagate=propagate,
            incumbent=(best_objective, best_targets, best_tree, source),
            lower=lower,
            seconds=deadline - time.perf_counter(),
            bisection=bisection,
            warm_start=warm_start,
        )
    if tree_search > 0:
        from solvers.tree_search import tree_branch_and_bound

        remaining = deadline - time.perf_counter()
        searched = tree_branch_and_bound(
            positions,
            link_range=float(link_model.range),
            upper_objective=best_objective,
            upper_positions=best_targets,
            upper_tree=[tuple(edge) for edge in best_tree.tolist()],
            lower_bound=lower,
            gap_limit=gap_limit,
            time_limit=max((remaining - 0.3) if parallel else tree_search * remaining, 1e-3),
            # Alone, a search that has stopped improving is on a plateau of equal bounds, where
            # SCIP's rounds (with the forest propagator) do better: they get the time instead.
            stall_time=None if parallel else max(0.1 * time_limit, 1e-3),
            should_stop=member.done if member is not None else None,
        )
        info["tree_search"] = {
            "objective": searched.objective,
            "lower_bound": searched.lower_bound,
            "complete": searched.complete,
            "stopped_by": searched.stopped_by,
            "nodes": searched.nodes,
            "oracle_solves": searched.oracle_solves,
            "wall_time_s": searched.wall_time_s,
        }
        if searched.objective < best_objective and is_connected(searched.positions, link_model):
            best_objective, best_targets, source = searched.objective, searched.positions, "tree search"
            best_tree = np.asarray(searched.tree, dtype=int)
        lower = max(lower, searched.lower_bound)
        if relative_gap(best_objective, lower) <= gap_limit:
            if member is not None:
                member.stop()
            return proven_without_scip(
                best_targets,
                lower,
                f"the tree search closed the gap in {searched.nodes} nodes; SCIP was not needed",
                plan_source=source,
                lower_bound_name="tree-search",
            )
    tree_bound = lower

    if member is not None:
        outcome = member.collect(deadline)
        if outcome is None:
            info["scip_process_error"] = member.failure
            if deadline - time.perf_counter() > 1.0:
                member = None  # SCIP's process died early: its rounds run here, in the time left
            else:
                outcome = {"plans": [], "lower": lower, "rounds": [], "logs": [member.failure], "scip_gap": math.nan}
    if member is None:
        if propagate:
            from solvers.tree_search import ForestOracle

            # One oracle for all rounds: its cache of forest bounds carries over.
            options["oracle"] = ForestOracle(positions, float(link_model.range))
        outcome = _scip_rounds(
            positions,
            incumbent=(best_objective, best_targets, best_tree, source),
            lower=lower,
            deadline=deadline,
            bisection=bisection,
            warm_start=warm_start,
            options=options,
        )
    for objective, targets, origin in outcome["plans"]:
        if objective < best_objective and is_connected(targets, link_model):
            best_objective, best_targets, source = objective, targets, origin
    lower = max(lower, min(outcome["lower"], best_objective))
    rounds, logs, scip_gap = outcome["rounds"], outcome["logs"], outcome["scip_gap"]
    stopped_by_time = relative_gap(best_objective, lower) > gap_limit and time.perf_counter() >= deadline - 0.35
    last = rounds[-1] if rounds else {}
    gap = relative_gap(best_objective, lower)
    if member is None and math.isfinite(scip_gap):
        # Alone, SCIP's own gap of its last round is reported when larger (it always is
        # consistent with the bound); side by side, the other process's plan may be better.
        gap = max(gap, scip_gap)
    statuses = [r["scip_status"] for r in rounds]
    if gap <= max(gap_limit, 1e-9):
        status = Status.OPTIMAL
    elif stopped_by_time or "timelimit" in statuses:
        status = Status.TIME_LIMIT
    elif statuses and all(st in ("optimal", "gaplimit", "infeasible") or st in _LIMIT_STATUSES for st in statuses):
        status = Status.FEASIBLE
    else:
        # P1 always has a plan (the heuristic's), so a failing round is an error of the solver.
        status = Status.ERROR
    info.update(
        {
            "plan_source": source,
            "scip_status": last.get("scip_status"),
            "scip_dual_bound": last.get("dual_bound"),
            "scip_gap": last.get("gap"),
            "scip_nodes": int(sum(r["nodes"] for r in rounds)),
            "scip_time_s": float(sum(r["time_s"] for r in rounds)),
            "scip_rounds": rounds,
            "bisection": bisection,
            "candidate_pairs": last.get("candidate_pairs"),
            "all_pairs": positions.shape[0] * (positions.shape[0] - 1) // 2,
            "warm_start_accepted": last.get("warm_start_accepted"),
        }
    )
    return finalize(
        positions,
        best_targets,
        link_model=link_model,
        status=status,
        lower_bound=lower,
        gap=gap,
        wall_time_s=time.perf_counter() - start,
        solver="SCIP",
        formulation="misocp",
        log="\n".join(logs),
        info={**info, "lower_bound_name": _bound_name(lower, tree_bound, bound, bound_name)},
    )


def _scip_rounds(
    positions: np.ndarray,
    *,
    incumbent: tuple[float, np.ndarray, np.ndarray, str],
    lower: float,
    deadline: float,
    bisection: bool,
    warm_start: bool,
    options: dict[str, Any],
) -> dict[str, Any]:
    """SCIP's rounds of :func:`solve_misocp` (module doc, "Bound raising") until ``deadline``.

    Returns the plans found (J_s, targets, origin), the proven lower bound, each round's
    summary and log, and SCIP's gap of the last full round (nan when the last round was a
    restricted one).
    """
    gap_limit = options["gap_limit"]
    best_objective, best_targets, best_tree, _ = incumbent
    rounds: list[dict[str, Any]] = []
    logs: list[str] = []
    plans: list[tuple[float, np.ndarray, str]] = []
    scip_gap = math.nan

    def take(found: list[tuple[float, np.ndarray, str]]) -> None:
        nonlocal best_objective, best_targets, best_tree
        for objective, targets, origin in found:
            plans.append((objective, targets, origin))
            if objective < best_objective:
                best_objective, best_targets, best_tree = objective, targets, None

    def full_round(seconds: float) -> None:
        nonlocal lower, scip_gap
        upper = best_objective
        warm = (best_targets, _tree_of(best_targets, best_tree)) if warm_start else None
        outcome = _scip_round(positions, upper=upper, lower=lower, warm=warm, seconds=seconds, **options)
        rounds.append(outcome["summary"])
        logs.append(outcome["log"])
        take(outcome["plans"])
        # min(., upper): a (numerically) "infeasible" full model must not certify +inf.
        lower = max(lower, min(outcome["dual"], upper))
        scip_gap = outcome["gap"]

    # A short round on the full model first: small instances are solved outright.
    scip_start = time.perf_counter()
    scip_budget = max(deadline - scip_start, 1e-2)
    full_round(max((0.1 if bisection else 1.0) * scip_budget, 1e-2))
    if bisection:
        # Bound raising: a model restricted to t <= tau prunes with tau and has big-M built on tau,
        # so it is much tighter; "infeasible" proves tau is a lower bound, a solution improves U.
        # Rounds run until 75% of the budget (each gets a third of what is left of that, at least
        # 10% of the budget); a round that times out without an answer halves the step towards
        # LB (down to 1/8). The rest goes to a last round on the full model.
        bisection_deadline = scip_start + 0.75 * scip_budget
        step = 0.5
        while relative_gap(best_objective, lower) > gap_limit:
            remaining = bisection_deadline - time.perf_counter()
            if remaining < 0.3:
                break
            tau = lower + step * (best_objective - lower)
            seconds = min(remaining, max(remaining / 3.0, 0.1 * scip_budget))
            outcome = _scip_round(positions, upper=tau, lower=lower, warm=None, seconds=seconds, **options)
            rounds.append(outcome["summary"])
            logs.append(outcome["log"])
            take(outcome["plans"])
            scip_gap = math.nan  # SCIP's gap of a restricted model is not the gap of P1
            if outcome["status"] == "infeasible":
                lower = max(lower, tau)
            else:
                # Every plan with t <= tau has t >= the round's dual bound; the others t > tau.
                lower = max(lower, min(outcome["dual"], tau))
                if not outcome["plans"] and outcome["status"] not in ("optimal", "gaplimit"):
                    step = max(0.5 * step, 0.125)
        if relative_gap(best_objective, lower) > gap_limit:
            remaining = deadline - time.perf_counter()
            if remaining > 0.3:
                full_round(remaining)
    return {"plans": plans, "lower": lower, "rounds": rounds, "logs": logs, "scip_gap": scip_gap,
            "closed": relative_gap(best_objective, lower) <= gap_limit}


def _parallel_workers(workers: int | None) -> int:
    """1 or 2 processes for :func:`solve_misocp` (``None``: 2 where there are two cores to use)."""
    if workers is not None:
        return workers
    import multiprocessing

    # A daemonic process may not start children; a campaign's pool worker (which sets
    # USNET_OPT_SOLVER_PROCESSES=1) has siblings that already use the other cores.
    if multiprocessing.current_process().daemon or os.environ.get("USNET_OPT_SOLVER_PROCESSES") == "1":
        return 1
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return 2 if cores >= 2 else 1


def _scip_member_main(channel: Any, solved: Any, positions: np.ndarray, payload: dict[str, Any]) -> None:
    """Entry point of the SCIP process of :class:`_ScipMember` (runs :func:`_scip_rounds`)."""
    try:
        options = dict(payload["options"])
        if payload["propagate"]:
            from solvers.tree_search import ForestOracle

            options["oracle"] = ForestOracle(positions, float(options["link_model"].range))
        deadline = time.perf_counter() + (payload["wall_deadline"] - time.time())
        outcome = _scip_rounds(
            positions,
            incumbent=payload["incumbent"],
            lower=payload["lower"],
            deadline=deadline,
            bisection=payload["bisection"],
            warm_start=payload["warm_start"],
            options=options,
        )
        channel.put({"ok": True, **outcome})
        if outcome["closed"]:
            solved.set()
    except BaseException as exc:  # reported to the parent, which keeps the tree search's answer
        channel.put({"ok": False, "error": f"{type(exc).__name__}: {exc}"})


class _ScipMember:
    """SCIP's rounds in a spawned process; the parent polls ``done`` and collects the outcome."""

    def __init__(self, process: Any, channel: Any, event: Any) -> None:
        self.process, self.channel, self.event = process, channel, event
        self.failure = ""

    @classmethod
    def start(cls, positions: np.ndarray, *, options: dict[str, Any], propagate: bool, incumbent: tuple,
              lower: float, seconds: float, bisection: bool, warm_start: bool) -> "_ScipMember":
        import multiprocessing

        context = multiprocessing.get_context("spawn")
        channel, event = context.Queue(), context.Event()
        payload = {
            "options": options,
            "propagate": propagate,
            "incumbent": incumbent,
            "lower": lower,
            "wall_deadline": time.time() + seconds,
            "bisection": bisection,
            "warm_start": warm_start,
        }
        process = context.Process(target=_scip_member_main, args=(channel, event, positions, payload), daemon=True)
        process.start()
        return cls(process, channel, event)

    def done(self) -> bool:
        """What the tree search polls: stop when SCIP has proven the optimum or has died."""
        return self.event.is_set() or not self.process.is_alive()

    def stop(self) -> None:
        if self.process.is_alive():
            self.process.terminate()
        self.process.join(5.0)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(1.0)

    def collect(self, deadline: float) -> dict[str, Any] | None:
        """The process's outcome, waiting until ``deadline`` (plus a grace for SCIP's last step)."""
        import queue

        message = None
        while message is None:
            try:
                message = self.channel.get(timeout=0.2)
            except queue.Empty:
                if not self.process.is_alive():
                    try:  # it may have answered just before ending
                        message = self.channel.get(timeout=0.5)
                    except queue.Empty:
                        message = {
                            "ok": False,
                            "error": f"SCIP's process ended without an answer (exit code {self.process.exitcode}); "
                            "a script that calls solve_misocp needs an `if __name__ == \"__main__\":` guard "
                            "for its spawned process, or workers=1",
                        }
                elif time.perf_counter() > deadline + 5.0:
                    message = {"ok": False, "error": "SCIP's process gave no answer before the time limit"}
        self.stop()
        if not message.get("ok"):
            self.failure = message.get("error", "unknown failure")
            return None
        return message


def _bound_name(lower: float, tree_bound: float, certified: float, certified_name: str) -> str:
    """Which part certified the final lower bound: SCIP's rounds, the tree search or the bounds."""
    if lower > tree_bound:
        return "scip-dual-bound"
    if tree_bound > certified:
        return "tree-search"
    return certified_name


def _tree_of(targets: np.ndarray, tree: np.ndarray | None) -> np.ndarray:
    """Spanning tree of links of a connected plan: its own ``tree`` when known, else its MST."""
    if tree is not None:
        return np.asarray(tree, dtype=int)
    from usnet_opt.graph import minimum_spanning_tree_edges

    return minimum_spanning_tree_edges(targets)[0]


def _scip_round(
    positions: np.ndarray,
    *,
    upper: float,
    lower: float,
    warm: tuple[np.ndarray, np.ndarray] | None,
    seconds: float,
    link_model: LinkModel,
    prune: bool,
    connectivity: str,
    cuts: tuple[str, ...],
    gap_limit: float,
    scip_params: dict[str, Any] | None,
    verbose: bool,
    certified_bound: float,
    oracle: Any = None,
) -> dict[str, Any]:
    """Build the MISOCP restricted to lower <= t <= upper, solve it with SCIP, read it back.

    With an ``oracle`` (:class:`solvers.tree_search.ForestOracle`) SCIP also gets the forest
    propagator of :func:`_attach_forest_propagator` with the threshold ``upper``.
    """
    import cvxpy as cp

    problem, data = build_misocp(
        positions,
        link_range=float(link_model.range),
        upper_bound=upper,
        lower_bound=lower,
        prune=prune,
        connectivity=connectivity,
        two_hop="two-hop" in cuts,
        coupled_cones="coupled-cones" in cuts,
    )
    data["positions"] = positions
    problem_data, chain, inverse_data = problem.get_problem_data(cp.SCIP)
    model, variables, cones = _scip_from_conic(problem_data)
    if connectivity == "cuts":
        column = problem_data["param_prob"].var_id_to_col[data["y"].id]
        _attach_cut_handler(model, variables[column : column + len(data["pairs"])], data["pairs"], positions.shape[0])
    if oracle is not None:
        column = problem_data["param_prob"].var_id_to_col[data["y"].id]
        _attach_forest_propagator(model, variables[column : column + len(data["pairs"])], data["pairs"], oracle, upper)

    warm_accepted = None
    if warm is not None:
        vector = warm_start_vector(data, problem_data, warm[0], warm[1])
        if vector is not None:
            solution = model.createSol()
            for variable, value in zip(variables, vector):
                model.setSolVal(solution, variable, float(value))
            matrix = sparse.csr_matrix(problem_data["A"])
            slack = np.asarray(problem_data["b"], dtype=float) - matrix @ vector
            for entries, rows in cones:
                for entry, k in zip(entries, rows):
                    model.setSolVal(solution, entry, float(slack[k]))
            # checkSol reports honestly whether SCIP will accept it; addSol only stores it.
            warm_accepted = bool(model.checkSol(solution))
            model.addSol(solution, free=True)

    model.setParam("limits/time", max(seconds, 1e-2))
    model.setParam("limits/gap", gap_limit)
    model.setParams({**SCIP_DEFAULTS, **dict(scip_params or {})})
    model.hideOutput(not verbose)
    with tempfile.TemporaryDirectory() as folder:
        log_path = os.path.join(folder, "scip.log")
        stderr_path = os.path.join(folder, "stderr.txt")
        model.setLogfile(log_path)
        # Verbose runs show everything on the terminal; otherwise the LP solver's direct
        # writes to stderr go into the log.
        with captured_descriptor(2, stderr_path) if not verbose else contextlib.nullcontext():
            model.optimize()
        model.setLogfile(None)
        log = read_text(log_path)
        written = read_text(stderr_path).strip()
        if written:
            log += "\n[written by the LP solver to stderr]\n" + written + "\n"
    scip_status = model.getStatus()
    dual_bound = float(model.getDualbound())
    scip_gap = float(model.getGap())
    # SCIP writes "no bound" and "no gap" as its infinity (1e20); an infeasible model has dual +inf.
    if model.isInfinity(-dual_bound):
        dual_bound = -math.inf
    elif model.isInfinity(dual_bound):
        dual_bound = math.inf
    scip_gap = math.inf if model.isInfinity(scip_gap) else scip_gap

    plans: list[tuple[float, np.ndarray, str]] = []
    tree = None
    if model.getNSols() > 0:
        best = model.getBestSol()
        primal = np.array([model.getSolVal(best, v) for v in variables])
        problem.unpack_results(
            {"status": "optimal", "value": float(model.getSolObjVal(best)), "primal": primal, "solve_time": 0.0, "num_iters": 0},
            chain,
            inverse_data,
        )
        raw = np.asarray(data["x"].value, dtype=float)
        tree = data["pairs"][np.asarray(data["y"].value) > 0.5]
        if is_connected(raw, link_model):
            plans.append((float(np.linalg.norm(raw - positions, axis=1).max()), raw, "scip"))
        try:
            polished = solve_tree_socp(positions, tree, link_model=link_model, lower_bound=certified_bound)
        except Exception:  # a broken incumbent tree must not lose the raw plan
            pass
        else:
            if polished.connected:
                plans.append((polished.objective, polished.positions, "scip polished by tree-socp"))
    summary = {
        "upper": float(upper),
        "lower": float(lower),
        "scip_status": scip_status,
        "dual_bound": dual_bound if math.isfinite(dual_bound) else None,
        "primal_bound": float(model.getPrimalbound()) if model.getNSols() > 0 else None,
        "gap": scip_gap if math.isfinite(scip_gap) else None,
        "nodes": int(model.getNNodes()),
        "time_s": float(model.getSolvingTime()),
        "candidate_pairs": int(len(data["pairs"])),
        "warm_start_accepted": warm_accepted,
    }
    return {"status": scip_status, "dual": dual_bound, "gap": scip_gap, "plans": plans, "log": log, "summary": summary}


def _attach_forest_propagator(model: Any, y_vars: list, pairs: np.ndarray, oracle: Any, threshold: float) -> None:
    """Propagate the tree SOCP bounds of the links fixed at a SCIP node (threshold: t <= ``threshold``).

    At a node, the pairs with y fixed to 1 form a forest F (the model's solutions are spanning
    trees). With f the tree SOCP optimum of :mod:`solvers.tree_search` (a certified lower bound,
    computed by ``oracle``), every solution below the node has t >= f(F), and choosing a free pair
    (i, j) gives t >= f(F_C + F_D + (i, j)) for the components C, D of i and j. So the node is
    cut off when f(F) > threshold, and a free pair is fixed to 0 when that value exceeds the
    threshold, or when i and j are already joined by F (it would close a cycle).
    """
    from pyscipopt import Prop, SCIP_PROPTIMING, SCIP_RESULT

    from solvers.tree_search import forest_components

    pairs = [tuple(int(v) for v in pair) for pair in np.asarray(pairs, dtype=int).tolist()]
    n = oracle.positions.shape[0]

    class _ForestPropagator(Prop):
        def _vars(self):
            if not hasattr(self, "_transformed"):
                self._transformed = [self.model.getTransformedVar(v) for v in y_vars]
            return self._transformed

        def propexec(self, proptiming):
            variables = self._vars()
            # Below SCIP's incumbent only better solutions matter (SCIP's own cutoff rule).
            limit = min(threshold, self.model.getPrimalbound())
            lower = [v.getLbLocal() for v in variables]
            upper = [v.getUbLocal() for v in variables]
            forced = tuple(pair for pair, lb in zip(pairs, lower) if lb > 0.5)
            labels, edges_of = forest_components(n, forced)
            for edges in edges_of.values():
                if oracle.bound(tuple(sorted(edges)))[0] > limit:
                    return {"result": SCIP_RESULT.CUTOFF}
            reduced = False
            for k, (i, j) in enumerate(pairs):
                if lower[k] > 0.5 or upper[k] < 0.5:
                    continue
                a, b = int(labels[i]), int(labels[j])
                if a != b:
                    merged = tuple(sorted(edges_of.get(a, []) + edges_of.get(b, []) + [(i, j)]))
                    if oracle.bound(merged)[0] <= limit:
                        continue
                infeasible, tightened = self.model.tightenVarUb(variables[k], 0.0)
                if infeasible:
                    return {"result": SCIP_RESULT.CUTOFF}
                reduced = reduced or tightened
            return {"result": SCIP_RESULT.REDUCEDDOM if reduced else SCIP_RESULT.DIDNOTFIND}

    model.includeProp(
        _ForestPropagator(), "p1forest", "tree SOCP bounds of the fixed links",
        presolpriority=0, presolmaxrounds=0, proptiming=SCIP_PROPTIMING.BEFORELP, priority=100, freq=1, delay=False,
    )


def _components(n: int, pairs: np.ndarray, weights: np.ndarray, threshold: float) -> np.ndarray:
    """Component label of every UAV in the graph of the pairs with weight > threshold."""
    from scipy.sparse.csgraph import connected_components

    chosen = weights > threshold
    graph = sparse.coo_matrix((np.ones(int(chosen.sum())), (pairs[chosen, 0], pairs[chosen, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _attach_cut_handler(model: Any, y_vars: list, pairs: np.ndarray, n: int) -> None:
    """Enforce spanning connectivity of the chosen pairs with lazily added cut inequalities.

    A set of pairs connects all n UAVs iff every cut (S, V \\ S) is crossed by a chosen pair,
    i.e. sum_{e in delta(S)} y_e >= 1 for every nonempty proper S. The handler checks a
    candidate solution's y-graph (y > 1/2), and when it is disconnected adds the cut of each
    component; fractional LP solutions are separated exactly with a Gomory-Hu tree of the
    y-weighted graph (every violated minimal cut is one of its n - 1 cuts). Together with
    sum y = n - 1 this makes the integer solutions exactly the spanning trees, and its LP
    relaxation is the cut relaxation (as tight as the multi-commodity flow, with no flow
    variables).
    """
    from pyscipopt import Conshdlr, SCIP_RESULT, quicksum

    pairs = np.asarray(pairs, dtype=int)

    class _TreeCuts(Conshdlr):
        def _values(self, solution):
            return np.array([self.model.getSolVal(solution, v) for v in y_vars])

        def _vars(self):
            if not hasattr(self, "_transformed"):
                self._transformed = [self.model.getTransformedVar(v) for v in y_vars]
            return self._transformed

        def _add_cut(self, side: np.ndarray) -> None:
            crossing = np.flatnonzero(side[pairs[:, 0]] != side[pairs[:, 1]])
            tv = self._vars()
            self.model.addCons(quicksum(tv[k] for k in crossing) >= 1, removable=False, local=False)

        def _separate_components(self, solution, threshold: float) -> bool:
            labels = _components(n, pairs, self._values(solution), threshold)
            count = int(labels.max()) + 1
            if count == 1:
                return False
            for label in range(count):
                self._add_cut(labels == label)
            return True

        def conscheck(self, constraints, solution, checkintegrality, checklprows, printreason, completely):
            labels = _components(n, pairs, self._values(solution), 0.5)
            return {"result": SCIP_RESULT.FEASIBLE if labels.max() == 0 else SCIP_RESULT.INFEASIBLE}

        def consenfolp(self, constraints, nusefulconss, solinfeasible):
            added = self._separate_components(None, 0.5)
            return {"result": SCIP_RESULT.CONSADDED if added else SCIP_RESULT.FEASIBLE}

        def consenfops(self, constraints, nusefulconss, solinfeasible, objinfeasible):
            added = self._separate_components(None, 0.5)
            return {"result": SCIP_RESULT.CONSADDED if added else SCIP_RESULT.FEASIBLE}

        def consenforelax(self, solution, constraints, nusefulconss, solinfeasible):
            added = self._separate_components(solution, 0.5)
            return {"result": SCIP_RESULT.CONSADDED if added else SCIP_RESULT.FEASIBLE}

        def conssepalp(self, constraints, nusefulconss):
            import networkx as nx

            values = self._values(None)
            if self._separate_components(None, 1e-9):
                return {"result": SCIP_RESULT.CONSADDED}
            graph = nx.Graph()
            graph.add_nodes_from(range(n))
            for (i, j), value in zip(pairs.tolist(), values.tolist()):
                if value > 1e-9:
                    graph.add_edge(i, j, capacity=value)
            tree = nx.gomory_hu_tree(graph)
            added = False
            for a, b, weight in tree.edges(data="weight"):
                if weight < 1.0 - 1e-6:
                    cut_tree = tree.copy()
                    cut_tree.remove_edge(a, b)
                    side = np.zeros(n, dtype=bool)
                    side[list(nx.node_connected_component(cut_tree, a))] = True
                    self._add_cut(side)
                    added = True
            return {"result": SCIP_RESULT.CONSADDED if added else SCIP_RESULT.DIDNOTFIND}

        def conslock(self, constraint, locktype, nlockspos, nlocksneg):
            # Lowering a y can disconnect the chosen pairs (a ">= 1" on y): down-locks.
            original = constraint.isOriginal()
            for v in y_vars if original else self._vars():
                self.model.addVarLocks(v, nlockspos, nlocksneg)

    handler = _TreeCuts()
    model.includeConshdlr(
        handler, "p1treecuts", "spanning connectivity by cut inequalities",
        sepapriority=1, enfopriority=-10, chckpriority=-10, sepafreq=1, needscons=True,
    )
    model.addPyCons(model.createCons(handler, "p1treecuts"))
