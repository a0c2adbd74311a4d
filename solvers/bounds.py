"""Certified lower bounds on the optimum of problem P1 (eq. optimization_single).

P1: given the positions p_1..p_n of the remaining UAVs, choose x_1..x_n that form one connected
network under the link model (constraint optimization_single-a) and minimise
J_s = max_i ||x_i - p_i||. Every bound below holds for every link model whose ``range`` R is the
largest linking distance (no pair farther apart than R is linked; this is the contract of
:class:`usnet_opt.links.LinkModel`, so it covers the 120 m threshold and the CLEC of eq. (CL)).

Bounds
------
``mst-bottleneck``
    (L - R) / 2 where L is the longest edge of a Euclidean minimum spanning tree of the p_i.
``projection``
    max over unit directions u of the exact optimum of P1 projected onto the line along u; it
    is exact for collinear swarms (e.g. three collinear points at spacing D > R give D - R,
    twice the MST bound).
``stars``
    every UAV holds all its links from one place within J_s of it, so it can serve only the
    neighbours whose (J_s + R)-disks meet there, and a spanning tree must fit those capacities
    (:func:`star_bound`, a bisection over a flow check). Measured on the N = 1,000 benchmark
    (issue 29): 800 destroyed, case 2, 81.8 -> 104.1 m; 900 destroyed, case 2, 90.7 -> 101.5 m;
    the 90%-destroyed 2,000-UAV swarm of seed 0, 133.3 -> 149.6 m; nothing on dense remnants,
    where its first check (the stars around the UAVs' own positions) passes at once.
``relays``
    a region of UAVs far from the rest needs relays, and only its own UAVs nearer the rest can be
    them (:func:`solvers.relay_bounds.relay_bound`); it holds every line bound of a 1-Lipschitz
    map, the projection's among them, over the regions it tries.

A nearest-neighbour bound ((D_i - R) / 2 for the distance D_i of a point to its nearest other
point) also holds but is dominated by ``mst-bottleneck``: the nearest-neighbour edge of every
point belongs to some EMST, so D_i <= L. It is therefore not offered separately.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize, sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

from usnet_opt._validation import as_positions, check_int, check_positive
from usnet_opt.errors import TooFewUAVsError, parameter_message
from usnet_opt.graph import is_connected, minimum_spanning_tree_edges
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

from solvers.relay_bounds import relay_bound

__all__ = [
    "mst_bottleneck_bound",
    "line_optimum",
    "projection_bound",
    "star_capacities",
    "stars_admit",
    "star_bound",
    "BoundReport",
    "lower_bounds",
    "best_lower_bound",
]


def _positions(positions: np.ndarray, owner: str) -> np.ndarray:
    positions = as_positions(positions, owner)
    if positions.shape[0] < 2:
        raise TooFewUAVsError(parameter_message("positions", owner, "at least 2 UAVs", f"{positions.shape[0]} UAVs"))
    return positions


def _safety(values: np.ndarray, link_range: float, n: int) -> float:
    # The bounds are differences of sums of floats; subtracting a few ulps of the magnitudes
    # involved keeps them certified despite rounding.
    return float(8.0 * np.finfo(float).eps * (float(np.max(np.abs(values))) + n * link_range + 1.0))


def mst_bottleneck_bound(positions: np.ndarray, *, link_range: float) -> float:
    """The cut bound J_s >= (L - R) / 2, L the bottleneck (longest) edge of a Euclidean MST.

    Parameters
    ----------
    positions : array (n, 3), n >= 2
        Current positions p_i of the remaining UAVs.
    link_range : float
        R, the largest linking distance of the link model.

    Returns
    -------
    float
        max(0, (L - R) / 2).

    Notes
    -----
    Proof. Remove the bottleneck edge (a, b) of length L from the MST; it splits the UAVs into
    two sides S and S'. By the cut property of minimum spanning trees, (a, b) is a lightest pair
    across (S, S'), so ||p_i - p_j|| >= L for every i in S, j in S'. A connected final network
    has a link (i, j) across the cut, so ||x_i - x_j|| <= R. With t = J_s,
    L <= ||p_i - p_j|| <= ||p_i - x_i|| + ||x_i - x_j|| + ||x_j - p_j|| <= 2 t + R,
    hence t >= (L - R) / 2. It is tight for two UAVs: moving both by (L - R) / 2 towards each
    other links them.

    Examples
    --------
    >>> round(mst_bottleneck_bound(np.array([[0, 0, 0], [200.0, 0, 0]]), link_range=120), 9)
    40.0
    """
    positions = _positions(positions, "mst_bottleneck_bound")
    link_range = check_positive(link_range, "link_range", "mst_bottleneck_bound")
    _, lengths = minimum_spanning_tree_edges(positions)
    value = (float(lengths.max()) - link_range) / 2.0
    return float(max(0.0, value - _safety(lengths, link_range, 2)))


def line_optimum(coordinates: np.ndarray, *, link_range: float) -> float:
    """Exact optimum of P1 on a line: points q_k move by at most t and must end connected.

    Returns ``max(0, max_{i<j} (q_(j) - q_(i) - (j - i) R) / 2)`` over the sorted coordinates.

    Notes
    -----
    Proof. (1) Order: a feasible assignment of final points to the q's can be replaced by the
    sorted one (the k-th smallest final point to the k-th smallest q): the set of final points
    is unchanged, hence so is connectivity, and for intervals [q - t, q + t] of equal width the
    sorted matching is feasible whenever any matching is. (2) Points on a line form a connected
    threshold-R graph iff consecutive sorted points are at most R apart. So feasibility of t is
    the system of difference constraints x_(k-1) <= x_(k) <= x_(k-1) + R, |x_(k) - q_(k)| <= t,
    which is feasible iff it has no negative cycle; its only possible negative cycles give
    (q_(j) - t) - (q_(i) + t) > (j - i) R for some i < j. Hence the optimum is the formula
    above (computed in O(n log n) with a running minimum).

    Examples
    --------
    >>> round(line_optimum(np.array([0.0, 200.0, 400.0]), link_range=120), 9)
    80.0
    """
    q = np.sort(np.asarray(coordinates, dtype=float).ravel())
    if q.size < 2:
        return 0.0
    w = q - link_range * np.arange(q.size)
    rise = w[1:] - np.minimum.accumulate(w[:-1])
    return float(max(0.0, float(rise.max()) / 2.0 - _safety(q, link_range, q.size)))


def _unit(vectors: np.ndarray) -> np.ndarray:
    vectors = np.atleast_2d(np.asarray(vectors, dtype=float))
    norms = np.linalg.norm(vectors, axis=1, keepdims=True)
    keep = norms[:, 0] > 0
    return vectors[keep] / norms[keep]


def _angles_to_unit(angles: np.ndarray) -> np.ndarray:
    theta, phi = angles
    return np.array([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)])


def projection_bound(
    positions: np.ndarray,
    *,
    link_range: float,
    directions: np.ndarray | None = None,
    n_random: int = 64,
    refine: bool = True,
    seed: int | None = 0,
) -> tuple[float, np.ndarray]:
    """The projection bound: J_s >= line_optimum(p . u) for every unit direction u.

    Parameters
    ----------
    positions : array (n, 3), n >= 2
    link_range : float
        R.
    directions : array (k, 3), optional
        Directions to try. By default: the coordinate axes, the principal axes of the swarm,
        the directions of the eight longest MST edges and of the farthest pair from the first
        UAV, and ``n_random`` seeded random directions.
    n_random : int
        Number of random directions added to the default set.
    refine : bool
        Improve the best three directions by a Nelder-Mead search over the sphere (any
        direction gives a valid bound, so a local search only tightens it).
    seed : int or None
        Seed of the random directions.

    Returns
    -------
    (float, ndarray (3,))
        The bound and the direction that gave it.

    Notes
    -----
    Proof. Let x be feasible for P1 with value t and u a unit vector. Projections do not
    increase distances, |u.(x_i - x_j)| <= ||x_i - x_j||, so every link of x projects to a pair
    at most R apart and the projected points u.x_i form a connected threshold-R graph on the
    line; and |u.x_i - u.p_i| <= ||x_i - p_i|| <= t. So (u.x_i) is feasible for the line
    problem of the points u.p_i with value <= t, whose exact optimum is
    :func:`line_optimum`; hence t >= line_optimum(P u).
    """
    positions = _positions(positions, "projection_bound")
    link_range = check_positive(link_range, "link_range", "projection_bound")
    n_random = check_int(n_random, "n_random", "projection_bound", minimum=0)
    if directions is None:
        rng = np.random.default_rng(seed)
        centred = positions - positions.mean(axis=0)
        principal = np.linalg.svd(centred, full_matrices=False)[2]
        edges, _ = minimum_spanning_tree_edges(positions)
        longest = edges[-8:]
        far = int(np.argmax(np.linalg.norm(positions - positions[0], axis=1)))
        candidates = [
            np.eye(3),
            principal,
            positions[longest[:, 1]] - positions[longest[:, 0]],
            (positions[far] - positions[0])[None, :],
            rng.normal(size=(n_random, 3)),
        ]
        directions = np.vstack(candidates)
    units = _unit(directions)
    if units.shape[0] == 0:
        raise ValueError(parameter_message("directions", "projection_bound", "non-zero vectors", "only zeros"))
    values = np.array([line_optimum(positions @ u, link_range=link_range) for u in units])
    best = int(np.argmax(values))
    best_value, best_direction = float(values[best]), units[best]
    if refine and best_value > 0.0:
        for start in np.argsort(values)[::-1][:3]:
            u = units[start]
            angles = np.array([np.arccos(np.clip(u[2], -1.0, 1.0)), np.arctan2(u[1], u[0])])
            found = optimize.minimize(
                lambda a: -line_optimum(positions @ _angles_to_unit(a), link_range=link_range),
                angles,
                method="Nelder-Mead",
                options={"maxiter": 200, "xatol": 1e-6, "fatol": 1e-9},
            )
            direction = _angles_to_unit(found.x)
            # Re-evaluate at the returned direction: the bound is what that direction certifies.
            value = line_optimum(positions @ direction, link_range=link_range)
            if value > best_value:
                best_value, best_direction = value, direction
    return best_value, best_direction


def _plane_basis(positions: np.ndarray) -> np.ndarray:
    """Two orthonormal rows spanning the swarm's principal plane (projecting onto any plane is 1-Lipschitz)."""
    centred = positions - positions.mean(axis=0)
    return np.linalg.svd(centred, full_matrices=False)[2][:2]


def _reach_lists(positions: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """CSR of the pairs at most ``radius`` apart (a little beyond it: more pairs only weaken the check)."""
    n = positions.shape[0]
    pairs = cKDTree(positions).query_pairs(radius * (1.0 + 1e-9) + 1e-9, output_type="ndarray").reshape(-1, 2)
    ends = np.concatenate([pairs, pairs[:, ::-1]])
    graph = sparse.csr_matrix((np.ones(len(ends), dtype=np.int8), (ends[:, 0], ends[:, 1])), shape=(n, n))
    graph.sort_indices()
    return graph.indptr.astype(np.int64), graph.indices.astype(np.int64)


def _largest_star(centre: np.ndarray, others: np.ndarray, tau: float, reach: float) -> int:
    """Upper estimate of max over x in B(centre, tau) of #{j : ||x - others_j|| <= reach}, in the plane.

    The deepest region of the disks is an intersection of disks; it has a vertex on two of the
    circles, or it is the disk B(centre, tau) itself (a disk of radius ``reach`` > tau cannot lie
    inside it), so the pairwise intersection points and one point of that disk are enough. A
    slack of a micrometre in every containment test only overestimates the count.
    """
    if len(others) == 0:
        return 0
    centres = np.vstack([centre[None, :], others])
    radii = np.concatenate([[tau], np.full(len(others), reach)])
    first, second = np.triu_indices(len(centres), k=1)
    offset = centres[second] - centres[first]
    distance = np.linalg.norm(offset, axis=1)
    slack = 1e-6 * (1.0 + reach)
    meet = (distance > 0) & (distance <= radii[first] + radii[second] + slack) \
        & (distance >= np.abs(radii[first] - radii[second]) - slack)
    offset, distance, r1, r2, base = offset[meet], distance[meet], radii[first][meet], radii[second][meet], centres[first][meet]
    along = (r1**2 - r2**2 + distance**2) / (2.0 * distance)
    height = np.sqrt(np.maximum(r1**2 - along**2, 0.0))
    unit = offset / distance[:, None]
    normal = np.column_stack([-unit[:, 1], unit[:, 0]])
    middle = base + along[:, None] * unit
    points = np.vstack([middle + height[:, None] * normal, middle - height[:, None] * normal,
                        centre[None, :] + np.array([[tau, 0.0]])])
    points = points[np.linalg.norm(points - centre, axis=1) <= tau + slack]
    if len(points) == 0:
        return 0
    inside = np.linalg.norm(points[:, None, :] - others[None, :, :], axis=2) <= reach + slack
    return int(inside.sum(axis=1).max())


def star_capacities(
    positions: np.ndarray,
    tau: float,
    *,
    link_range: float,
    reach: tuple[np.ndarray, np.ndarray] | None = None,
    uavs: np.ndarray | None = None,
) -> np.ndarray:
    """K_i(tau): an upper estimate of the most links UAV i can hold with every UAV within tau of it.

    The largest number of disks B(P p_j, tau + R), j within 2 tau + R of i, with a common point
    in B(P p_i, tau), P the projection onto the swarm's principal plane (:func:`star_bound`).
    ``reach`` is the CSR of the pairs within 2 tau + R when already known; ``uavs`` limits the
    work to those UAVs (the others get 0).
    """
    start, neighbours = reach if reach is not None else _reach_lists(positions, 2.0 * tau + link_range)
    planar = (positions - positions.mean(axis=0)) @ _plane_basis(positions).T
    capacity = np.zeros(positions.shape[0], dtype=np.int64)
    for i in range(positions.shape[0]) if uavs is None else uavs.tolist():
        capacity[i] = _largest_star(planar[i], planar[neighbours[start[i]:start[i + 1]]], tau, tau + link_range)
    return capacity


def _central_stars(positions: np.ndarray, tau: float, link_range: float, start: np.ndarray,
                   neighbours: np.ndarray) -> np.ndarray:
    """A lower estimate of K_i(tau): the UAVs within tau + R of p_i itself (x_i = p_i)."""
    owners = np.repeat(np.arange(positions.shape[0]), np.diff(start))
    close = np.linalg.norm(positions[owners] - positions[neighbours], axis=1) <= tau + link_range
    return np.bincount(owners[close], minlength=positions.shape[0]).astype(np.int64)


def _parent_flow(capacity: np.ndarray, start: np.ndarray, neighbours: np.ndarray, root: int | None) -> tuple[int, Any]:
    """Max flow of "every UAV (but ``root``) picks a parent it can link to, UAV j takes at most
    capacity_j - 1 children (the root capacity_root)"; the flow value and SciPy's result."""
    n = capacity.shape[0]
    demand = np.ones(n, dtype=np.int32)
    supply = np.maximum(capacity - 1, 0).astype(np.int32)
    if root is not None:
        demand[root] = 0
        supply[root] = capacity[root]
    sink = 2 * n + 1
    owners = np.repeat(np.arange(n), np.diff(start))
    # Middle arcs get capacity n (infinite for this flow), so a minimum cut holds no middle arc.
    rows = np.concatenate([np.zeros(n, dtype=np.int64), 1 + owners, 1 + n + np.arange(n)])
    cols = np.concatenate([1 + np.arange(n), 1 + n + neighbours, np.full(n, sink)])
    values = np.concatenate([demand, np.full(len(owners), n, dtype=np.int32), supply])
    keep = values > 0
    graph = sparse.csr_matrix((values[keep].astype(np.int32), (rows[keep], cols[keep])), shape=(sink + 1, sink + 1))
    result = csgraph.maximum_flow(graph, 0, sink)
    return int(result.flow_value), (graph, result)


def _deficient_uavs(n: int, graph: sparse.csr_matrix, result: Any) -> np.ndarray:
    """UAVs on the source side of a minimum cut of :func:`_parent_flow`: the demanders that
    cannot all be served and the suppliers they can reach (all full)."""
    residual = (graph - result.flow).tocsr()
    residual.data[residual.data < 0] = 0
    residual.eliminate_zeros()
    reached = csgraph.breadth_first_order(residual, 0, directed=True, return_predecessors=False)
    reached = reached[(reached >= 1) & (reached <= 2 * n)]
    return np.unique((reached - 1) % n)


def _capacities_admit(capacity: np.ndarray, start: np.ndarray, neighbours: np.ndarray, max_roots: int) -> bool:
    """The rooted parent check of :func:`star_bound` for these capacities (False: no tree fits them)."""
    n = capacity.shape[0]
    if capacity.min() < 1 or capacity.sum() < 2 * n - 2:
        return False
    value, (graph, result) = _parent_flow(capacity, start, neighbours, None)
    deficit = n - value
    if deficit == 0:
        return True
    if deficit >= 3:
        return False  # a root lowers the demand by one and raises the supply by one
    if _deficient_uavs(n, graph, result).size < n:
        return False  # a root outside the deficient part leaves its deficit as it is
    for root in np.argsort(capacity, kind="stable")[:max_roots]:
        if _parent_flow(capacity, start, neighbours, int(root))[0] < n - 1:
            return False
    return True


def stars_admit(positions: np.ndarray, tau: float, *, link_range: float, max_roots: int = 64) -> bool:
    """False when no plan with J_s <= tau exists by the star argument (:func:`star_bound`); True otherwise.

    The check is first made with the stars centred on the UAVs' own positions, which are at
    most K_i(tau): more capacity only helps the check, so when these pass the exact ones do,
    and dense swarms are done without the planar geometry.
    """
    start, neighbours = _reach_lists(positions, 2.0 * tau + link_range)
    central = _central_stars(positions, tau, link_range, start, neighbours)
    if _capacities_admit(central, start, neighbours, max_roots):
        return True
    # Then with the exact stars of the UAVs whose central ones are small (still at most K_i),
    # and only then with every UAV's: dense swarms have a few isolated UAVs and many crowded ones.
    scarce = np.flatnonzero(central < _SCARCE_STAR)
    capacity = np.maximum(central, star_capacities(positions, tau, link_range=link_range, reach=(start, neighbours),
                                                   uavs=scarce))
    if scarce.size < positions.shape[0] and _capacities_admit(capacity, start, neighbours, max_roots):
        return True
    rest = np.flatnonzero(central >= _SCARCE_STAR)
    capacity = np.maximum(capacity, star_capacities(positions, tau, link_range=link_range, reach=(start, neighbours),
                                                    uavs=rest))
    return _capacities_admit(capacity, start, neighbours, max_roots)


#: Central stars below this size are computed exactly before the check is made with every UAV's.
_SCARCE_STAR = 4


def star_bound(
    positions: np.ndarray,
    *,
    link_range: float,
    lower: float = 0.0,
    upper: float | None = None,
    tolerance: float = 1e-7,
    max_roots: int = 64,
) -> float:
    """The star bound: a plan needs every UAV to hold its links in one place within J_s of it.

    Parameters
    ----------
    positions : array (n, 3), n >= 2
    link_range : float
        R.
    lower : float
        A certified lower bound already known (the search starts there; returned when the
        stars prove nothing more).
    upper : float, optional
        A J_s that the stars admit (e.g. a plan's); found by doubling from ``lower`` when omitted.
    tolerance : float
        Relative width of the final bisection interval.
    max_roots : int
        Roots tried by the rooted check, smallest capacity first (any root is a valid check).

    Returns
    -------
    float
        The largest tau found at which :func:`stars_admit` is False (J_s* > tau), or ``lower``.

    Notes
    -----
    Proof. Let x be a plan with J_s = t <= tau and T a spanning tree of its link graph. (1) A
    tree neighbour j of UAV i has ||x_i - x_j|| <= R and ||x_j - p_j|| <= t, so
    ||x_i - p_j|| <= tau + R and, projecting onto a plane (distances do not grow),
    ||P x_i - P p_j|| <= tau + R with ||P x_i - P p_i|| <= tau. So deg_T(i) <= K_i(tau), the
    largest number of disks B(P p_j, tau + R) with a common point in B(P p_i, tau)
    (:func:`star_capacities`, over the j with ||p_i - p_j|| <= 2 tau + R, which holds for every
    tree neighbour by the triangle inequality). (2) Root T at any UAV r: every other UAV has
    one parent, a tree neighbour; UAV j has deg_T(j) - 1 <= K_j(tau) - 1 children (r: deg_T(r)
    <= K_r(tau)). So the flow of :func:`_parent_flow` with root r carries n - 1 units, for
    every r. Without a root (every UAV demands a parent, every j supplies K_j - 1) the same
    assignment carries n - 1 units less at most one over r's supply, so at least n - 2, and
    the deficit n - F0 <= 2. If a deficient set W of demanders (the source side of a minimum
    cut: |W| - supply(N(W)) = n - F0 >= 1) leaves some UAV r outside W and N(W), rooting at r
    changes neither W's demand nor N(W)'s supply, and the rooted flow falls short. So when the
    check of :func:`stars_admit` fails, no plan has J_s <= tau, and the check only gets easier
    as tau grows (K_i and the pairs grow), so bisection finds the threshold.

    Why: the bottleneck bound lets a UAV move towards each of its neighbours separately; a UAV
    between two gaps, or with more neighbours to serve than one place within tau can reach,
    needs more. The bound is exact for three collinear UAVs (the middle one serves both gaps).

    Examples
    --------
    >>> round(star_bound(np.array([[0.0, 0, 0], [200, 0, 0], [400, 0, 0]]), link_range=120.0), 3)
    80.0
    """
    positions = _positions(positions, "star_bound")
    link_range = check_positive(link_range, "link_range", "star_bound")
    max_roots = check_int(max_roots, "max_roots", "star_bound", minimum=1)
    lower = max(float(lower), 0.0)

    step = max(tolerance * max(lower, link_range), 1e-9)
    if stars_admit(positions, lower + step, link_range=link_range, max_roots=max_roots):
        return lower

    def exact(tau: float, known: np.ndarray | None = None, same: np.ndarray | None = None) -> tuple[bool, np.ndarray]:
        # K_i only grows with tau: where it is equal at both ends of the bisection interval it is
        # that value inside too, so only the other UAVs' stars are computed again.
        reach = _reach_lists(positions, 2.0 * tau + link_range)
        todo = None if same is None else np.flatnonzero(~same)
        capacity = star_capacities(positions, tau, link_range=link_range, reach=reach, uavs=todo)
        if known is not None and same is not None:
            capacity[same] = known[same]
        return _capacities_admit(capacity, *reach, max_roots), capacity

    low = lower + step
    _, at_low = exact(low)
    high = max(float(upper), low) if upper is not None else max(2.0 * low, link_range)
    passed, at_high = exact(high)
    while not passed:
        low, at_low, high = high, at_high, 2.0 * high
        passed, at_high = exact(high)
    while high - low > tolerance * high:
        middle = 0.5 * (low + high)
        passed, at_middle = exact(middle, at_low, at_low == at_high)
        if passed:
            high, at_high = middle, at_middle
        else:
            low, at_low = middle, at_middle
    return float(low)


@dataclass(frozen=True)
class BoundReport:
    """The best certified lower bound and every bound computed.

    Attributes
    ----------
    value : float
        max of ``bounds`` (metres).
    name : str
        Which bound gave ``value`` (``"connected"`` when the swarm is already connected, where
        the optimum is 0).
    bounds : dict[str, float]
    details : dict
        JSON-ready extras (the projection direction).
    """

    value: float
    name: str
    bounds: dict[str, float]
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"lower_bound": self.value, "bound": self.name, "bounds": dict(self.bounds), **self.details}


def lower_bounds(
    positions: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    seed: int | None = 0,
) -> BoundReport:
    """All certified lower bounds of this module for ``positions`` under ``link_model``."""
    positions = _positions(positions, "lower_bounds")
    link_range = float(link_model.range)
    if is_connected(positions, link_model):
        return BoundReport(0.0, "connected", {"connected": 0.0})
    mst = mst_bottleneck_bound(positions, link_range=link_range)
    projection, direction = projection_bound(positions, link_range=link_range, seed=seed)
    relays, _ = relay_bound(positions, link_range=link_range)
    # The stars start where the others end: they only add what those do not prove (a tie
    # keeps the earlier name).
    stars = star_bound(positions, link_range=link_range, lower=max(mst, projection, relays))
    bounds = {"mst-bottleneck": mst, "projection": projection, "relays": relays, "stars": stars}
    name = max(bounds, key=lambda key: bounds[key])
    return BoundReport(bounds[name], name, bounds, {"projection_direction": direction.tolist()})


def best_lower_bound(
    positions: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    seed: int | None = 0,
) -> tuple[float, str]:
    """The best certified lower bound on the optimal J_s and the name of the bound that gave it.

    Examples
    --------
    >>> value, name = best_lower_bound(np.array([[0, 0, 0], [200, 0, 0], [400, 0, 0.0]]))
    >>> round(value, 9), name
    (80.0, 'projection')
    """
    report = lower_bounds(positions, link_model=link_model, seed=seed)
    return report.value, report.name
