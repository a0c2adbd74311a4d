"""The relay bound: a region of UAVs far from the rest needs relays, and it has only its own.

A certified lower bound on the optimum J_s* of problem P1 (eq. optimization_single) for
dispersed remnants, where one gap is not what decides the optimum: a UAV far from the others
needs a chain of relays back to them, and those relays must be UAVs that are themselves on the
way. The cut bound (:func:`solvers.bounds.mst_bottleneck_bound`) sees one gap; the projection
bound (:func:`solvers.bounds.projection_bound`) counts the relays of a chain, but along one line,
where the UAVs beside the chain, whichever way they lie, fill the gaps of the projection. The
relay bound counts a relay only when it is nearer to the rest of the swarm than the UAV it
serves.

For a region W of UAVs (not all of them) and L the others, let r_c be the distance of UAV c in
W to the nearest UAV of L, and r_(1) <= r_(2) <= ... the sorted values. Then, with R the link
range (:func:`region_relay_bound`)::

    J_s* >= max_k (r_(k) - k R) / 2.

k = 1 is the cut bound of the cut (W, L); for three UAVs on a line at spacing D, W the two
farther from the first, it is D - R, the optimum. :func:`relay_bound` takes the best over the
regions made of a UAV and its nearest neighbours, and over their complements (the reduction in
:func:`region_relay_bound`'s notes shows that the line bound of any 1-Lipschitz map, the
projection's among them, is at most some region's).

On the N = 1,000 benchmark's first 950-destroyed case it raises the a-priori bound from 161.2 to
197.7 m (SCIP's MISOCP had proved 178.8 m in 60 s), in 0.01 s of one core; the table of the
first 10 cases at 800, 900 and 950 destroyed is in ``benchmarks/RESULTS.md`` (issue 29).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from usnet_opt._validation import as_positions, check_int, check_positive
from usnet_opt.errors import InvalidParameterError, TooFewUAVsError, parameter_message

__all__ = ["region_relay_bound", "relay_bound", "DEFAULT_REGION_SIZE", "RESTS_UP_TO"]

#: Regions of :func:`relay_bound` hold at most this many UAVs (a UAV and its nearest
#: neighbours). On the N = 1,000 benchmark's cases at 900 and 950 destroyed the best region had
#: at most a handful of UAVs, or all but a UAV and its 31 nearest; larger ones count too many
#: relays to prove more.
DEFAULT_REGION_SIZE = 32

#: The regions "all but a UAV and its nearest" are tried up to this many UAVs (their search
#: costs n^2 region_size distances: 2.2 s of one core at 950 UAVs, 0.05 s at 200); from there
#: up the remnants of the benchmarks are dense enough that the cut bound decides (the same
#: threshold as :data:`solvers.limits.LARGE_SWARM`, whose note gives the N = 1,000 benchmark's
#: cases with more UAVs left as proven by the a-priori bounds and the first plan).
RESTS_UP_TO = 400


def _checked(positions: np.ndarray, link_range: float, owner: str) -> tuple[np.ndarray, float]:
    positions = as_positions(positions, owner)
    if positions.shape[0] < 2:
        raise TooFewUAVsError(parameter_message("positions", owner, "at least 2 UAVs", f"{positions.shape[0]} UAVs"))
    return positions, check_positive(link_range, "link_range", owner)


def _safety(positions: np.ndarray, link_range: float) -> float:
    # The bound is a difference of a distance and a multiple of R: a few ulps of the magnitudes
    # involved below the computed value keep it certified despite rounding.
    span = float(np.max(np.abs(positions))) if positions.size else 0.0
    return float(16.0 * np.finfo(float).eps * (span + positions.shape[0] * link_range + 1.0))


def _best_over_counts(sorted_distances: np.ndarray, link_range: float) -> float:
    """max_k (r_(k) - k R) / 2 over the rows' finite entries (``inf`` pads a row: its k are skipped)."""
    counts = np.arange(1, sorted_distances.shape[-1] + 1)
    values = np.where(np.isfinite(sorted_distances), (sorted_distances - counts * link_range) / 2.0, -np.inf)
    return values.max(axis=-1)


