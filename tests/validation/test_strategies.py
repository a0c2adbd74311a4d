"""Tests of validation.strategies: what each strategy generates."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usnet_opt.graph import VirtualGraph, number_of_clusters
from validation import strategies as vs

FAST = settings(max_examples=50)


def _graph(matrix: np.ndarray) -> nx.Graph:
    return nx.from_numpy_array(matrix.astype(int))


def _valid_adjacency(matrix: np.ndarray) -> None:
    assert matrix.dtype == bool and matrix.ndim == 2 and matrix.shape[0] == matrix.shape[1]
    assert np.array_equal(matrix, matrix.T) and not np.diag(matrix).any()


@FAST
@given(vs.swarm_positions(min_n=2, max_n=7))
def test_swarm_positions_lie_in_one_of_the_boxes(positions):
    assert positions.ndim == 2 and positions.shape[1] == 3 and 2 <= positions.shape[0] <= 7
    assert np.all(np.isfinite(positions)) and positions.min() >= 0
    assert any(np.all(positions <= np.asarray(box)) for box in (vs.PAPER_BOX,) + vs.SMALL_BOXES)


@FAST
@given(vs.swarm_positions(box=vs.PAPER_BOX))
def test_swarm_positions_in_the_papers_box(positions):
    assert np.all(positions <= [1000, 1000, 100])


@FAST
@given(vs.clustered_positions())
def test_clustered_positions_are_disconnected(positions):
    assert number_of_clusters(positions) >= 2


@FAST
@given(vs.near_duplicate_positions())
def test_near_duplicates_have_a_pair_within_a_nanometre(positions):
    from scipy.spatial.distance import pdist

    assert positions.shape[0] >= 2
    assert pdist(positions).min() <= 2e-9


@given(vs.adversarial_adjacency(max_n=9))
def test_adversarial_graphs_are_connected(matrix):
    _valid_adjacency(matrix)
    assert 2 <= matrix.shape[0] <= 9 and nx.is_connected(_graph(matrix))


@FAST
@given(vs.disconnected_adjacency())
def test_disconnected_graphs_are_disconnected(matrix):
    _valid_adjacency(matrix)
    assert nx.number_connected_components(_graph(matrix)) == 2
    assert matrix.any()


def test_builders_match_known_spectra():
    for n in (2, 5, 9):
        eigenvalues = np.linalg.eigvalsh(nx.laplacian_matrix(_graph(vs.path_adjacency(n))).toarray().astype(float))
        assert eigenvalues[1] == pytest.approx(2 * (1 - math.cos(math.pi / n)))
    assert vs.star_adjacency(5).sum(axis=1).tolist() == [4, 1, 1, 1, 1]
    assert vs.cycle_adjacency(6).sum(axis=1).tolist() == [2] * 6
    bipartite = vs.complete_bipartite_adjacency(3, 3)
    assert np.linalg.eigvalsh(np.diag(bipartite.sum(1)) - bipartite.astype(float))[-1] == pytest.approx(6.0)
    assert vs.complete_adjacency(4).sum() == 12
    assert vs.two_node_adjacency().astype(int).tolist() == [[0, 1], [1, 0]]


def test_family_coverage():
    """The adversarial families all occur (a path, a star, an even cycle, K_{m,m}, K_2)."""
    seen: set[str] = set()

    @settings(max_examples=300, database=None)
    @given(vs.adversarial_adjacency(max_n=8))
    def collect(matrix):
        graph = _graph(matrix)
        degrees = sorted(d for _, d in graph.degree())
        n = matrix.shape[0]
        if n == 2:
            seen.add("two")
        if nx.is_bipartite(graph) and len(set(degrees)) == 1 and n > 2:
            seen.add("bipartite-regular")
        if degrees == [1, 1] + [2] * (n - 2) and n > 2:
            seen.add("path")
        if n > 3 and degrees == [1] * (n - 1) + [n - 1]:
            seen.add("star")

    collect()
    assert {"two", "bipartite-regular", "path", "star"} <= seen


@FAST
@given(vs.graphs_with_signals(count=2, scale=10.0))
def test_graphs_with_signals_shapes(instance):
    matrix, first, second = instance
    assert first.shape == second.shape == (matrix.shape[0], 3)
    assert np.abs(first).max() <= 10 and np.abs(second).max() <= 10


@FAST
@given(vs.virtual_graphs_with_positions(max_n=8))
def test_virtual_graphs_with_positions(instance):
    graph, positions = instance
    assert isinstance(graph, VirtualGraph) and graph.n == positions.shape[0]
    assert nx.is_connected(_graph(np.asarray(graph.adjacency)))


@FAST
@given(vs.epsilons(0.2, 0.7))
def test_epsilons_in_range(epsilon):
    assert 0.2 <= epsilon <= 0.7


def test_boxes():
    assert vs.PAPER_BOX == (1000.0, 1000.0, 100.0)

    @settings(max_examples=30, database=None)
    @given(vs.boxes())
    def check(box):
        assert len(box) == 3 and min(box) > 0

    check()


@FAST
@given(vs.adversarial_laplacians(max_n=7))
def test_laplacians_are_laplacians_and_are_accepted_by_the_checks(lap):
    from validation.properties import as_virtual_graph

    assert np.allclose(lap, lap.T) and np.allclose(lap.sum(axis=1), 0) and np.all(np.diag(lap) >= 1)
    graph = as_virtual_graph(lap)
    assert np.array_equal(np.asarray(graph.adjacency), lap < 0)


def test_the_plain_builders_come_from_validation_instances():
    import subprocess
    import sys

    from validation import instances

    for name in instances.__all__:
        assert getattr(vs, name) is getattr(instances, name), name
        assert name in vs.__all__
    assert instances.path_adjacency(4).sum() == 6 and instances.complete_bipartite_adjacency(2, 2).sum() == 8
    # validation.instances needs no hypothesis: importing it imports none.
    code = "import sys, validation.instances; print(any(m.startswith('hypothesis') for m in sys.modules))"
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0 and completed.stdout.strip() == "False", completed.stderr
