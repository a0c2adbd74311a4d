"""Unit and property tests of usnet_opt.gco (eq. virtual_gcn_equ, Proposition 1, eq. q*)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import sparse

from usnet_opt import gco
from usnet_opt.errors import InvalidParameterError, InvalidPositionsError, TooFewUAVsError
from usnet_opt.graph import VirtualGraph, is_connected, laplacian, virtual_graph
from usnet_opt.links import DistanceThreshold
from validation import strategies as vs

TWO = np.array([[0.0, 0.0, 0.0], [200.0, 0.0, 0.0]])


def _graph(matrix: np.ndarray) -> VirtualGraph:
    return VirtualGraph(matrix.astype(bool), laplacian(matrix.astype(bool)), np.nan, np.nan, np.nan, np.nan)


@given(vs.virtual_graphs_with_positions(), st.floats(1e-3, 3.0), st.integers(1, 4))
def test_gco_keeps_the_centroid(instance, epsilon, steps):
    graph, positions = instance
    propagation = gco.propagation_matrix(graph, epsilon)
    current = positions
    for _ in range(steps):
        current = gco.gco_step(current, propagation)
    scale = max(np.abs(positions).max(), np.abs(current).max(), 1.0)
    assert np.allclose(current.mean(axis=0), positions.mean(axis=0), atol=1e-9 * scale)


@given(vs.adversarial_adjacency(), st.floats(1e-3, 2.0))
def test_propagation_matrix_is_i_minus_h_l(matrix, epsilon):
    graph = _graph(matrix)
    h = gco.step_size(graph, epsilon)
    assert h == pytest.approx(epsilon / matrix.sum(axis=1).max())
    dense = gco.propagation_matrix(graph, epsilon)
    assert np.allclose(dense, np.eye(matrix.shape[0]) - h * laplacian(matrix.astype(float)))
    assert np.allclose(dense.sum(axis=0), 1.0) and np.allclose(dense.sum(axis=1), 1.0)
    assert np.allclose(dense, dense.T)
    if epsilon <= 1.0:
        assert dense.min() >= -1e-15  # non-negative: each step is a convex combination
    as_sparse = gco.propagation_matrix(graph, epsilon, representation="sparse")
    assert sparse.issparse(as_sparse)
    assert np.allclose(as_sparse.toarray(), dense)


def test_propagation_matrix_documented_example_and_sparse_graphs():
    graph = virtual_graph(TWO, eta=1.0)
    assert gco.propagation_matrix(graph, 0.5).tolist() == [[0.5, 0.5], [0.5, 0.5]]
    sparse_graph = virtual_graph(TWO, eta=1.0, representation="sparse")
    assert sparse.issparse(gco.propagation_matrix(sparse_graph, 0.5))
    assert np.allclose(gco.propagation_matrix(sparse_graph, 0.5, representation="dense"), 0.5)
    with pytest.raises(InvalidParameterError, match="'representation' parameter of propagation_matrix"):
        gco.propagation_matrix(graph, 0.5, representation="coo")


@pytest.mark.parametrize("epsilon", [0.0, -1.0, float("nan"), float("inf"), "one"])
def test_epsilon_must_be_positive(epsilon):
    graph = virtual_graph(TWO)
    with pytest.raises(InvalidParameterError, match="'epsilon' parameter of step_size must be a finite number > 0"):
        gco.step_size(graph, epsilon)
    with pytest.raises(InvalidParameterError, match="'epsilon'"):
        gco.iterate_to_connected(TWO, epsilon=epsilon)


def test_step_size_needs_an_edge():
    empty = _graph(np.zeros((2, 2)))
    with pytest.raises(InvalidParameterError, match="'graph' parameter of step_size must have at least one edge"):
        gco.step_size(empty)


def test_two_nodes_epsilon_one_never_connects_and_says_so_at_once():
    # I - H L_v = [[0, 1], [1, 0]]: the two nodes swap at every step, so the iteration stops as
    # soon as an iterate repeats (it ran to max_iterations before: 10,000 steps, seconds).
    result = gco.iterate_to_connected(TWO, epsilon=1.0, max_iterations=50, record_trajectory=True)
    assert not result.converged
    assert result.reason == "oscillates"
    assert result.k_star is None and result.L_max is None
    assert result.iterations == 2
    assert result.H == 1.0
    assert np.allclose(result.trajectory[1], TWO[::-1]) and np.allclose(result.trajectory[2], TWO)
    assert result.trajectory.shape == (3, 2, 3)


def test_a_slow_contraction_is_not_taken_for_an_oscillation():
    # epsilon = 0.999: the offset shrinks by 0.998 per step, alternating sides; never an oscillation.
    apart = np.array([[0.0, 0, 0], [5000.0, 0, 0]])
    result = gco.iterate_to_connected(apart, epsilon=0.999)
    assert result.reason == "connected" and result.k_star > 1000


def test_two_nodes_epsilon_half_connects_in_one_step():
    result = gco.iterate_to_connected(TWO, epsilon=0.5)
    assert result.converged and result.reason == "connected"
    assert result.k_star == 1 and result.L_max == pytest.approx(100.0)
    assert np.allclose(result.positions, [[100, 0, 0], [100, 0, 0]])


@pytest.mark.parametrize("epsilon", [2.5, 10.0])
def test_large_epsilon_diverges(epsilon):
    result = gco.iterate_to_connected(TWO, epsilon=epsilon)
    assert not result.converged and result.reason == "diverged"
    assert result.k_star is None
    assert result.iterations < 100


def test_already_connected_input():
    positions = np.array([[0.0, 0, 0], [100.0, 0, 0]])
    result = gco.iterate_to_connected(positions)
    assert result.reason == "already connected" and result.k_star == 0 and result.L_max == 0.0
    assert np.array_equal(result.positions, positions) and result.positions is not positions


@settings(max_examples=100)
@given(vs.clustered_positions(), st.floats(0.0, 1.0), st.floats(0.05, 0.95))
def test_k_star_is_the_first_connected_iterate(positions, eta, epsilon):
    result = gco.iterate_to_connected(positions, eta=eta, epsilon=epsilon, record_trajectory=True, max_iterations=3000)
    if not result.converged:
        assert result.reason == "max_iterations"
        return
    assert is_connected(result.positions)
    assert np.array_equal(result.positions, result.trajectory[result.k_star])
    for frame in result.trajectory[: result.k_star]:
        assert not is_connected(frame)
    assert result.L_max == pytest.approx(np.linalg.norm(result.positions - positions, axis=1).max())
    # The iterate is (I - H L_v)^k* X.
    propagation = gco.propagation_matrix(result.graph, epsilon)
    assert np.allclose(np.linalg.matrix_power(propagation, result.k_star) @ positions, result.positions, atol=1e-6)


def test_given_graph_is_reused_and_link_model_respected():
    positions = np.array([[0.0, 0, 0], [300.0, 0, 0], [600.0, 0, 0]])
    graph = virtual_graph(positions, 1.0)
    result = gco.iterate_to_connected(positions, graph=graph, epsilon=0.5)
    assert result.graph is graph
    loose = gco.iterate_to_connected(positions, link_model=DistanceThreshold(300.0))
    assert loose.reason == "already connected"


@pytest.mark.parametrize(
    "kwargs, error, pattern",
    [
        ({"positions": np.zeros((1, 3))}, TooFewUAVsError, "at least 2 UAVs"),
        ({"positions": np.zeros((2, 2))}, InvalidPositionsError, r"shape \(n, 3\)"),
        ({"positions": np.array([[np.nan, 0, 0], [1, 1, 1]])}, InvalidPositionsError, "finite"),
        ({"positions": TWO, "max_iterations": 0}, InvalidParameterError, "'max_iterations'"),
        ({"positions": TWO, "max_iterations": 2.5}, InvalidParameterError, "'max_iterations'"),
        ({"positions": TWO, "eta": 2.0}, InvalidParameterError, "'eta'"),
    ],
)
def test_iterate_to_connected_rejects_bad_input(kwargs, error, pattern):
    positions = kwargs.pop("positions")
    with pytest.raises(error, match=pattern):
        gco.iterate_to_connected(positions, **kwargs)


def test_graph_of_the_wrong_size_is_rejected_clearly():
    graph = virtual_graph(np.array([[0.0, 0, 0], [300.0, 0, 0], [600.0, 0, 0]]))
    with pytest.raises(InvalidParameterError, match="'graph' parameter of iterate_to_connected"):
        gco.iterate_to_connected(TWO, graph=graph)
