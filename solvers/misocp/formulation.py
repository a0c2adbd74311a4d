"""The MISOCP of problem P1 (eq. optimization_single) as a cvxpy problem, and its recover step.

Model (threshold link of range R; the CLEC of eq. (CL) through its range)::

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

``connectivity="multi-flow"`` has one unit flow per UAV (tighter, n - 1 times larger);
``connectivity="cuts"`` has no flow: SCIP adds the cut inequalities sum_{delta(S)} y >= 1 lazily
(:func:`solvers.misocp.plugins.attach_cut_handler`). The two-hop inequalities
2t >= (d_ik - 2R')(y_ij + y_jk - 1) are optional (``two_hop``).

Use of the bounds: with U the J_s of a known connected plan, a pair with ||p_i - p_j|| > R + 2U
cannot be linked by any plan with t <= U (||x_i - x_j|| >= ||p_i - p_j|| - 2t > R), so it is
pruned; and ||x_i - x_j|| <= d_ij + 2U, so M_ij = d_ij + 2U - R' is the tightest big-M.

Tolerance: R' is halfway between :func:`solvers.tree_socp.shrunk_range` (R) and R (about
R - 6e-5 m at R = 120 m). SCIP checks the cones in squared form, where the warm start's 1e-8 m
error of the tree SOCP would be amplified 2R times; the half-step keeps it strictly feasible.

Following cvxpy's reductions, :func:`build_misocp` returns the problem with the data needed to
read an answer back, and :func:`recover_misocp` maps a solver's primal vector of the conic form
back to target positions and the chosen spanning tree.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import sparse
from scipy.spatial.distance import pdist

from usnet_opt.errors import InvalidParameterError, parameter_message

from solvers.misocp.options import CONNECTIVITIES
from solvers.tree_socp import shrunk_range

__all__ = ["candidate_pairs", "build_misocp", "recover_misocp", "tree_flow_values", "warm_start_vector"]


def candidate_pairs(
    positions: np.ndarray, *, link_range: float, upper_bound: float, prune: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i < j) that a plan with J_s <= ``upper_bound`` could link, and their distances.

    With ``prune`` only pairs with d_ij <= R + 2U are kept (module doc); a relative slack of
    1e-9 keeps the pairs of the warm-start tree whose links are tight.

    Examples
    --------
    >>> pairs, _ = candidate_pairs(np.array([[0, 0, 0], [200.0, 0, 0], [900.0, 0, 0]]), link_range=120, upper_bound=50)
    >>> pairs.tolist()
    [[0, 1]]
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


def _incidences(pairs: np.ndarray, n: int) -> tuple[sparse.csr_matrix, sparse.csr_matrix, sparse.csr_matrix]:
    """Edge-node incidence E ((E x)_e = x_i - x_j), node-arc incidence of the 2m arcs, degrees."""
    m = len(pairs)
    arange = np.arange(m)
    incidence = sparse.csr_matrix(
        (np.r_[np.ones(m), -np.ones(m)], (np.r_[arange, arange], np.r_[pairs[:, 0], pairs[:, 1]])), shape=(m, n)
    )
    # Arc a < m is i -> j, arc a + m is j -> i; +1 at the tail.
    tails = np.r_[pairs[:, 0], pairs[:, 1]]
    heads = np.r_[pairs[:, 1], pairs[:, 0]]
    arcs = np.arange(2 * m)
    flow_matrix = sparse.csr_matrix(
        (np.r_[np.ones(2 * m), -np.ones(2 * m)], (np.r_[tails, heads], np.r_[arcs, arcs])), shape=(n, 2 * m)
    )
    return incidence, flow_matrix, abs(incidence).T.tocsr()


def _valid_inequalities(
    t: Any, y: Any, x: Any, incidence: sparse.csr_matrix, geometry: dict[str, Any], *, two_hop: bool, coupled_cones: bool
) -> list[Any]:
    """Inequalities that cut no plan of P1 but tighten the relaxation where y is fractional."""
    import cvxpy as cp

    positions, pairs, distances, radius = geometry["positions"], geometry["pairs"], geometry["distances"], geometry["radius"]
    constraints = []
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
            cp.SOC(distances + cp.multiply(2.0 * radius - 2.0 * distances, y) + 2.0 * t, (incidence @ x).T, axis=0)
        )
    if two_hop:
        # Two chosen pairs (i, j), (j, k) put x_i and x_k within 2R' of each other, so
        # d_ik <= 2R' + 2t: 2t >= (d_ik - 2R') (y_ij + y_jk - 1), void unless both are chosen.
        rows_a, rows_b, gains = _two_hop_pairs(positions, pairs, radius)
        if len(gains):
            constraints.append(2.0 * t >= cp.multiply(gains, y[rows_a] + y[rows_b] - 1))
    return constraints


def _connectivity(connectivity: str, y: Any, flow_matrix: sparse.csr_matrix, n: int) -> tuple[Any, list[Any]]:
    """Flow variable (None for "cuts") and the constraints that make the chosen pairs span."""
    import cvxpy as cp

    m2 = flow_matrix.shape[1]
    yy = cp.hstack([y, y])
    if connectivity == "cuts":
        # No flow: SCIP enforces connectivity through the cut handler of solvers.misocp.plugins.
        return None, []
    if connectivity == "single-flow":
        supply = np.full(n, -1.0)
        supply[0] = n - 1.0
        f = cp.Variable(m2, name="f")
        return f, [f >= 0, f <= (n - 1) * yy, flow_matrix @ f == supply]
    # Commodity k (one per UAV k >= 1) carries one unit from UAV 0 to UAV k.
    f = cp.Variable((m2, n - 1), name="f")
    demand = np.zeros((n, n - 1))
    demand[0, :] = 1.0
    demand[np.arange(1, n), np.arange(n - 1)] = -1.0
    return f, [f >= 0, f <= cp.reshape(yy, (m2, 1), order="F") @ np.ones((1, n - 1)), flow_matrix @ f == demand]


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
    """Build the MISOCP of P1 (module doc) with cvxpy.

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
        handler (:func:`solvers.misocp.plugins.attach_cut_handler`, attached by the rounds; the
        cvxpy problem alone lacks connectivity and is only a relaxation of P1).
    two_hop : bool
        Add the valid inequalities 2t >= (d_ik - 2R') (y_ij + y_jk - 1) for pairs sharing a UAV.
    coupled_cones : bool
        Add the valid cones ||x_i - x_j|| <= (1 - y) d_ij + y (2R' - d_ij) + 2t.

    Returns
    -------
    (cvxpy.Problem, dict)
        The problem, and what :func:`recover_misocp` and :func:`warm_start_vector` need: the
        variables ``x``, ``t``, ``y``, ``f`` (None for "cuts"), the candidate ``pairs`` and
        their ``distances``, the ``radius`` R', the slackened ``upper_bound`` and the
        ``connectivity``.

    Raises
    ------
    InvalidParameterError
        An unknown ``connectivity``.

    Examples
    --------
    >>> problem, data = build_misocp(np.array([[0, 0, 0], [200.0, 0, 0]]), link_range=120, upper_bound=40)
    >>> problem.is_mixed_integer(), data["pairs"].tolist()
    (True, [[0, 1]])
    """
    import cvxpy as cp

    if connectivity not in CONNECTIVITIES:
        raise InvalidParameterError(
            parameter_message("connectivity", "build_misocp", "'cuts', 'multi-flow' or 'single-flow'", connectivity)
        )
    n = positions.shape[0]
    # Halfway between the tree SOCP's shrunk range and R: the warm start (tight at the shrunk
    # range up to Clarabel's ~1e-8) then satisfies the squared cones SCIP checks with margin,
    # and SCIP's own solutions (accurate to ~1e-8 m) still link under R.
    radius = 0.5 * (shrunk_range(link_range) + link_range)
    pairs, distances = candidate_pairs(positions, link_range=link_range, upper_bound=upper_bound, prune=prune)
    # Slack so that the warm start (feasible to solver tolerance) stays inside the bounds.
    upper = upper_bound * (1.0 + 1e-7) + 1e-7
    big_m = np.maximum(distances + 2.0 * upper - radius, 0.0) + 1e-6
    incidence, flow_matrix, degree_matrix = _incidences(pairs, n)

    x = cp.Variable((n, 3), name="x")
    t = cp.Variable(name="t")
    y = cp.Variable(len(pairs), boolean=True, name="y")
    constraints = [
        cp.SOC(t * np.ones(n), (x - positions).T, axis=0),
        cp.SOC(radius + cp.multiply(big_m, 1 - y), (incidence @ x).T, axis=0),
        cp.sum(y) == n - 1,
        degree_matrix @ y >= 1,
        t >= lower_bound,
        t <= upper,
    ]
    geometry = {"positions": positions, "pairs": pairs, "distances": distances, "radius": radius}
    constraints += _valid_inequalities(t, y, x, incidence, geometry, two_hop=two_hop, coupled_cones=coupled_cones)
    f, flow_constraints = _connectivity(connectivity, y, flow_matrix, n)
    problem = cp.Problem(cp.Minimize(t), constraints + flow_constraints)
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


def recover_misocp(
    problem: Any, data: dict[str, Any], primal: np.ndarray, *, objective: float, chain: Any, inverse_data: Any
) -> tuple[np.ndarray, np.ndarray]:
    """Targets and chosen tree of a solution of :func:`build_misocp`'s conic form.

    Parameters
    ----------
    problem, data
        What :func:`build_misocp` returned.
    primal : array
        The solver's values of the conic form's columns (``problem.get_problem_data``).
    objective : float
        The solver's objective value of that solution.
    chain, inverse_data
        cvxpy's solving chain and inverse data of the same ``get_problem_data`` call.

    Returns
    -------
    (ndarray (n, 3), ndarray (k, 2))
        The target positions and the candidate pairs with y > 1/2.
    """
    # cvxpy's own inverse chain maps the columns back onto the problem's variables.
    problem.unpack_results(
        {"status": "optimal", "value": float(objective), "primal": primal, "solve_time": 0.0, "num_iters": 0},
        chain,
        inverse_data,
    )
    targets = np.asarray(data["x"].value, dtype=float)
    return targets, data["pairs"][np.asarray(data["y"].value) > 0.5]


def tree_flow_values(pairs: np.ndarray, tree: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Values of y and of both flow formulations for a spanning ``tree`` over candidate ``pairs``.

    The single flow on the arc parent -> child of the tree rooted at UAV 0 is the size of the
    child's subtree; commodity k follows the tree path 0 -> k. Arc a < m is pairs[a] in its
    stored direction (i -> j), arc a + m the reverse. Returns None when a tree edge is not a
    candidate pair.

    Examples
    --------
    >>> y, single, multi = tree_flow_values(np.array([[0, 1], [1, 2]]), np.array([[0, 1], [1, 2]]), 3)
    >>> y.tolist(), single.tolist()
    ([1.0, 1.0], [2.0, 1.0, 0.0, 0.0])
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
    parent, order = _breadth_first(neighbours, n)
    arc_of = np.zeros(n, dtype=int)
    for node in order[1:]:
        a, b = parent[node], node
        edge = index[(min(a, b), max(a, b))]
        arc_of[node] = edge if a < b else edge + m
    size = np.ones(n)
    single = np.zeros(2 * m)
    for node in reversed(order[1:]):
        size[parent[node]] += size[node]
        single[arc_of[node]] = size[node]
    multi = np.zeros((2 * m, n - 1))
    for k in range(1, n):
        node = k
        while node != 0:
            multi[arc_of[node], k - 1] = 1.0
            node = parent[node]
    return y, single, multi


def _breadth_first(neighbours: list[list[int]], n: int) -> tuple[np.ndarray, list[int]]:
    """Parent of every node in the tree rooted at UAV 0, and the breadth-first order."""
    parent = np.full(n, -1)
    order = [0]
    parent[0] = 0
    for node in order:
        for other in neighbours[node]:
            if parent[other] < 0:
                parent[other] = node
                order.append(other)
    return parent, order


def warm_start_vector(
    data: dict[str, Any], problem_data: dict[str, Any], targets: np.ndarray, tree: np.ndarray
) -> np.ndarray | None:
    """The column vector of cvxpy's conic form for a plan (targets on a spanning ``tree``).

    ``data`` is :func:`build_misocp`'s, with the original ``"positions"`` added. Returns None
    when a tree edge is not a candidate pair.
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