def region_relay_bound(positions: np.ndarray, region: np.ndarray, *, link_range: float) -> float:
    """The relay bound of one region W: max_k (r_(k) - k R) / 2, r_c the distance of c in W to the others.

    Parameters
    ----------
    positions : array (n, 3), n >= 2
        Current positions p_i of the remaining UAVs.
    region : array (n,) of bool, or of UAV indices
        W: at least one UAV, not all of them.
    link_range : float
        R, the largest linking distance of the link model.

    Returns
    -------
    float
        max(0, max_k (r_(k) - k R) / 2), a few ulps below it.

    Raises
    ------
    InvalidParameterError
        For a region that is empty or holds every UAV, or a bad link range.

    Notes
    -----
    Proof. Let x be a connected plan with J_s = t (every ||x_i - p_i|| <= t, and the graph of
    the pairs with ||x_i - x_j|| <= R connected), b the UAV of W with r_b = r_(k) = D, and
    phi(y) = min(D, min over l in L of ||y - p_l||), a 1-Lipschitz function of y (a minimum of
    distances, clipped). The values y_i = phi(x_i) satisfy |y_i - phi(p_i)| <= t; for l in L,
    phi(p_l) = 0, so y_l <= t; phi(p_b) = D, so y_b >= D - t. A link (i, j) of x has
    |y_i - y_j| <= ||x_i - x_j|| <= R, so, the graph being connected, the sorted values y have
    consecutive gaps of at most R. Suppose D - 2t > 0. Between the largest value <= t and the
    smallest value >= D - t (at least one of each: y_l and y_b) lie the values in (t, D - t), of
    M UAVs say, so the M + 1 gaps between them, each at most R, span at least D - 2t:
    (M + 1) R >= D - 2t. A UAV c with y_c in (t, D - t) has phi(p_c) in (0, D) (it is within t of
    y_c), so c is in W, c is not b, and r_c < D = r_(k): at most k - 1 UAVs, M <= k - 1 (ties
    with r_b are not counted, so this holds for every k in the sorted order). Hence
    k R >= D - 2t, t >= (r_(k) - k R) / 2; when D - 2t <= 0 this holds too, as k R > 0.

    Every 1-Lipschitz map phi to a line gives a bound, line_optimum(phi(p)) (the projection
    bound's proof, with phi for the projection), and each is at most a region's: its term for a
    pair a, b with q = phi(p), q_a <= q_b, is (q_b - q_a - (j - i) R) / 2 with at least the
    UAVs with q_a < q_c < q_b between the positions i and j of the sorted order. Take W the UAVs
    with q_c > q_a; then r_c >= q_c - q_a (Lipschitz), so the UAVs of W with r_c < q_b - q_a all
    have q_a < q_c < q_b, and with k one more than their number, r_(k) >= q_b - q_a (b itself
    has r_b >= q_b - q_a) and k <= j - i: the region's term (r_(k) - k R) / 2 is at least the
    pair's.

    Examples
    --------
    >>> points = np.array([[0.0, 0, 0], [200, 0, 0], [400, 0, 0]])
    >>> round(region_relay_bound(points, np.array([1, 2]), link_range=120.0), 6)
    80.0
    """
    positions, link_range = _checked(positions, link_range, "region_relay_bound")
    n = positions.shape[0]
    region = np.asarray(region)
    if region.dtype == bool:
        if region.shape != (n,):
            raise InvalidParameterError(parameter_message("region", "region_relay_bound",
                                                          f"a boolean mask of shape ({n},)", f"shape {region.shape}"))
        inside = region
    else:
        indices = region.astype(np.int64).ravel()
        if indices.size and (indices.min() < 0 or indices.max() >= n or not np.array_equal(indices, region.ravel())):
            raise InvalidParameterError(parameter_message("region", "region_relay_bound",
                                                          f"UAV indices in [0, {n})", region.tolist()))
        inside = np.zeros(n, dtype=bool)
        inside[indices] = True
    if not inside.any() or inside.all():
        raise InvalidParameterError(parameter_message("region", "region_relay_bound",
                                                      "at least one UAV and not all of them", f"{int(inside.sum())} of {n}"))
    # Each region UAV's nearest UAV of the rest, from SciPy's KD-tree: no |W| x |L| array.
    gaps = np.asarray(cKDTree(positions[~inside]).query(positions[inside])[0], dtype=float).reshape(-1)
    value = float(_best_over_counts(np.sort(gaps), link_range))
    return max(0.0, value - _safety(positions, link_range))


def _small_regions(positions: np.ndarray, distances: np.ndarray, neighbours: np.ndarray,
                   link_range: float) -> tuple[float, np.ndarray]:
    """The best region W of a UAV b and its j - 1 nearest (j < n): (value from the search, W)."""
    n, width = neighbours.shape
    size = width - 1
    best_value, best_region = -np.inf, neighbours[0, :1]
    sizes = np.arange(1, size + 1)
    for b in range(n):
        members = neighbours[b, :size]
        # rank[v]: the region sizes j > rank[v] hold v (size: never).
        rank = np.full(n, size)
        rank[members] = np.arange(size)
        # For region size j, member c's distance to the rest is its first neighbour of rank >= j.
        outside = rank[neighbours[members]][:, None, :] >= sizes[None, :, None]  # (member, j, neighbour)
        first = outside.argmax(axis=2)
        gaps = np.take_along_axis(distances[members], first, axis=1)  # (member, j)
        gaps = np.where(np.arange(size)[:, None] < sizes[None, :], gaps, np.inf).T  # (j, member)
        values = _best_over_counts(np.sort(gaps, axis=1), link_range)
        j = int(np.argmax(values))
        if values[j] > best_value:
            best_value, best_region = float(values[j]), members[: j + 1].copy()
    return best_value, best_region


