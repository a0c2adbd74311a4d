"""RUAV graph maths of Sec. II-B and III-A.

Adjacency, degree and Laplacian of the RUAV graph under a link model; clusters by connected
components (the reliable count) and, separately, by the paper's count of zero eigenvalues of the
Laplacian (``Omega(lambda = 0 | L_t) = C_t``); the minimum connecting virtual distance d_min of
Algorithm 1 (literally, and as the bottleneck edge of a Euclidean minimum spanning tree); d_max;
and the virtual RUAV graph with d_v from eq. (d_range).

Two readings of eq. (d_range) exist (``eta_reading``): ``"printed"``, d_v = eta d_min + (1 - eta) d_max
as the equation is printed, and ``"swapped"``, d_v = (1 - eta) d_min + eta d_max, the reading under
which Sec. V-B's text holds (k* drops as eta grows; the claims ledger's ``eta-reading`` entry has the
two Fig. 7 sweeps). The authors' code, d_v = d_min + 0.25 (d_max - d_min), is eta = 0.25 in the
swapped reading, next to the paper's eta* = 0.3; in the printed one it is eta = 0.75.
:data:`DEFAULT_ETA_READING` is the swapped one.

Dense matrices are used up to ``DENSE_LIMIT`` UAVs; beyond it a KD-tree radius query builds a
sparse graph so that 10,000 UAVs cost milliseconds, not gigabytes. Cluster counts and minimum
spanning trees never build an n x n array beyond a few hundred UAVs (``CONDENSED_LIMIT``,
``ALL_PAIRS_LIMIT``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph
from scipy.spatial import ConvexHull, Delaunay, QhullError, cKDTree
from scipy.spatial.distance import pdist, squareform

from usnet_opt._validation import as_positions, check_in_range, check_positive
from usnet_opt.errors import TooFewUAVsError, parameter_message
from usnet_opt.links import DEFAULT_LINK_MODEL, DistanceThreshold, LinkModel
from usnet_opt.params import DEFAULT_ETA_READING, ETA_READINGS, EtaReading, check_eta_reading

__all__ = [
    "DENSE_LIMIT",
    "CONDENSED_LIMIT",
    "ALL_PAIRS_LIMIT",
    "RADIUS_PAIR_BUDGET",
    "ETA_READINGS",
    "DEFAULT_ETA_READING",
    "pairwise_distances",
    "adjacency",
    "degree",
    "laplacian",
    "cluster_labels",
    "number_of_clusters",
    "is_connected",
    "eigen_cluster_count",
    "min_virtual_distance",
    "min_virtual_distance_literal",
    "max_virtual_distance",
    "check_eta_reading",
    "virtual_distance",
    "VirtualGraph",
    "virtual_graph",
    "minimum_spanning_tree_edges",
]

#: Up to this many UAVs the adjacency is a dense boolean matrix; beyond it a sparse CSR matrix.
DENSE_LIMIT = 3000

#: Up to this many UAVs clusters are counted from condensed ``pdist`` distances; beyond it from
#: KD-tree pairs, which need no n^2 / 2 array.
CONDENSED_LIMIT = 500

Representation = Literal["auto", "dense", "sparse"]


def pairwise_distances(positions: np.ndarray) -> np.ndarray:
    """Dense (n, n) Euclidean distance matrix (scipy ``pdist``/``squareform``)."""
    positions = as_positions(positions, "pairwise_distances")
    if positions.shape[0] < 2:
        return np.zeros((positions.shape[0], positions.shape[0]))
    return squareform(pdist(positions))


def _use_sparse(n: int, representation: Representation) -> bool:
    if representation not in ("auto", "dense", "sparse"):
        raise ValueError(
            parameter_message("representation", "adjacency", "'auto', 'dense' or 'sparse'", representation)
        )
    return representation == "sparse" or (representation == "auto" and n > DENSE_LIMIT)


def adjacency(
    positions: np.ndarray,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    *,
    representation: Representation = "auto",
) -> np.ndarray | sparse.csr_matrix:
    """Adjacency matrix A_t of the RUAV graph under ``link_model`` (Sec. II-B).

    Parameters
    ----------
    positions : array of shape (n, 3)
        Topology matrix X_t.
    link_model : LinkModel
        Decides which distances link (120 m threshold by default).
    representation : {"auto", "dense", "sparse"}
        Dense boolean matrix, or a sparse CSR matrix of ones built from a KD-tree radius query
        (automatic above ``DENSE_LIMIT`` UAVs).

    Returns
    -------
    ndarray of bool or scipy.sparse.csr_matrix
        Symmetric with an empty diagonal.

    Examples
    --------
    >>> adjacency(np.array([[0, 0, 0], [100, 0, 0], [300, 0, 0.0]])).astype(int).tolist()
    [[0, 1, 0], [1, 0, 0], [0, 0, 0]]
    """
    positions = as_positions(positions, "adjacency")
    n = positions.shape[0]
    if _use_sparse(n, representation):
        pairs = _linked_pairs(positions, link_model, cKDTree(positions))
        rows = np.concatenate([pairs[:, 0], pairs[:, 1]]) if pairs.size else np.zeros(0, dtype=int)
        cols = np.concatenate([pairs[:, 1], pairs[:, 0]]) if pairs.size else np.zeros(0, dtype=int)
        data = np.ones(rows.shape[0], dtype=np.int8)
        return sparse.csr_matrix((data, (rows, cols)), shape=(n, n))
    linked = link_model.linked(pairwise_distances(positions)) if n else np.zeros((0, 0), dtype=bool)
    np.fill_diagonal(linked, False)
    return linked


def _query_radius(link_model: LinkModel) -> float:
    # The KD-tree's own distance arithmetic may differ from pdist's in the last bit: query a
    # little beyond the range and decide every candidate on pdist-identical distances.
    return link_model.range * (1.0 + 1e-9) + 1e-12


def _linked_pairs(positions: np.ndarray, link_model: LinkModel, tree: cKDTree) -> np.ndarray:
    """The linked pairs (i < j) of ``positions``, from a KD-tree built on them."""
    pairs = tree.query_pairs(_query_radius(link_model), output_type="ndarray")
    if pairs.size:
        pairs = pairs[link_model.linked(_pair_distances(positions, pairs))]
    return pairs.reshape(-1, 2)


def _pair_distances(positions: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """Distances of the given pairs, bit for bit as ``pdist`` computes them.

    The squares are summed in coordinate order with plain float operations: ``einsum`` may fuse
    multiply-adds and differ from ``pdist`` in the last bit, and then d_min from the MST (these
    lengths) fails to connect the dense threshold graph (``pdist`` lengths) at d_min.
    """
    difference = positions[pairs[:, 0]] - positions[pairs[:, 1]]
    squares = difference * difference
    return np.sqrt((squares[:, 0] + squares[:, 1]) + squares[:, 2])


def degree(adjacency_matrix: np.ndarray | sparse.spmatrix) -> np.ndarray:
    """Degrees d_j = sum_j' a_jj' (diagonal of the degree matrix D_t)."""
    return np.asarray(adjacency_matrix.sum(axis=1)).ravel().astype(float)


def laplacian(adjacency_matrix: np.ndarray | sparse.spmatrix) -> np.ndarray | sparse.csr_matrix:
    """Laplacian L_t = D_t - A_t (symmetric, PSD, zero row sums), dense or sparse like its input."""
    if sparse.issparse(adjacency_matrix):
        return csgraph.laplacian(sparse.csr_matrix(adjacency_matrix, dtype=float))
    return csgraph.laplacian(np.asarray(adjacency_matrix, dtype=float))


def cluster_labels(
    positions: np.ndarray,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    *,
    representation: Representation = "auto",
) -> tuple[int, np.ndarray]:
    """Number of RUAV clusters C_t and a cluster label per UAV, by connected components.

    Returns
    -------
    (int, ndarray of int)
        C_t and labels in 0..C_t-1 (label order follows the lowest UAV index of each cluster).
    """
    positions = as_positions(positions, "cluster_labels")
    n = positions.shape[0]
    if n == 0:
        return 0, np.zeros(0, dtype=int)
    if n == 1:
        return 1, np.zeros(1, dtype=int)
    # Components need no matrix of the caller's kind: above CONDENSED_LIMIT UAVs the KD-tree
    # pairs are faster than the condensed distances (5.6 ms against 72 ms at n = 3000), unless
    # the UAVs are bunched so that the pairs within range approach n^2 / 2: then the spanning
    # tree answers with O(n) edges.
    if _use_sparse(n, representation) or (representation == "auto" and n > CONDENSED_LIMIT):
        tree = cKDTree(positions)
        if (int(tree.count_neighbors(tree, _query_radius(link_model))) - n) // 2 > RADIUS_PAIR_BUDGET * n:
            return _spanning_tree_clusters(positions, link_model)
        pairs = _linked_pairs(positions, link_model, tree)
        # One direction of each pair is enough for undirected components.
        matrix = sparse.csr_matrix((np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    else:
        # The condensed pdist vector goes straight into CSR form: no dense n x n matrix to build
        # and convert (CR-MGC counts clusters at every training episode; this path takes a
        # quarter of the time of the dense one at n = 190).
        matrix = _upper_triangle_graph(n, link_model.linked(pdist(positions)))
    count, labels = csgraph.connected_components(matrix, directed=False)
    return int(count), labels.astype(int)


def _spanning_tree_clusters(positions: np.ndarray, link_model: LinkModel) -> tuple[int, np.ndarray]:
    """Clusters from the linked edges of a Euclidean MST.

    Every shorter distance than a linked one links too (the :class:`LinkModel` contract), so
    Kruskal's algorithm shows that the MST's linked edges connect exactly the clusters of the
    link graph.
    """
    n = positions.shape[0]
    edges, lengths = minimum_spanning_tree_edges(positions)
    edges = edges[link_model.linked(lengths)]
    graph = sparse.coo_matrix((np.ones(len(edges), dtype=np.int8), (edges[:, 0], edges[:, 1])), shape=(n, n))
    count, labels = csgraph.connected_components(graph, directed=False)
    return int(count), labels.astype(int)


@lru_cache(maxsize=4)
def _condensed_layout(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Start of each row's pairs in a condensed distance vector, and each pair's column."""
    lengths = np.arange(n - 1, 0, -1)
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    columns = np.triu_indices(n, k=1)[1].astype(np.int32)
    return starts, columns


