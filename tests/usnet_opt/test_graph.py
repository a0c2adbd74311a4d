"""Unit and property tests of usnet_opt.graph (Sec. II-B, Algorithm 1, eq. d_range)."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import sparse
from scipy.spatial.distance import pdist

from usnet_opt import graph as g
from usnet_opt.errors import InvalidParameterError, InvalidPositionsError, TooFewUAVsError
from usnet_opt.links import CLECLink, DistanceThreshold
from validation import strategies as vs

SWARMS = st.one_of(vs.swarm_positions(max_n=12), vs.near_duplicate_positions(), vs.clustered_positions())


@given(SWARMS, st.sampled_from([DistanceThreshold(), DistanceThreshold(300.0), CLECLink(form="rician")]))
def test_adjacency_symmetric_empty_diagonal_dense_equals_sparse(positions, link_model):
    dense = g.adjacency(positions, link_model, representation="dense")
    sparse_matrix = g.adjacency(positions, link_model, representation="sparse")
    assert dense.dtype == bool
    assert np.array_equal(dense, dense.T)
    assert not np.diag(dense).any()
    assert sparse.issparse(sparse_matrix)
    assert np.array_equal(sparse_matrix.toarray().astype(bool), dense)
    distances = g.pairwise_distances(positions)
    off = ~np.eye(positions.shape[0], dtype=bool)
    assert np.array_equal(dense[off], link_model.linked(distances)[off])


def test_adjacency_known_instance_and_threshold_edge():
    positions = np.array([[0, 0, 0], [120, 0, 0], [240.0000001, 0, 0.0]])
    assert g.adjacency(positions).astype(int).tolist() == [[0, 1, 0], [1, 0, 0], [0, 0, 0]]
    assert g.number_of_clusters(positions) == 2
    assert not g.is_connected(positions)


def test_adjacency_switches_to_sparse_above_the_dense_limit():
    rng = np.random.default_rng(3)
    positions = rng.uniform(0, 1, (g.DENSE_LIMIT + 1, 3)) * [3000, 3000, 100]
    matrix = g.adjacency(positions)
    assert sparse.issparse(matrix)
    degrees = g.degree(matrix)
    assert degrees.shape == (g.DENSE_LIMIT + 1,)
    assert degrees.sum() == matrix.nnz


def test_adjacency_rejects_a_bad_representation():
    with pytest.raises(ValueError, match="'representation'"):
        g.adjacency(np.zeros((2, 3)), representation="csr")


@given(SWARMS)
def test_laplacian_symmetric_psd_zero_row_sums(positions):
    for representation in ("dense", "sparse"):
        matrix = g.adjacency(positions, representation=representation)
        lap = g.laplacian(matrix)
        dense = lap.toarray() if sparse.issparse(lap) else lap
        assert sparse.issparse(lap) == (representation == "sparse")
        assert np.allclose(dense, dense.T)
        assert np.allclose(dense.sum(axis=1), 0.0)
        assert np.allclose(np.diag(dense), g.degree(matrix))
        assert np.linalg.eigvalsh(dense).min() >= -1e-9


@given(SWARMS)
def test_cluster_labels_match_networkx_components(positions):
    count, labels = g.cluster_labels(positions)
    reference = nx.from_numpy_array(g.adjacency(positions, representation="dense").astype(int))
    components = list(nx.connected_components(reference))
    assert count == len(components) == g.number_of_clusters(positions)
    for component in components:
        assert len({labels[i] for i in component}) == 1
    # labels ordered by the lowest UAV index of each cluster
    firsts = [int(np.flatnonzero(labels == label)[0]) for label in range(count)]
    assert firsts == sorted(firsts)


@given(st.one_of(vs.adversarial_adjacency(max_n=10), vs.disconnected_adjacency(max_n=10)))
def test_eigen_count_equals_component_count_on_small_graphs(matrix):
    components = nx.number_connected_components(nx.from_numpy_array(matrix.astype(int)))
    assert g.eigen_cluster_count(matrix) == components
    assert g.eigen_cluster_count(sparse.csr_matrix(matrix)) == components


def test_eigen_count_breaks_when_the_tolerance_exceeds_lambda_2():
    # P_10: lambda_2 = 2 (1 - cos(pi/10)) = 0.0979; a tolerance of 0.1 counts two clusters.
    path = vs.path_adjacency(10)
    assert g.eigen_cluster_count(path, tolerance=0.0978) == 1
    assert g.eigen_cluster_count(path, tolerance=0.0980) == 2
    assert 2 * (1 - math.cos(math.pi / 10)) == pytest.approx(0.09789, abs=1e-5)


def test_eigen_count_of_the_empty_graph_and_bad_tolerance():
    assert g.eigen_cluster_count(np.zeros((0, 0))) == 0
    assert g.eigen_cluster_count(np.zeros((3, 3))) == 3
    with pytest.raises(InvalidParameterError, match="'tolerance' parameter of eigen_cluster_count"):
        g.eigen_cluster_count(np.zeros((2, 2)), tolerance=0)


@settings(max_examples=100)
@given(st.one_of(vs.swarm_positions(max_n=9), vs.near_duplicate_positions(), vs.clustered_positions()))
def test_algorithm_1_literal_equals_mst_bottleneck(positions):
    literal = g.min_virtual_distance_literal(positions)
    fast = g.min_virtual_distance(positions)
    assert literal == pytest.approx(fast, abs=1e-9, rel=1e-9)
    assert literal in set(pdist(positions).tolist()) or literal == pytest.approx(fast)


@given(SWARMS)
def test_mst_edges_form_a_minimum_spanning_tree(positions):
    edges, lengths = g.minimum_spanning_tree_edges(positions)
    n = positions.shape[0]
    assert edges.shape == (n - 1, 2)
    assert np.all(edges[:, 0] < edges[:, 1])
    assert np.all(np.diff(lengths) >= 0)
    assert np.allclose(lengths, np.linalg.norm(positions[edges[:, 0]] - positions[edges[:, 1]], axis=1))
    tree = nx.Graph()
    tree.add_nodes_from(range(n))
    tree.add_edges_from(edges.tolist())
    assert nx.is_tree(tree)
    complete = nx.Graph()
    for i in range(n):
        for j in range(i + 1, n):
            complete.add_edge(i, j, weight=float(np.linalg.norm(positions[i] - positions[j])))
    reference = nx.minimum_spanning_tree(complete).size(weight="weight")
    assert lengths.sum() == pytest.approx(reference, rel=1e-9, abs=1e-9)


def test_mst_on_a_large_swarm_uses_the_knn_path_and_agrees_with_dense():
    rng = np.random.default_rng(0)
    positions = rng.uniform(0, 1, (600, 3)) * [1000, 1000, 100]
    _, lengths = g.minimum_spanning_tree_edges(positions)
    from scipy.sparse.csgraph import minimum_spanning_tree
    from scipy.spatial.distance import squareform

    dense_tree = minimum_spanning_tree(squareform(pdist(positions)))
    assert lengths.sum() == pytest.approx(dense_tree.sum(), rel=1e-12)
    assert lengths.max() == pytest.approx(dense_tree.data.max(), rel=1e-12)


def _dense_mst_weight_and_bottleneck(positions: np.ndarray) -> tuple[float, float]:
    """Weight and longest edge of an MST over all pairs (networkx; coincident UAVs included)."""
    n = positions.shape[0]
    if n > 100:  # no coincident UAVs in the large cases; scipy is far faster there
        from scipy.sparse.csgraph import minimum_spanning_tree
        from scipy.spatial.distance import squareform

        tree = minimum_spanning_tree(squareform(pdist(positions)))
        return float(tree.sum()), float(tree.data.max())
    complete = nx.Graph()
    rows, cols = np.triu_indices(n, k=1)
    complete.add_weighted_edges_from(zip(rows.tolist(), cols.tolist(), pdist(positions).tolist()))
    lengths = [data["weight"] for _, _, data in nx.minimum_spanning_edges(complete, data=True)]
    return float(np.sum(lengths)), float(np.max(lengths))


FLAT_AND_LINES = st.one_of(
    vs.swarm_positions(min_n=3, max_n=14).map(lambda p: np.column_stack([p[:, :2], np.full(len(p), 50.0)])),
    vs.swarm_positions(min_n=3, max_n=14).map(lambda p: np.column_stack([p[:, 0], p[:, 0] * 0.5, np.zeros(len(p))])),
)


@settings(max_examples=150)
@given(st.one_of(SWARMS, FLAT_AND_LINES, vs.swarm_positions(min_n=5, max_n=40)))
def test_the_delaunay_path_gives_the_dense_minimum_spanning_tree(positions):
    # Force the Delaunay candidate set (no all-pairs shortcut, no radius budget) and compare the
    # tree with the dense MST of all pairs: same weight, same bottleneck.
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(g, "ALL_PAIRS_LIMIT", 1)
        patch.setattr(g, "RADIUS_PAIR_BUDGET", 0)
        edges, lengths = g.minimum_spanning_tree_edges(positions)
    weight, bottleneck = _dense_mst_weight_and_bottleneck(positions)
    assert edges.shape == (positions.shape[0] - 1, 2)
    assert lengths.sum() == pytest.approx(weight, rel=1e-9, abs=1e-6)
    assert lengths.max() == pytest.approx(bottleneck, rel=1e-12, abs=1e-9)
    assert g.min_virtual_distance(positions) == pytest.approx(bottleneck, rel=1e-12, abs=1e-9)


def test_delaunay_pairs_hold_an_emst_in_3d_in_the_plane_and_on_a_line():
    rng = np.random.default_rng(3)
    solid = rng.uniform(0, 1, (400, 3)) * [1000, 1000, 100]
    flat = solid * [1, 1, 0] + [0, 0, 50]
    line = np.outer(rng.uniform(0, 1000, 400), [1.0, 2.0, 0.5])
    for positions in (solid, flat, line):
        pairs = g._delaunay_pairs(positions)
        assert pairs is not None and pairs.shape[0] < 8 * positions.shape[0]
        edges = g._spanning_tree_within(positions, pairs)
        assert edges is not None
        weight, _ = _dense_mst_weight_and_bottleneck(positions)
        assert g._pair_distances(positions, edges).sum() == pytest.approx(weight, rel=1e-12)
    with_copies = np.vstack([solid, solid[:5]])
    pairs = g._delaunay_pairs(with_copies)
    assert {(index, 400 + index) for index in range(5)} <= set(map(tuple, pairs.tolist()))


def test_a_far_outlier_takes_the_delaunay_path_and_no_quadratic_pair_set(monkeypatch):
    rng = np.random.default_rng(4)
    positions = np.vstack([rng.uniform(0, 1, (1500, 3)) * [2000, 2000, 100], [[1e6, 1e6, 50.0]]])
    radius_searches = []
    original = g._radius_search_tree
    monkeypatch.setattr(g, "_radius_search_tree", lambda p, *, pair_budget: radius_searches.append(pair_budget) or original(p, pair_budget=pair_budget))
    edges, lengths = g.minimum_spanning_tree_edges(positions)
    # The budgeted search gave up (the outlier's radius holds ~n^2 / 2 pairs); no unbudgeted one ran.
    assert radius_searches == [g.RADIUS_PAIR_BUDGET * positions.shape[0]]
    weight, bottleneck = _dense_mst_weight_and_bottleneck(positions)
    assert lengths.sum() == pytest.approx(weight, rel=1e-12)
    assert lengths.max() == pytest.approx(bottleneck, rel=1e-12)


def test_a_failed_bottleneck_check_falls_back_to_the_exact_radius_search(monkeypatch):
    rng = np.random.default_rng(5)
    positions = np.vstack([rng.uniform(0, 1, (300, 3)) * [1000, 1000, 100], [[5e4, 0, 0.0]]])
    monkeypatch.setattr(g, "_bottleneck_is_certified", lambda *args: False)
    budgets = []
    original = g._radius_search_tree
    monkeypatch.setattr(g, "_radius_search_tree", lambda p, *, pair_budget: budgets.append(pair_budget) or original(p, pair_budget=pair_budget))
    _, lengths = g.minimum_spanning_tree_edges(positions)
    assert budgets == [g.RADIUS_PAIR_BUDGET * 301, None]
    assert lengths.max() == pytest.approx(_dense_mst_weight_and_bottleneck(positions)[1], rel=1e-12)


def test_the_bottleneck_check_refuses_a_tree_with_a_shortcut_across_its_longest_edge():
    positions = np.array([[0, 0, 0], [10, 0, 0], [20, 0, 0], [30, 0, 0.0]])
    good = np.array([[0, 1], [1, 2], [2, 3]])
    bad = np.array([[0, 1], [1, 2], [0, 3]])  # 0-3 (30 m) crosses a cut that 2-3 (10 m) also crosses
    assert g._bottleneck_is_certified(positions, good, g._pair_distances(positions, good))
    assert not g._bottleneck_is_certified(positions, bad, g._pair_distances(positions, bad))


def test_cluster_counts_above_the_condensed_limit_agree_with_the_dense_count():
    rng = np.random.default_rng(6)
    positions = rng.uniform(0, 1, (g.CONDENSED_LIMIT + 200, 3)) * [2500, 2500, 100]
    count, labels = g.cluster_labels(positions)
    dense = sparse.csr_matrix(g.adjacency(positions, representation="dense"))
    expected_count, expected_labels = sparse.csgraph.connected_components(dense, directed=False)
    assert count == expected_count > 1
    assert np.array_equal(labels, expected_labels)


def test_min_virtual_distance_known_instance():
    positions = np.array([[0, 0, 0], [3, 0, 0], [3, 4, 0], [30, 0, 0.0]])
    assert g.min_virtual_distance(positions) == 27.0
    assert g.min_virtual_distance_literal(positions) == 27.0
    assert g.max_virtual_distance(positions) == 30.0  # (0,0,0)-(30,0,0) beats hypot(27, 4)


def test_max_virtual_distance_hull_path_and_degenerate_swarms():
    rng = np.random.default_rng(1)
    positions = rng.normal(size=(700, 3)) * 100
    assert g.max_virtual_distance(positions) == pytest.approx(pdist(positions).max())
    flat = np.column_stack([rng.uniform(0, 1000, 600), rng.uniform(0, 1000, 600), np.zeros(600)])
    assert g.max_virtual_distance(flat) == pytest.approx(pdist(flat).max())


@given(st.floats(0, 1000), st.floats(0, 1000), st.floats(0, 1))
def test_virtual_distance_interpolates(d_min, d_max, eta):
    printed = g.virtual_distance(d_min, d_max, eta, eta_reading="printed")
    assert printed == pytest.approx(eta * d_min + (1 - eta) * d_max)
    swapped = g.virtual_distance(d_min, d_max, eta, eta_reading="swapped")
    assert swapped == pytest.approx((1 - eta) * d_min + eta * d_max)
    # The default is the reading the evidence supports (claims ledger "eta-reading").
    assert g.virtual_distance(d_min, d_max, eta) == swapped
    assert g.virtual_distance(d_min, d_max, 1 - eta, eta_reading="printed") == pytest.approx(swapped)


def test_unknown_eta_reading_is_refused():
    with pytest.raises(InvalidParameterError, match="'eta_reading' parameter of virtual_distance"):
        g.virtual_distance(1.0, 2.0, 0.3, eta_reading="literal")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="'eta_reading' parameter of virtual_graph"):
        g.virtual_graph(np.array([[0, 0, 0], [1, 0, 0.0]]), 0.3, eta_reading="x")  # type: ignore[arg-type]


@pytest.mark.parametrize("eta", [-0.1, 1.5, float("nan")])
def test_virtual_distance_rejects_eta_out_of_range(eta):
    with pytest.raises(InvalidParameterError, match="'eta' parameter of virtual_distance must be in"):
        g.virtual_distance(1.0, 2.0, eta)
    with pytest.raises(InvalidParameterError, match="'eta' parameter of virtual_graph"):
        g.virtual_graph(np.array([[0, 0, 0], [1, 0, 0.0]]), eta)


@given(vs.swarm_positions(max_n=12), st.floats(0, 1))
def test_virtual_graph_is_connected_and_consistent(positions, eta):
    vrg = g.virtual_graph(positions, eta)
    assert vrg.n == positions.shape[0]
    assert vrg.d_min <= vrg.d_v <= vrg.d_max + 1e-9
    count = g.eigen_cluster_count(vrg.adjacency)
    assert count == 1
    assert vrg.adjacency_inf_norm == g.degree(vrg.adjacency).max()
    lap = vrg.laplacian
    assert np.allclose(lap, g.laplacian(vrg.adjacency))


def test_virtual_graph_eta_extremes():
    positions = np.array([[0, 0, 0], [100, 0, 0], [200, 0, 0], [1000, 0, 0.0]])
    sparse_vrg = g.virtual_graph(positions, 0.0)
    assert sparse_vrg.d_v == sparse_vrg.d_min == 800.0 and sparse_vrg.eta_reading == "swapped"
    complete = g.virtual_graph(positions, 1.0)
    assert complete.d_v == 1000.0
    assert complete.adjacency.sum() == 12
    printed = g.virtual_graph(positions, 1.0, eta_reading="printed")
    assert printed.d_v == 800.0 and printed.eta_reading == "printed"


def test_virtual_graph_of_coincident_uavs():
    vrg = g.virtual_graph(np.zeros((3, 3)))
    assert vrg.d_min == vrg.d_max == 0.0
    assert vrg.adjacency.sum() == 6


@pytest.mark.parametrize(
    "func", [g.min_virtual_distance, g.min_virtual_distance_literal, g.max_virtual_distance, g.virtual_graph]
)
def test_too_few_uavs(func):
    with pytest.raises(TooFewUAVsError, match="'positions' parameter of .* must be at least 2 UAVs"):
        func(np.zeros((1, 3)))


@pytest.mark.parametrize(
    "bad, pattern",
    [
        (np.zeros((3, 2)), r"shape \(n, 3\)"),
        (np.zeros(3), r"shape \(n, 3\)"),
        (np.array([[0, 0, np.nan], [1, 1, 1]]), "finite coordinates.*row 0"),
        (np.array([[0, 0, 0], [np.inf, 1, 1]]), "finite coordinates.*row 1"),
        ([["a", "b", "c"]], "numbers"),
    ],
)
def test_bad_positions(bad, pattern):
    with pytest.raises(InvalidPositionsError, match=pattern):
        g.adjacency(bad)
    with pytest.raises(InvalidPositionsError, match="'positions' parameter of virtual_graph"):
        g.virtual_graph(bad)


def test_trivial_swarms():
    assert g.is_connected(np.zeros((0, 3)))
    assert g.is_connected(np.zeros((1, 3)))
    assert g.cluster_labels(np.zeros((0, 3)))[0] == 0
    assert g.pairwise_distances(np.zeros((1, 3))).shape == (1, 1)


def test_sparse_virtual_graph_at_eta_one_keeps_the_bottleneck_pair():
    # Two UAVs 1200.1316490989643 m apart: cKDTree.query_pairs(d) misses the pair (it compares
    # squared distances), query_pairs(d * (1 + 1e-15)) finds it.
    positions = np.array([[636.962, 269.787, 40.974], [16.528, 813.27, 912.756]])
    dense = g.virtual_graph(positions, 1.0, representation="dense")
    assert dense.adjacency.sum() == 2
    vrg = g.virtual_graph(positions, 1.0, representation="sparse")
    assert vrg.adjacency.nnz == 2


def test_d_min_connects_the_dense_graph_bit_for_bit():
    # Found by the property suite: with einsum lengths the MST bottleneck was one ulp below the
    # pdist length of the same pair, so the graph at d_min was disconnected.
    positions = np.array(
        [[262.5, 0.0, 0.0], [187.5, 225.0, 30.0], [0.0, 0.0, 0.0], [0.0, 150.0, 0.0], [262.500000001, 1e-9, 1e-9]]
    )
    d_min = g.min_virtual_distance(positions)
    assert d_min == g.min_virtual_distance_literal(positions)
    assert g.is_connected(positions, DistanceThreshold(d_min))
    assert not g.is_connected(positions, DistanceThreshold(np.nextafter(d_min, 0.0)))


@settings(max_examples=40, deadline=None)
@given(vs.swarm_positions(min_n=2, max_n=40), st.sampled_from([DistanceThreshold(), DistanceThreshold(300.0), CLECLink(form="rician")]))
def test_clusters_from_the_spanning_tree_equal_the_link_graphs(positions, link_model):
    count, labels = g._spanning_tree_clusters(positions, link_model)
    expected = g.cluster_labels(positions, link_model, representation="dense")
    assert count == expected[0] and np.array_equal(labels, expected[1])


def test_bunched_uavs_above_the_condensed_limit_are_counted_without_their_pairs(monkeypatch):
    rng = np.random.default_rng(8)
    bunched = np.vstack([rng.normal(size=(700, 3)) * 30, rng.normal(size=(700, 3)) * 30 + [4000, 0, 0]])
    monkeypatch.setattr(g, "adjacency", lambda *args, **kwargs: pytest.fail("the pairs within range were built"))
    count, labels = g.cluster_labels(bunched)
    assert count == 2 and set(labels[:700]) == {0} and set(labels[700:]) == {1}