def _small_rests(positions: np.ndarray, neighbours: np.ndarray, link_range: float) -> tuple[float, np.ndarray]:
    """The best region W whose rest L is a UAV b and its j - 1 nearest (j < n): (value, W)."""
    n, width = neighbours.shape
    size = width - 1
    # Only the sorted distances r_(k) with r_(k) > k R can prove anything, and none exceeds the
    # swarm's diameter (at most the bounding box's diagonal): the smallest ``keep`` suffice.
    diagonal = float(np.linalg.norm(np.ptp(positions, axis=0)))
    keep = int(min(n, np.ceil(diagonal / link_range) + 1))
    best_value, best_rest = -np.inf, neighbours[0, :1]
    counts = np.arange(1, keep + 1)[:, None]
    for b in range(n):
        members = neighbours[b, :size]
        # gaps[c, j]: distance of UAV c to the rest made of the first j + 1 members.
        gaps = np.minimum.accumulate(np.linalg.norm(positions[:, None, :] - positions[members][None, :, :], axis=2), axis=1)
        gaps[members, :] = np.where(np.arange(size)[None, :] >= np.arange(size)[:, None], np.inf, gaps[members, :])
        if keep < n:
            gaps = np.partition(gaps, keep - 1, axis=0)[:keep]
        ordered = np.sort(gaps, axis=0)
        values = np.where(np.isfinite(ordered), (ordered - counts[: ordered.shape[0]] * link_range) / 2.0, -np.inf).max(axis=0)
        j = int(np.argmax(values))
        if values[j] > best_value:
            best_value, best_rest = float(values[j]), members[: j + 1].copy()
    region = np.ones(n, dtype=bool)
    region[best_rest] = False
    return best_value, np.flatnonzero(region)


def relay_bound(positions: np.ndarray, *, link_range: float,
                region_size: int = DEFAULT_REGION_SIZE) -> tuple[float, np.ndarray]:
    """The best relay bound over the regions made of one UAV and its nearest neighbours, or of the others.

    Parameters
    ----------
    positions : array (n, 3), n >= 2
        Current positions p_i of the remaining UAVs.
    link_range : float
        R.
    region_size : int
        For every UAV b and every j = 1 .. min(region_size, n - 1), with N_j(b) the set of b and
        its j - 1 nearest neighbours, the regions W = N_j(b) and (up to :data:`RESTS_UP_TO` UAVs)
        W = all but N_j(b) are tried (>= 1).

    Returns
    -------
    (float, ndarray of int)
        The bound (:func:`region_relay_bound` of the best region, a certified lower bound on
        J_s*) and that region's UAVs.

    Raises
    ------
    TooFewUAVsError
        With fewer than 2 UAVs.
    InvalidParameterError
        For bad positions, link range or region size.

    Notes
    -----
    Validity is :func:`region_relay_bound`'s: the search only picks the region, whose value is
    then recomputed from the positions. The distance of a small region's UAV c to the others is
    the first of c's ``region_size`` nearest neighbours outside the region (one is: the region
    holds at most region_size - 1 UAVs besides c); for a small rest it is the running minimum
    of the distances to the rest's UAVs. Both families matter: a far corner of a few UAVs needs
    relays from the rest (small regions), and a few UAVs that the whole swarm must reach need
    relays from everyone around them (small rests; on the N = 1,000 benchmark's second
    950-destroyed case 177.8 m against 198.9 m). Cost, one core, region size 32: 0.02 s at 100
    UAVs, 0.07 s at 200, 0.07 s at 950 (the small regions alone).

    Examples
    --------
    >>> points = np.array([[0.0, 0, 0], [200, 0, 0], [400, 0, 0], [0, 900, 0]])
    >>> round(relay_bound(points, link_range=120.0)[0], 6)
    390.0
    """
    positions, link_range = _checked(positions, link_range, "relay_bound")
    region_size = check_int(region_size, "region_size", "relay_bound", minimum=1)
    n = positions.shape[0]
    size = min(region_size, n - 1)
    # Each UAV's size + 1 nearest, itself first (a duplicate position may come first instead:
    # any set of nearest neighbours is a region).
    distances, neighbours = cKDTree(positions).query(positions, k=size + 1)
    distances = np.asarray(distances, dtype=float).reshape(n, size + 1)
    neighbours = np.asarray(neighbours, dtype=np.int64).reshape(n, size + 1)
    small, small_region = _small_regions(positions, distances, neighbours, link_range)
    rest, rest_region = _small_rests(positions, neighbours, link_range) if n <= RESTS_UP_TO else (-np.inf, None)
    region = small_region if small >= rest else rest_region
    return region_relay_bound(positions, region, link_range=link_range), np.sort(region)