def _upper_triangle_graph(n: int, linked: np.ndarray) -> sparse.csr_matrix:
    """CSR matrix of the pairs i < j flagged in ``linked`` (condensed order, as pdist's)."""
    starts, columns = _condensed_layout(n)
    per_row = np.add.reduceat(linked.astype(np.int64), starts)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(per_row, out=indptr[1:n])
    indptr[n] = indptr[n - 1]
    chosen = columns[linked]
    # float64 entries: connected_components converts any other dtype to float64 first (a copy
    # that took a fifth of a count at n = 50).
    return sparse.csr_matrix((np.ones(chosen.size), chosen, indptr), shape=(n, n))


def number_of_clusters(
    positions: np.ndarray,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    *,
    representation: Representation = "auto",
) -> int:
    """C_t, the number of RUAV clusters (connected components of the link graph)."""
    return cluster_labels(positions, link_model, representation=representation)[0]


def is_connected(positions: np.ndarray, link_model: LinkModel = DEFAULT_LINK_MODEL) -> bool:
    """True when the UAVs form one connected communication network (C_t = 1; or n <= 1)."""
    positions = as_positions(positions, "is_connected")
    if positions.shape[0] <= 1:
        return True
    return number_of_clusters(positions, link_model) == 1


def eigen_cluster_count(adjacency_matrix: np.ndarray | sparse.spmatrix, *, tolerance: float = 1e-6) -> int:
    """The paper's cluster count: eigenvalues of L_t below ``tolerance`` (Sec. II-B).

    Uses the symmetric eigensolver on the dense Laplacian. This equals the number of connected
    components only while ``tolerance`` separates the zero eigenvalues from the algebraic
    connectivity of each cluster; a long path of m nodes has lambda_2 = 2 (1 - cos(pi / m)),
    about 9.9 / m^2, which drops below 1e-6 near m = 3142 (see ``tests``).
    """
    check_positive(tolerance, "tolerance", "eigen_cluster_count")
    dense = adjacency_matrix.toarray() if sparse.issparse(adjacency_matrix) else np.asarray(adjacency_matrix)
    if dense.shape[0] == 0:
        return 0
    eigenvalues = np.linalg.eigvalsh(laplacian(dense.astype(float)))
    return int(np.count_nonzero(np.abs(eigenvalues) < tolerance))


