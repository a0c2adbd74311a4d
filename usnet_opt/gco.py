"""The graph convolution operator (GCO) of eq. (virtual_gcn_equ) and its iteration to k*.

G(X) = (I - H L_v) X with H = epsilon / ||A_v||_inf. Proposition 1 of the paper states that G
is a contraction on the mean-constrained space for 0 < H <= 1/||A_v||_inf, so that iterating G
gathers the RUAVs towards their centroid; k* is the first iterate whose graph under the link
model is connected (Sec. III-A, eq. q*), and L_max the largest displacement it implies.

:func:`propagation_matrix` is the one implementation of I - H L_v; the GCN layers of
``usnet_opt.gcn`` take it from here.

Scale. Above :data:`SPARSE_GCO_MIN_N` UAVs :func:`iterate_to_connected` builds the VRG in CSR form
(``virtual_graph(..., representation="sparse")``, a KD-tree radius query) and iterates with a CSR
I - H L_v, so no n x n array is made. What this saves is the dense arrays, not the edges: the
VRG holds every pair within d_v, and at the paper's eta = 0.3 (swapped reading, paper density)
that is about 40% of all pairs at every n (41% at n = 1000), so the CSR matrix takes about
0.4 n^2 x 12 bytes (float64 value and int32 column index), about 60% of a dense float64 matrix,
and one iteration costs 0.8 n^2 multiply-adds; only a small eta (d_v near d_min) makes the VRG
sparse in edges.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy import sparse

from usnet_opt._validation import COORDINATE_LIMIT_M, as_positions, check_int, check_positive
from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.graph import DEFAULT_ETA_READING, EtaReading, VirtualGraph, is_connected, virtual_graph
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

__all__ = [
    "SPARSE_GCO_MIN_N",
    "step_size",
    "propagation_matrix",
    "gco_step",
    "GCOResult",
    "iterate_to_connected",
]


#: Above this many UAVs the GCO's VRG and propagation matrix are CSR (no n x n array); up to it
#: dense, as every stored result at the paper's sizes was computed.
SPARSE_GCO_MIN_N = 500


def step_size(graph: VirtualGraph, epsilon: float = 1.0) -> float:
    """H = epsilon / ||A_v||_inf (Sec. III-A).

    Raises
    ------
    InvalidParameterError
        When epsilon is not positive, or the VRG has no edge (||A_v||_inf = 0).
    """
    epsilon = check_positive(epsilon, "epsilon", "step_size")
    norm = graph.adjacency_inf_norm
    if norm <= 0:
        raise InvalidParameterError(
            "The 'graph' parameter of step_size must have at least one edge. Got a virtual graph with none instead."
        )
    return epsilon / norm


def propagation_matrix(
    graph: VirtualGraph,
    epsilon: float = 1.0,
    *,
    representation: Literal["auto", "dense", "sparse"] = "auto",
) -> np.ndarray | sparse.csr_matrix:
    """I - H L_v with H = epsilon / ||A_v||_inf: the matrix of the GCO and of every GCN layer.

    Dense for dense virtual graphs, CSR for sparse ones (or as requested). The CSR form of a
    sparse VRG is built without any n x n array; its size is that of the VRG's edge set (see the
    module docstring: about 0.4 n^2 entries at eta = 0.3).

    Parameters
    ----------
    graph : VirtualGraph
    epsilon : float
        H = epsilon / ||A_v||_inf (Proposition 1 needs 0 < epsilon <= 1 for a contraction).
    representation : {"auto", "dense", "sparse"}
        ``"auto"``: the form of ``graph.laplacian``.

    Returns
    -------
    ndarray (n, n) or scipy.sparse.csr_matrix
        Symmetric, rows summing to 1.

    Raises
    ------
    InvalidParameterError
        For an unknown ``representation``, a non-positive ``epsilon`` or a VRG without edges.

    Examples
    --------
    >>> from usnet_opt.graph import virtual_graph
    >>> g = virtual_graph(np.array([[0, 0, 0], [200, 0, 0.0]]), eta=1.0)
    >>> propagation_matrix(g, 0.5).tolist()
    [[0.5, 0.5], [0.5, 0.5]]
    """
    if representation not in ("auto", "dense", "sparse"):
        raise InvalidParameterError(
            parameter_message("representation", "propagation_matrix", "'auto', 'dense' or 'sparse'", representation)
        )
    h = step_size(graph, epsilon)
    lap = graph.laplacian
    want_sparse = representation == "sparse" or (representation == "auto" and sparse.issparse(lap))
    if want_sparse:
        lap = sparse.csr_matrix(lap, dtype=float)
        return (sparse.identity(lap.shape[0], format="csr") - h * lap).tocsr()
    dense = lap.toarray() if sparse.issparse(lap) else np.asarray(lap, dtype=float)
    return np.eye(dense.shape[0]) - h * dense


def gco_step(positions: np.ndarray, propagation: np.ndarray | sparse.spmatrix) -> np.ndarray:
    """One application G(X) = (I - H L_v) X."""
    return np.asarray(propagation @ positions)


@dataclass(frozen=True)
class GCOResult:
    """Outcome of iterating the GCO until the link-model graph is connected.

    Attributes
    ----------
    positions : ndarray (n, 3)
        X^{k*} when converged, otherwise the last iterate.
    k_star : int or None
        First k >= 0 with a connected iterate (0 when the input is already connected); None
        when the bound was hit or the iteration diverged.
    L_max : float or None
        max_i ||p_i^{k*} - p_i|| (None when not converged).
    converged : bool
    reason : str
        "connected", "already connected", "max_iterations", "diverged" or "oscillates" (the
        iterates repeat every second step and are not connected: no k* exists, see
        :func:`iterate_to_connected`).
    iterations : int
        Iterations performed.
    trajectory : ndarray (iterations + 1, n, 3) or None
        X^0 .. X^last when requested.
    graph : VirtualGraph
    H : float
    """

    positions: np.ndarray
    k_star: int | None
    L_max: float | None
    converged: bool
    reason: str
    iterations: int
    graph: VirtualGraph
    H: float
    trajectory: np.ndarray | None = field(default=None, repr=False)


def iterate_to_connected(
    positions: np.ndarray,
    *,
    eta: float = 0.3,
    epsilon: float = 1.0,
    eta_reading: EtaReading = DEFAULT_ETA_READING,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    max_iterations: int = 10_000,
    record_trajectory: bool = False,
    graph: VirtualGraph | None = None,
) -> GCOResult:
    """Iterate X^k = G(X^{k-1}) until the graph of X^k under ``link_model`` is connected (eq. q*).

    Parameters
    ----------
    positions : array (n, 3), n >= 2
    eta, epsilon : float
        VRG weight (eq. d_range) and step factor H = epsilon / ||A_v||_inf.
    eta_reading : {"printed", "swapped"}
        Reading of eq. (d_range) (:func:`usnet_opt.graph.virtual_distance`).
    link_model : LinkModel
    max_iterations : int
        Bound on the iteration; the result says when it was reached.
    record_trajectory : bool
        Keep every iterate.
    graph : VirtualGraph, optional
        A VRG already built for ``positions`` (saves recomputing it). Without it the VRG is
        dense up to :data:`SPARSE_GCO_MIN_N` UAVs and CSR beyond.

    Returns
    -------
    GCOResult

    Notes
    -----
    Proposition 1 states a contraction for 0 < H <= 1/||A_v||_inf, but at H = 1/||A_v||_inf
    (epsilon = 1, the paper's value) a VRG with a bipartite component whose nodes all have the
    largest degree, two UAVs always, gives I - H L_v the eigenvalue -1: the iterates swap back
    and forth for ever and no k* exists. Once an iterate equals the one two steps before (to
    1e-9 of the swarm's spread) without being connected, the iteration stops with reason
    ``"oscillates"`` instead of running to ``max_iterations`` (which took seconds for nothing).

    Examples
    --------
    >>> apart = np.array([[0.0, 0, 0], [5000.0, 0, 0]])
    >>> result = iterate_to_connected(apart, epsilon=1.0)
    >>> result.reason, result.iterations
    ('oscillates', 2)
    >>> iterate_to_connected(apart, epsilon=0.99).reason
    'connected'
    """
    positions = as_positions(positions, "iterate_to_connected", min_count=2)
    max_iterations = check_int(max_iterations, "max_iterations", "iterate_to_connected", minimum=1)
    if graph is not None and graph.n != positions.shape[0]:
        raise InvalidParameterError(
            parameter_message("graph", "iterate_to_connected", f"a virtual graph of {positions.shape[0]} UAVs", f"one of {graph.n}")
        )
    n = positions.shape[0]
    # Large swarms: the CSR VRG from a KD-tree radius query, so no n x n array (module docstring).
    vrg = graph if graph is not None else virtual_graph(
        positions, eta, eta_reading=eta_reading, representation="sparse" if n > SPARSE_GCO_MIN_N else "auto"
    )
    h = step_size(vrg, epsilon)
    propagation = propagation_matrix(vrg, epsilon)
    trajectory = [positions.copy()] if record_trajectory else None

    def finish(current: np.ndarray, k: int | None, reason: str, iterations: int) -> GCOResult:
        converged = k is not None
        l_max = float(np.linalg.norm(current - positions, axis=1).max()) if converged else None
        return GCOResult(
            positions=current,
            k_star=k,
            L_max=l_max,
            converged=converged,
            reason=reason,
            iterations=iterations,
            graph=vrg,
            H=h,
            trajectory=np.stack(trajectory) if trajectory is not None else None,
        )

    if is_connected(positions, link_model):
        return finish(positions.copy(), 0, "already connected", 0)
    current = previous = positions
    # An iterate far outside the initial spread, or the toolkit's coordinate range, means the
    # map expands (epsilon too large).
    spread = float(np.ptp(positions, axis=0).max()) + 1.0
    centre = positions.mean(axis=0)
    for k in range(1, max_iterations + 1):
        before_previous, previous = previous, current
        current = gco_step(current, propagation)
        if trajectory is not None:
            trajectory.append(current.copy())
        if (not np.all(np.isfinite(current)) or np.abs(current - centre).max() > 1e6 * spread
                or np.abs(current).max() > COORDINATE_LIMIT_M):
            return finish(current, None, "diverged", k)
        if is_connected(current, link_model):
            return finish(current, k, "connected", k)
        if k >= 2 and np.abs(current - before_previous).max() <= 1e-9 * spread:
            return finish(current, None, "oscillates", k)  # the -1 mode alone is left (Notes)
    return finish(current, None, "max_iterations", max_iterations)
