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

A nearest-neighbour bound ((D_i - R) / 2 for the distance D_i of a point to its nearest other
point) also holds but is dominated by ``mst-bottleneck``: the nearest-neighbour edge of every
point belongs to some EMST, so D_i <= L. It is therefore not offered separately.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from usnet_opt._validation import as_positions, check_int, check_positive
from usnet_opt.errors import TooFewUAVsError, parameter_message
from usnet_opt.graph import is_connected, minimum_spanning_tree_edges
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

__all__ = [
    "mst_bottleneck_bound",
    "line_optimum",
    "projection_bound",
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
    bounds = {"mst-bottleneck": mst, "projection": projection}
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