def _require_two(positions: np.ndarray, owner: str) -> np.ndarray:
    positions = as_positions(positions, owner)
    if positions.shape[0] < 2:
        raise TooFewUAVsError(parameter_message("positions", owner, "at least 2 UAVs", f"{positions.shape[0]} UAVs"))
    return positions


def _spanning_tree_of_pairs(n: int, pairs: np.ndarray, lengths: np.ndarray) -> sparse.csr_matrix:
    # scipy reads a stored 0 as "no edge": coincident UAVs get the smallest positive weight.
    weights = np.maximum(lengths, np.finfo(float).tiny)
    graph = sparse.csr_matrix((weights, (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return csgraph.minimum_spanning_tree(graph)


#: Up to this many UAVs the spanning tree is taken over all pairs (cheaper than any search).
ALL_PAIRS_LIMIT = 32

#: The radius search gives up when its candidate graph would hold more than this many pairs
#: per UAV (a far outlier makes the radius, and so the pair count, grow towards n^2 / 2).
RADIUS_PAIR_BUDGET = 32


def _spanning_tree_within(positions: np.ndarray, pairs: np.ndarray) -> np.ndarray | None:
    """Edges (i < j) of a minimum spanning tree of the candidate ``pairs``, or None if they do not span."""
    n = positions.shape[0]
    if pairs.shape[0] < n - 1:
        return None
    spanning = _spanning_tree_of_pairs(n, pairs, _pair_distances(positions, pairs))
    if spanning.nnz != n - 1:
        return None
    spanning = spanning.tocoo()
    return np.column_stack([np.minimum(spanning.row, spanning.col), np.maximum(spanning.row, spanning.col)])


def _radius_search_tree(positions: np.ndarray, *, pair_budget: int | None) -> np.ndarray | None:
    """EMST from the KD-tree pairs within a growing radius r (exact once they connect).

    Every EMST edge is at most the bottleneck b, so the MST of the radius-r graph is an EMST as
    soon as that graph is connected, i.e. r >= b. The radius starts from 1.3 times the largest
    nearest-neighbour distance (a lower bound on b) and grows by half until the tree spans.
    Returns None when the next radius would exceed ``pair_budget`` pairs (counted by the
    KD-tree without building them).
    """
    n = positions.shape[0]
    tree = cKDTree(positions)
    nearest, _ = tree.query(positions, k=2)
    radius = 1.3 * float(nearest[:, 1].max()) + 1e-9
    diameter_bound = float(np.linalg.norm(np.ptp(positions, axis=0))) + 1e-9
    while True:
        if pair_budget is not None and (int(tree.count_neighbors(tree, radius)) - n) // 2 > pair_budget:
            return None
        if radius >= diameter_bound:
            pairs = np.column_stack(np.triu_indices(n, k=1))
        else:
            pairs = tree.query_pairs(radius, output_type="ndarray")
        edges = _spanning_tree_within(positions, pairs)
        if edges is not None:
            return edges
        radius *= 1.5


def _delaunay_pairs(positions: np.ndarray) -> np.ndarray | None:
    """Edges of a Delaunay triangulation of the distinct positions, in their affine hull.

    A Euclidean MST is a subgraph of every Delaunay triangulation (each EMST edge has an empty
    diametral ball), so these O(n) pairs hold one. Flat (z fixed) and collinear swarms are
    triangulated in the plane or on the line they span, coincident UAVs are joined to their
    first copy by a zero-length pair. None when Qhull cannot triangulate.
    """
    unique, first, inverse = np.unique(positions, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    centred = unique - unique.mean(axis=0)
    _, singular, axes = np.linalg.svd(centred, full_matrices=False)
    rank = int(np.count_nonzero(singular > 1e-9 * max(float(singular[0]), 1.0)))
    duplicates = np.flatnonzero(first[inverse] != np.arange(positions.shape[0]))
    copies = np.column_stack([first[inverse[duplicates]], duplicates])
    if unique.shape[0] < 2:
        return copies
    if rank <= 1:
        order = np.argsort(centred @ axes[0], kind="stable")
        local = np.column_stack([order[:-1], order[1:]])
    else:
        try:
            simplices = Delaunay(centred @ axes[:rank].T).simplices
        except QhullError:
            return None
        corners = simplices.shape[1]
        local = np.vstack([simplices[:, [a, b]] for a in range(corners) for b in range(a + 1, corners)])
    pairs = np.vstack([first[local], copies])
    return np.unique(np.sort(pairs, axis=1), axis=0)


def _bottleneck_is_certified(positions: np.ndarray, edges: np.ndarray, lengths: np.ndarray) -> bool:
    """True when no pair across the cut of the tree's longest edge is shorter than that edge.

    Removing the longest edge (length L) splits the tree into two sides; if every pair across
    them is at least L apart, every spanning tree has an edge of length >= L, so L is the exact
    bottleneck d_min (the check is one KD-tree query, O(n log n)).
    """
    n = positions.shape[0]
    longest = int(np.argmax(lengths))
    rest = np.delete(edges, longest, axis=0)
    graph = sparse.coo_matrix((np.ones(len(rest)), (rest[:, 0], rest[:, 1])), shape=(n, n))
    _, side = csgraph.connected_components(graph, directed=False)
    left = side == side[edges[longest, 0]]
    small, large = (left, ~left) if left.sum() <= (~left).sum() else (~left, left)
    _, nearest = cKDTree(positions[small]).query(positions[large], k=1)
    pairs = np.column_stack([np.flatnonzero(large), np.flatnonzero(small)[nearest]])
    return bool(_pair_distances(positions, pairs).min() >= lengths[longest] * (1.0 - 1e-12))


def minimum_spanning_tree_edges(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges (pairs i < j, sorted by length) and lengths of a Euclidean minimum spanning tree.

    Exact, fast and without dense n x n arrays beyond ``ALL_PAIRS_LIMIT`` UAVs. The tree is the
    MST (``scipy.sparse.csgraph``) of a candidate edge set that provably holds an EMST:

    1. the KD-tree pairs within a growing radius (exact once they connect; the fastest on
       even swarms), while they stay within ``RADIUS_PAIR_BUDGET`` pairs per UAV;
    2. otherwise (far outliers, clustered remnants), the edges of a Delaunay triangulation
       (O(n) of them; an EMST is a subgraph of every Delaunay triangulation), with its
       bottleneck checked by the cut of its longest edge;
    3. if Qhull fails or the check does, the radius search without a budget.

    Examples
    --------
    >>> edges, lengths = minimum_spanning_tree_edges(np.array([[0, 0, 0], [3, 0, 0], [3, 4, 0.0]]))
    >>> edges.tolist(), lengths.tolist()
    ([[0, 1], [1, 2]], [3.0, 4.0])
    """
    positions = _require_two(positions, "minimum_spanning_tree_edges")
    n = positions.shape[0]
    if n <= ALL_PAIRS_LIMIT:
        edges = _spanning_tree_within(positions, np.column_stack(np.triu_indices(n, k=1)))
    else:
        edges = _radius_search_tree(positions, pair_budget=RADIUS_PAIR_BUDGET * n)
        if edges is None:
            pairs = _delaunay_pairs(positions)
            edges = None if pairs is None else _spanning_tree_within(positions, pairs)
            if edges is not None and not _bottleneck_is_certified(positions, edges, _pair_distances(positions, edges)):
                edges = None
        if edges is None:
            edges = _radius_search_tree(positions, pair_budget=None)
    assert edges is not None  # the all-pairs and unbudgeted searches always span
    edge_lengths = _pair_distances(positions, edges)
    order = np.argsort(edge_lengths, kind="stable")
    return edges[order].astype(int), edge_lengths[order]


def min_virtual_distance(positions: np.ndarray) -> float:
    """d_min of Algorithm 1, fast: the longest edge of a Euclidean minimum spanning tree.

    The threshold graph {l <= d} is connected iff d is at least the bottleneck (longest) edge
    of an MST (cut property), so this equals Algorithm 1's answer exactly.

    Examples
    --------
    >>> min_virtual_distance(np.array([[0, 0, 0], [3, 0, 0], [3, 4, 0.0]]))
    4.0
    """
    _, lengths = minimum_spanning_tree_edges(positions)
    return float(lengths.max())


def min_virtual_distance_literal(positions: np.ndarray, *, tolerance: float = 1e-6) -> float:
    """Algorithm 1 exactly as printed: sort all pairwise distances, and for each one in order
    build the Laplacian of the virtual graph {l <= m_zeta} and stop when the number of zero
    eigenvalues is 1. O(n^2) eigendecompositions; kept to check the fast version against.
    """
    positions = _require_two(positions, "min_virtual_distance_literal")
    distances = pairwise_distances(positions)
    sorted_pairs = np.sort(pdist(positions))
    for candidate in sorted_pairs:
        virtual_adjacency = distances <= candidate
        np.fill_diagonal(virtual_adjacency, False)
        if eigen_cluster_count(virtual_adjacency, tolerance=tolerance) == 1:
            return float(candidate)
    return float(sorted_pairs[-1])


def max_virtual_distance(positions: np.ndarray) -> float:
    """d_max = max_{i,i'} ||p_i - p_i'||, the diameter of the point set.

    For large swarms only the convex hull's vertices are compared (the diameter is attained
    between two of them).
    """
    positions = _require_two(positions, "max_virtual_distance")
    if positions.shape[0] > 500:
        try:
            positions = positions[ConvexHull(positions).vertices]
        except QhullError:  # degenerate (flat or collinear) swarms: fall back to all points
            pass
    return float(pdist(positions).max())


def virtual_distance(d_min: float, d_max: float, eta: float, *, eta_reading: EtaReading = DEFAULT_ETA_READING) -> float:
    """d_v of eq. (d_range), eta in [0, 1].

    ``eta_reading="printed"``: d_v = eta d_min + (1 - eta) d_max, as the equation is printed;
    ``eta_reading="swapped"`` (default): d_v = (1 - eta) d_min + eta d_max, the reading under which
    Sec. V-B's text holds.

    Examples
    --------
    >>> virtual_distance(100.0, 1000.0, 0.25)
    325.0
    >>> virtual_distance(100.0, 1000.0, 0.25, eta_reading="printed")
    775.0
    """
    eta = check_in_range(eta, "eta", "virtual_distance", 0.0, 1.0)
    check_eta_reading(eta_reading, "virtual_distance")
    weight_of_d_min = eta if eta_reading == "printed" else 1.0 - eta
    return float(weight_of_d_min * d_min + (1.0 - weight_of_d_min) * d_max)


@dataclass(frozen=True)
class VirtualGraph:
    """The virtual RUAV graph (VRG) of Sec. III-A.

    Attributes
    ----------
    adjacency : ndarray of bool or csr_matrix
        A_v, pairs within d_v.
    laplacian : ndarray or csr_matrix
        L_v = D_v - A_v.
    d_min, d_max, d_v, eta : float
        Algorithm 1's threshold, the diameter, and d_v of eq. (d_range) for eta.
    eta_reading : {"printed", "swapped"}
        The reading of eq. (d_range) that gave d_v (see :func:`virtual_distance`).
    """

    adjacency: np.ndarray | sparse.csr_matrix
    laplacian: np.ndarray | sparse.csr_matrix
    d_min: float
    d_max: float
    d_v: float
    eta: float
    eta_reading: str = DEFAULT_ETA_READING

    @property
    def adjacency_inf_norm(self) -> float:
        """||A_v||_inf, the largest row sum (maximum degree) of the VRG."""
        return float(degree(self.adjacency).max()) if self.adjacency.shape[0] else 0.0

    @property
    def n(self) -> int:
        return int(self.adjacency.shape[0])


def virtual_graph(
    positions: np.ndarray,
    eta: float = 0.3,
    *,
    eta_reading: EtaReading = DEFAULT_ETA_READING,
    representation: Representation = "auto",
) -> VirtualGraph:
    """Build the VRG of ``positions`` with d_v of eq. (d_range) (see :func:`virtual_distance`).

    Since d_v >= d_min the VRG is always connected.
    """
    positions = _require_two(positions, "virtual_graph")
    eta = check_in_range(eta, "eta", "virtual_graph", 0.0, 1.0)
    check_eta_reading(eta_reading, "virtual_graph")
    d_min = min_virtual_distance(positions)
    d_max = max_virtual_distance(positions)
    d_v = virtual_distance(d_min, d_max, eta, eta_reading=eta_reading)
    # Floating error in eta * d_min + (1 - eta) d_max may land just below d_min.
    d_v = max(d_v, d_min)
    matrix = adjacency(positions, DistanceThreshold(max(d_v, np.finfo(float).tiny)), representation=representation)
    # d_v >= d_min makes the VRG connected in exact arithmetic; adding the MST's edges keeps it
    # connected when rounding puts the bottleneck pair a hair beyond d_v.
    edges, _ = minimum_spanning_tree_edges(positions)
    if sparse.issparse(matrix):
        # A sum of CSR matrices, not item assignment: the VRG may hold millions of pairs.
        rows, cols = np.concatenate([edges[:, 0], edges[:, 1]]), np.concatenate([edges[:, 1], edges[:, 0]])
        tree = sparse.csr_matrix((np.ones(rows.size, dtype=np.int8), (rows, cols)), shape=matrix.shape)
        matrix = ((matrix + tree) > 0).astype(np.int8).tocsr()
    else:
        matrix[edges[:, 0], edges[:, 1]] = True
        matrix[edges[:, 1], edges[:, 0]] = True
    return VirtualGraph(matrix, laplacian(matrix), d_min, d_max, d_v, eta, eta_reading)
