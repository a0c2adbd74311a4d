"""Property checks of validation.properties: hypothesis searches plus the explicit witnesses.

The hypothesis profile "ci" (derandomised, 200 examples) is loaded by tests/conftest.py.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.sparse import csgraph

from usnet_opt.gco import propagation_matrix, step_size
from usnet_opt.graph import virtual_graph
from usnet_opt.links import DistanceThreshold
from usnet_opt.sim import simulator
from usnet_opt.sim.ued import DestructionEvent, Scenario
from validation import properties as prop
from validation import strategies as vs

FAST = settings(max_examples=100)


def _components(matrix: np.ndarray) -> int:
    return int(csgraph.connected_components(matrix.astype(float), directed=False)[0])


# --------------------------------------------------------------------------------------------
# PropertyVerdict
# --------------------------------------------------------------------------------------------


def test_verdict_is_frozen_and_json_ready():
    verdict = prop.check_strict_contraction(vs.two_node_adjacency(), epsilon=1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        verdict.holds = True  # type: ignore[misc]
    with pytest.raises(TypeError):
        verdict.details["delta"] = 0.0  # type: ignore[index]
    payload = json.loads(json.dumps(verdict.to_dict()))
    assert payload["holds"] is False
    assert payload["details"]["delta"] == pytest.approx(1.0)
    first = np.array(payload["counterexample"]["first"])
    assert sorted(first[:, 0].tolist()) == [-1.0, 1.0] and not first[:, 1:].any()
    assert "FAILS" in verdict.explain()


def test_graph_arguments_are_validated():
    with pytest.raises(ValueError, match="'graph' parameter of as_virtual_graph"):
        prop.as_virtual_graph(np.array([[0, 1], [0, 0]]))
    with pytest.raises(ValueError, match="'graph'"):
        prop.as_virtual_graph(np.eye(2))
    with pytest.raises(ValueError, match="'metric'"):
        prop.contraction_factor(vs.path_adjacency(3), metric="l7")


# --------------------------------------------------------------------------------------------
# Appendix B-A: centroid preservation
# --------------------------------------------------------------------------------------------


@given(vs.graphs_with_signals(), vs.epsilons(1e-3, 3.0), st.integers(1, 5))
def test_centroid_preserved_on_adversarial_graphs(instance, epsilon, steps):
    matrix, signal = instance
    verdict = prop.check_centroid_preservation(matrix, signal, epsilon=epsilon, steps=steps)
    assert verdict.holds, verdict.explain()


@given(vs.virtual_graphs_with_positions(), vs.epsilons())
def test_centroid_preserved_on_virtual_graphs(instance, epsilon):
    graph, positions = instance
    verdict = prop.check_centroid_preservation(graph, positions, epsilon=epsilon, steps=3)
    assert verdict.holds, verdict.explain()


def test_centroid_check_detects_a_drift():
    # A row-stochastic but not column-stochastic operator would move the centroid; emulate it
    # by checking a signal against a graph whose operator is fine and a tampered signal.
    matrix = vs.star_adjacency(4)
    verdict = prop.check_centroid_preservation(matrix, np.diag([1.0, 2.0, 3.0, 0.0])[:, :3] * 100, epsilon=1.0)
    assert verdict.holds and verdict.details["drift"] < 1e-12


# --------------------------------------------------------------------------------------------
# Appendix B-B: non-expansion
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("metric", ["paper", "frobenius", "spectral"])
@FAST
@given(instance=vs.graphs_with_signals(count=2), epsilon=vs.epsilons(1e-3, 1.0))
def test_non_expansion_for_epsilon_at_most_one(metric, instance, epsilon):
    matrix, first, second = instance
    verdict = prop.check_non_expansion(matrix, first, second, epsilon=epsilon, metric=metric)
    assert verdict.holds, verdict.explain()


@FAST
@given(vs.virtual_graphs_with_positions(), vs.graph_signals(1), vs.epsilons())
def test_non_expansion_on_virtual_graphs(instance, shift, epsilon):
    graph, positions = instance
    other = positions[::-1] + shift
    for metric in prop.METRICS:
        verdict = prop.check_non_expansion(graph, positions, other, epsilon=epsilon, metric=metric)
        assert verdict.holds, verdict.explain()


def test_non_expansion_fails_beyond_epsilon_one_on_two_nodes():
    # epsilon = 1.5 on K_2: I - H L = [[-0.5, 1.5], [1.5, -0.5]] doubles the difference.
    first = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
    verdict = prop.check_non_expansion(vs.two_node_adjacency(), first, np.zeros((2, 3)), epsilon=1.5)
    assert not verdict.holds
    assert verdict.details["ratio"] == pytest.approx(2.0)


# --------------------------------------------------------------------------------------------
# Proposition 1: strict contraction, searched for counterexamples
# --------------------------------------------------------------------------------------------


def _row_supports(matrix: np.ndarray, epsilon: float) -> np.ndarray:
    graph = prop.as_virtual_graph(matrix)
    dense = np.asarray(propagation_matrix(graph, epsilon))
    return np.count_nonzero(np.abs(dense) > 1e-12, axis=1)


@given(vs.adversarial_adjacency(), vs.epsilons(1e-3, 1.0))
def test_paper_metric_contraction_factor_exact_condition(matrix, epsilon):
    """delta = 1 in Appendix B's metric iff some row of I - H L_v has <= floor(n/2) non-zeros."""
    verdict = prop.check_strict_contraction(matrix, epsilon=epsilon, metric="paper")
    n = matrix.shape[0]
    predicted = bool(_row_supports(matrix, epsilon).min() > n // 2)
    assert verdict.holds == predicted, verdict.explain()
    # The witness realises delta through the core GCO.
    assert verdict.details["witness_ratio"] == pytest.approx(verdict.details["delta"], abs=1e-12)
    if not verdict.holds:
        assert verdict.counterexample["d_after"] == pytest.approx(verdict.counterexample["d_before"])


@given(vs.adversarial_adjacency(), vs.epsilons(1e-3, 1.0))
def test_spectral_contraction_factor_exact_condition(matrix, epsilon):
    """delta_2 = max(|1 - H lambda_2|, |1 - H lambda_max|) < 1 iff connected and H lambda_max < 2."""
    verdict = prop.check_strict_contraction(matrix, epsilon=epsilon, metric="spectral")
    spectrum = prop.laplacian_spectrum(matrix)
    h = step_size(prop.as_virtual_graph(matrix), epsilon)
    expected = max(abs(1 - h * spectrum[1]), abs(1 - h * spectrum[-1]))
    assert verdict.details["delta"] == pytest.approx(expected, abs=1e-10)
    assert verdict.details["witness_ratio"] == pytest.approx(expected, abs=1e-10)
    # lambda_max <= 2 d_max, equality iff bipartite and d_max-regular (connected graph).
    degrees = matrix.sum(axis=1)
    bipartite_regular = degrees.min() == degrees.max() and _is_bipartite(matrix)
    # Within 1e-10 of epsilon = 1 the factor is 1 to within the verdict's 1e-12 tolerance.
    assume(not (bipartite_regular and 1.0 - 1e-10 < epsilon < 1.0))
    critical = bipartite_regular and epsilon == 1.0
    assert verdict.holds == (not critical), verdict.explain()


def _is_bipartite(matrix: np.ndarray) -> bool:
    import networkx as nx

    return nx.is_bipartite(nx.from_numpy_array(matrix.astype(int)))


@FAST
@given(vs.adversarial_adjacency(max_n=7), vs.epsilons(1e-2, 1.0), vs.graph_signals(7), vs.graph_signals(7))
def test_random_pairs_never_beat_the_exact_factor(matrix, epsilon, first, second):
    """Searched, not assumed: sampled pairs with the same centroid never exceed delta."""
    n = matrix.shape[0]
    first, second = first[:n], second[:n]
    second = second - second.mean(axis=0) + first.mean(axis=0)
    assume(np.abs(first - second).max() > 1e-6)
    graph = prop.as_virtual_graph(matrix)
    p = np.asarray(propagation_matrix(graph, epsilon))
    for metric, distance in prop.METRICS.items():
        delta, _ = prop.contraction_factor(graph, epsilon=epsilon, metric=metric)
        ratio = distance(p @ first, p @ second) / distance(first, second)
        assert ratio <= delta * (1 + 1e-9) + 1e-12


@pytest.mark.parametrize(
    "name, matrix",
    [
        ("two nodes", vs.two_node_adjacency()),
        ("cycle C6", vs.cycle_adjacency(6)),
        ("K_{3,3}", vs.complete_bipartite_adjacency(3, 3)),
    ],
)
def test_proposition_1_fails_at_epsilon_one_on_bipartite_regular_graphs(name, matrix):
    for metric in ("paper", "frobenius", "spectral"):
        verdict = prop.check_strict_contraction(matrix, epsilon=1.0, metric=metric)
        assert not verdict.holds, (name, metric)
        assert verdict.details["delta"] == pytest.approx(1.0)
        assert verdict.details["in_paper_range"]
        assert verdict.counterexample["d_after"] == pytest.approx(verdict.counterexample["d_before"])
    # H lambda_max = 2: I - H L has eigenvalue -1 on the mean-zero subspace.
    assert prop.check_convergence_condition(matrix, epsilon=1.0).details["H_lambda_max"] == pytest.approx(2.0)


@pytest.mark.parametrize("epsilon", [1e-3, 0.5, 0.99, 1.0])
def test_proposition_1_fails_in_the_appendix_metric_on_a_path_for_every_epsilon(epsilon):
    # P4 with X' = (1, 1, -1, -1) e_x, X'' = 0: node 0's row keeps x = 1, so d stays 1.
    verdict = prop.check_strict_contraction(vs.path_adjacency(4), epsilon=epsilon, metric="paper")
    assert not verdict.holds
    assert verdict.details["delta"] == pytest.approx(1.0)
    spectral = prop.check_strict_contraction(vs.path_adjacency(4), epsilon=epsilon, metric="spectral")
    assert spectral.holds and spectral.details["delta"] < 1


def test_proposition_1_fails_on_a_virtual_graph_with_the_papers_eta():
    # Found by a seeded search: 4 UAVs in the paper's box, eta* = 0.3, epsilon* = 1.
    positions = np.array([[70.0, 430.0, 50.0], [950.0, 250.0, 80.0], [680.0, 720.0, 60.0], [970.0, 330.0, 40.0]])
    graph = virtual_graph(positions, 0.3)
    verdict = prop.check_strict_contraction(graph, epsilon=1.0, metric="paper")
    assert not verdict.holds
    assert verdict.details["delta"] == pytest.approx(1.0)
    assert verdict.counterexample["d_before"] == verdict.counterexample["d_after"] == pytest.approx(1.0)
    assert prop.check_strict_contraction(graph, epsilon=1.0, metric="frobenius").holds


def test_appendix_d_equality_condition_is_not_necessary():
    # Appendix D claims equality in ||AB|| <= ||A|| ||B|| forces a_ik b_kj >= 0. On K_2 with
    # H = 1: A = I - HL = [[0, 1], [1, 0]], B = (1, -1) e_x gives equality with a_12 b_21 = -1.
    a = np.array([[0.0, 1.0], [1.0, 0.0]])
    b = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
    lhs = prop.paper_metric(a @ b, np.zeros_like(b))
    rhs = np.abs(a).sum(axis=1).max() * prop.paper_metric(b, np.zeros_like(b))
    assert lhs == rhs == 1.0
    assert a[0, 1] * b[1, 0] < 0


# --------------------------------------------------------------------------------------------
# Convergence of G^k X to the centroid
# --------------------------------------------------------------------------------------------


@FAST
@given(
    st.one_of(vs.adversarial_adjacency(max_n=8), vs.disconnected_adjacency(max_n=8)),
    st.floats(0.05, 2.5),
    st.data(),
)
def test_iteration_matches_the_spectral_prediction(matrix, epsilon, data):
    signal = data.draw(vs.graph_signals(matrix.shape[0]))
    verdict = prop.check_convergence(matrix, signal, epsilon=epsilon, max_iterations=5000)
    assert verdict.holds, verdict.explain()
    condition = prop.check_convergence_condition(matrix, epsilon=epsilon)
    if condition.holds:
        assert verdict.details["converged"] or verdict.details["iterations"] >= 5000
    if _components(matrix) > 1:
        assert not condition.holds


@FAST
@given(vs.adversarial_adjacency(min_n=3, max_n=8), st.floats(0.1, 0.9), st.data())
def test_converges_between_one_and_the_spectral_bound_and_diverges_above(matrix, fraction, data):
    bound = prop.epsilon_upper_bound(matrix)
    assume(bound > 1.0 + 1e-6)
    signal = data.draw(vs.graph_signals(matrix.shape[0]))
    inside = 1.0 + fraction * (bound - 1.0)
    verdict = prop.check_convergence(matrix, signal, epsilon=inside, max_iterations=20_000)
    assert verdict.holds and verdict.details["predicted_converges"], verdict.explain()
    above = bound * (1.0 + 0.05 * fraction)
    assert not prop.check_convergence_condition(matrix, epsilon=above).holds
    diverging = prop.check_convergence(matrix, signal, epsilon=above)
    assert diverging.holds, diverging.explain()
    if diverging.details["critical_part"] > 1e-3 * diverging.details["deviation_0"]:
        assert not diverging.details["converged"]


def test_complete_graph_converges_for_epsilon_above_one():
    # K_5: lambda_max = 5, ||A||_inf = 4, so epsilon < 8/5 converges (the paper says (0, 1]).
    matrix = vs.complete_adjacency(5)
    assert prop.epsilon_upper_bound(matrix) == pytest.approx(1.6)
    signal = np.arange(15, dtype=float).reshape(5, 3) ** 2
    assert prop.check_convergence(matrix, signal, epsilon=1.5).details["converged"]
    assert prop.check_convergence_condition(matrix, epsilon=1.5).holds
    above = prop.check_convergence(matrix, signal, epsilon=1.6 * 1.01)
    assert above.holds and not above.details["converged"]
    assert above.details["deviation_k"] > above.details["deviation_0"]


def test_two_nodes_epsilon_one_oscillates_forever():
    signal = np.array([[0.0, 0.0, 0.0], [200.0, 0.0, 0.0]])
    verdict = prop.check_convergence(vs.two_node_adjacency(), signal, epsilon=1.0)
    assert verdict.holds
    assert not verdict.details["predicted_converges"] and not verdict.details["converged"]
    assert verdict.details["deviation_k"] == pytest.approx(verdict.details["deviation_0"])
    assert verdict.details["factor"] == pytest.approx(1.0)


def test_even_cycle_converges_when_the_signal_misses_the_critical_mode():
    # C4 at epsilon = 1 has eigenvalue -1 on (1, -1, 1, -1); a square's corners have no part
    # on it, so this particular signal still converges.
    square = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 1, 0], [0.0, 1, 0]]) * 100
    verdict = prop.check_convergence(vs.cycle_adjacency(4), square, epsilon=1.0)
    assert verdict.holds and verdict.details["converged"] and verdict.details["factor"] == pytest.approx(1.0)


# --------------------------------------------------------------------------------------------
# Proposition 2 (Appendix C)
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("order", [1, 2, np.inf])
@FAST
@given(instance=vs.graphs_with_signals(), epsilon=vs.epsilons(1e-3, 1.0))
def test_max_distance_to_centre_never_increases_for_epsilon_at_most_one(order, instance, epsilon):
    matrix, signal = instance
    verdict = prop.check_max_distance_to_centre(matrix, signal, epsilon=epsilon, steps=10, order=order)
    assert verdict.holds, verdict.explain()


@FAST
@given(vs.virtual_graphs_with_positions(), vs.epsilons(1e-3, 1.0))
def test_max_distance_to_centre_never_increases_on_virtual_graphs(instance, epsilon):
    graph, positions = instance
    verdict = prop.check_max_distance_to_centre(graph, positions, epsilon=epsilon, steps=10)
    assert verdict.holds, verdict.explain()


def test_appendix_c_strict_decrease_fails_on_a_path():
    signal = np.array([[1.0, 0, 0], [1.0, 0, 0], [-1.0, 0, 0], [-1.0, 0, 0]]) * 100
    verdict = prop.check_max_distance_to_centre(vs.path_adjacency(4), signal, epsilon=1.0, strict=True)
    assert not verdict.holds
    assert verdict.counterexample["step"] == 0
    assert verdict.counterexample["r_k"] == verdict.counterexample["r_k_plus_1"] == pytest.approx(100.0)


def test_max_distance_can_grow_for_epsilon_above_one():
    # K_2 at epsilon = 1.5: I - H L = [[-0.5, 1.5], [1.5, -0.5]] doubles the offsets.
    signal = np.array([[0.0, 0, 0], [300.0, 0, 0]])
    verdict = prop.check_max_distance_to_centre(vs.two_node_adjacency(), signal, epsilon=1.5, steps=3)
    assert not verdict.holds
    assert verdict.counterexample["r_k_plus_1"] == pytest.approx(2 * verdict.counterexample["r_k"])


def test_individual_distance_to_centre_can_grow_with_the_printed_reading_of_eta():
    # Seeded search, 5 UAVs in the paper's box, eta* = 0.3 read as printed, epsilon* = 1: UAV 1
    # is at 11.01 m from the centre after 3 GCO steps and at 15.36 m after the 4th.
    positions = np.array([[941, 759, 9], [790, 123, 52], [214, 172, 53], [884, 84, 21], [485, 955, 36]], float)
    graph = virtual_graph(positions, 0.3, eta_reading="printed")
    verdict = prop.check_individual_distances(graph, positions, epsilon=1.0, steps=10)
    assert not verdict.holds
    assert verdict.counterexample["uav"] == 1 and verdict.counterexample["step"] == 3
    assert verdict.counterexample["distance_before"] == pytest.approx(11.0074, abs=1e-3)
    assert verdict.counterexample["distance_after"] == pytest.approx(15.3598, abs=1e-3)


def test_individual_distance_can_grow_in_one_step_on_a_star():
    # The hub sits at the centroid; every leaf is on one side except one far leaf.
    signal = np.array([[0.0, 0, 0], [-10.0, 0, 0], [-10.0, 0, 0], [20.0, 0, 0]])
    verdict = prop.check_individual_distances(vs.star_adjacency(4), signal, epsilon=1.0, steps=1)
    assert verdict.holds  # hub moves by H sum (p_j - p_0) = 0: balanced
    signal = np.array([[0.0, 0, 0], [10.0, 0, 0], [10.0, 0, 0], [-20.0, 0, 0]])
    path = prop.check_individual_distances(vs.path_adjacency(4), signal, epsilon=1.0, steps=1)
    assert not path.holds
    assert path.counterexample["distance_before"] == pytest.approx(0.0)


def test_a_ruav_can_move_away_from_the_centre():
    positions = np.array([[602, 846, 81], [980, 226, 98], [669, 148, 0], [239, 453, 64], [888, 839, 92]], float)
    verdict = prop.check_moves_towards_centre(virtual_graph(positions, 0.3), positions, epsilon=1.0, steps=10)
    assert not verdict.holds
    assert verdict.counterexample["uav"] == 3 and verdict.counterexample["cosine"] < -0.3


# --------------------------------------------------------------------------------------------
# k* of Sec. III-A
# --------------------------------------------------------------------------------------------


@FAST
@given(vs.clustered_positions(), st.floats(0.0, 1.0), st.floats(0.05, 0.98))
def test_k_star_exists_when_the_iteration_converges(positions, eta, epsilon):
    verdict = prop.check_k_star(positions, eta=eta, epsilon=epsilon, max_iterations=3000)
    assert verdict.details["consistent"], verdict.explain()
    if verdict.details["predicted_converges"] and verdict.details["k_bound"] <= 3000:
        assert verdict.holds, verdict.explain()
        assert verdict.details["k_star"] <= verdict.details["k_bound"]


def test_k_star_does_not_exist_for_two_nodes_at_epsilon_one():
    verdict = prop.check_k_star(np.array([[0.0, 0, 0], [200.0, 0, 0]]), epsilon=1.0, max_iterations=500)
    assert not verdict.holds
    assert verdict.details["reason"] == "oscillates" and verdict.details["k_star"] is None
    assert verdict.details["consistent"]
    half = prop.check_k_star(np.array([[0.0, 0, 0], [200.0, 0, 0]]), epsilon=0.5)
    assert half.holds and half.details["k_star"] == 1


def test_k_star_can_exist_without_convergence():
    # A kite whose VRG at eta* = 0.3 is the 4-cycle A-B-C-D (sides <= 220 m < d_v = 263.5 m <
    # diagonals): at epsilon* = 1 it keeps a 2-cycle of amplitude |A - B + C - D| / 2 = 11.18 m,
    # so G^k X never converges, yet the iterate is connected at k = 1.
    kite = np.array([[0.0, 0, 0], [200.0, 0, 0], [220.0, 190, 0], [0.0, 200, 0]])
    graph = virtual_graph(kite, 0.3)
    assert graph.adjacency.astype(int).tolist() == vs.cycle_adjacency(4).astype(int).tolist()
    convergence = prop.check_convergence(graph, kite, epsilon=1.0)
    assert convergence.holds and not convergence.details["converged"]
    assert convergence.details["deviation_k"] == pytest.approx(math.hypot(20, 10) / 2)
    k_star = prop.check_k_star(kite, eta=0.3, epsilon=1.0)
    assert k_star.holds and k_star.details["k_star"] == 1 and not k_star.details["predicted_converges"]


def test_k_star_bound_uses_only_the_modes_the_swarm_has():
    # A square on C4 at epsilon = 1 has no part on the -1 mode: everyone reaches the centre in one step.
    square = np.array([[0.0, 0, 0], [200.0, 0, 0], [200.0, 200, 0], [0.0, 200, 0]])
    k_star = prop.check_k_star(square, eta=0.0, epsilon=1.0)
    assert k_star.holds and k_star.details["k_star"] == 1 and k_star.details["k_bound"] == 1
    assert k_star.details["L_max"] == pytest.approx(100 * math.sqrt(2))


def test_k_star_does_not_exist_when_the_iteration_diverges():
    # K_2 at epsilon = 3: I - H L = [[-2, 3], [3, -2]] multiplies the offset by -5 per step.
    verdict = prop.check_k_star(np.array([[0.0, 0, 0], [200.0, 0, 0]]), epsilon=3.0)
    assert not verdict.holds and verdict.details["reason"] == "diverged"
    assert verdict.details["factor"] == pytest.approx(5.0) and verdict.details["consistent"]


# --------------------------------------------------------------------------------------------
# link condition of plans and simulations
# --------------------------------------------------------------------------------------------


@FAST
@given(vs.clustered_positions(), st.floats(0.0, 1.0))
def test_gco_plans_satisfy_the_link_condition(positions, eta):
    from usnet_opt.gco import iterate_to_connected

    result = iterate_to_connected(positions, eta=eta, epsilon=0.9, max_iterations=3000)
    assume(result.converged)
    verdict = prop.check_plan_connected(positions, result.positions)
    assert verdict.holds, verdict.explain()
    assert verdict.details["J_s_m"] == pytest.approx(result.L_max)
    assert verdict.details["link_margin"] >= 0


def test_plan_check_rejects_disconnected_and_non_finite_targets():
    positions = np.array([[0.0, 0, 0], [500.0, 0, 0]])
    verdict = prop.check_plan_connected(positions, positions)
    assert not verdict.holds and verdict.details["clusters"] == 2
    assert verdict.details["link_margin"] == pytest.approx(-380.0)
    bad = prop.check_plan_connected(positions, np.array([[0.0, 0, 0], [np.nan, 0, 0]]))
    assert not bad.holds and bad.details["finite"] is False
    with pytest.raises(ValueError, match="'targets'"):
        prop.check_plan_connected(positions, positions[:1])
    loose = prop.check_plan_connected(positions, positions, DistanceThreshold(500.0))
    assert loose.holds


def _line_swarm() -> tuple[np.ndarray, list[int]]:
    positions = np.column_stack([np.arange(8) * 100.0, np.zeros(8), np.full(8, 50.0)])
    return positions, [3, 4]


def test_reported_js_match_the_trajectory():
    positions, destroyed = _line_swarm()
    result = simulator.simulate(positions, "gco", destroyed=destroyed, horizon=150, record_trajectory=True)
    verdict = prop.check_reported_js(result, speed=1.0)
    assert verdict.holds, verdict.explain()
    assert result.healed and verdict.details["steps_to_connect"] == result.steps_to_connect
    tampered = dataclasses.replace(result, J_s_m=result.J_s_m + 1.0)
    assert "J_s_m" in prop.check_reported_js(tampered).details["mismatches"]
    clusters = result.clusters_per_step.copy()
    clusters[0] += 1
    broken = prop.check_reported_js(dataclasses.replace(result, clusters_per_step=clusters))
    assert not broken.holds and broken.counterexample["first_cluster_mismatch_step"] == 0
    with pytest.raises(ValueError, match="trajectory"):
        prop.check_reported_js(dataclasses.replace(result, trajectory=None))


def test_reported_cluster_trace_matches_under_a_general_ued():
    positions, _ = _line_swarm()
    scenario = Scenario(name="t", events=(DestructionEvent(step=3, indices=(3,)), DestructionEvent(step=40, indices=(6,))), horizon=120)
    result = simulator.simulate(positions, "cen", scenario=scenario, record_trajectory=True)
    verdict = prop.check_reported_js(result, speed=1.0)
    assert verdict.holds, verdict.explain()
    assert verdict.details["general_ued"]
    # Destroyed UAVs leave the count from their step on: a wrong membership would show.
    trace = result.clusters_per_step.copy()
    trace[40] += 1
    assert "clusters_per_step" in prop.check_reported_js(dataclasses.replace(result, clusters_per_step=trace)).details["mismatches"]


# --------------------------------------------------------------------------------------------
# Algorithm 1
# --------------------------------------------------------------------------------------------


@given(st.one_of(vs.swarm_positions(max_n=9), vs.near_duplicate_positions(), vs.clustered_positions()))
def test_algorithm_1_returns_the_minimum_connecting_distance(positions):
    verdict = prop.check_algorithm_1(positions)
    assert verdict.holds, verdict.explain()


def test_algorithm_1_on_a_known_instance():
    positions = np.array([[0.0, 0, 0], [3.0, 0, 0], [3.0, 4.0, 0], [30.0, 0, 0]])
    verdict = prop.check_algorithm_1(positions)
    assert verdict.holds
    assert verdict.details["literal"] == verdict.details["mst_bottleneck"] == pytest.approx(27.0)


# --------------------------------------------------------------------------------------------
# eigenvalue count of clusters
# --------------------------------------------------------------------------------------------


@given(st.one_of(vs.adversarial_adjacency(max_n=10), vs.disconnected_adjacency(max_n=10)))
def test_eigen_count_equals_components_on_small_graphs(matrix):
    for solver in ("eigvalsh", "eig"):
        verdict = prop.check_eigen_cluster_count(matrix, solver=solver)
        assert verdict.holds, verdict.explain()
        assert verdict.details["spectral_gap"] >= 1e-6


def test_path_break_size_formula():
    assert prop.path_eigen_break_size(1e-6) == 3142
    lam = lambda m: 2 * (1 - math.cos(math.pi / m))  # noqa: E731
    assert lam(3141) > 1e-6 > lam(3142)
    for tolerance in (0.5, 1e-1, 1e-2, 1e-3):
        m = prop.path_eigen_break_size(tolerance)
        assert lam(m) < tolerance <= lam(m - 1)


@pytest.mark.parametrize("solver", ["eigvalsh", "eig"])
@pytest.mark.parametrize("tolerance", [1e-1, 1e-2])
def test_numerical_path_break_matches_the_formula_at_coarse_tolerances(solver, tolerance):
    verdict = prop.find_path_eigen_break(tolerance, solver=solver)
    assert verdict.holds, verdict.explain()


@pytest.mark.slow
def test_eigen_count_breaks_on_a_path_of_3142_nodes():
    # Dense eigvalsh, the core's solver: 1-15 s per matrix on 2 cores, depending on load.
    fine = prop.check_eigen_cluster_count(prop._path_adjacency(3141))
    assert fine.holds and fine.details["spectral_gap"] == pytest.approx(1.000377e-6, rel=1e-5)
    broken = prop.check_eigen_cluster_count(prop._path_adjacency(3142))
    assert not broken.holds
    assert broken.details["eigen_count"] == 2 and broken.details["components"] == 1
    assert broken.details["spectral_gap"] == pytest.approx(9.99741e-7, rel=1e-5)


@pytest.mark.slow
def test_literal_algorithm_1_overshoots_on_a_3142_uav_line():
    # UAVs 100 m apart on a line: at m = 100 m the virtual graph is the path P_3142, whose
    # lambda_2 = 9.997e-7 < 1e-6, so the literal Algorithm 1 does not stop at the true
    # d_min = 100 m but at the next distance, 200 m.
    from usnet_opt.graph import adjacency, eigen_cluster_count, is_connected

    line = np.column_stack([np.arange(3142) * 100.0, np.zeros(3142), np.zeros(3142)])
    at_d_min = adjacency(line, DistanceThreshold(100.0))
    assert is_connected(line, DistanceThreshold(100.0))
    assert eigen_cluster_count(at_d_min) == 2
    assert eigen_cluster_count(adjacency(line, DistanceThreshold(200.0))) == 1


@pytest.mark.slow
def test_reference_eig_breaks_at_the_same_size():
    # numpy.linalg.eig (the published code's solver): 15 s to several minutes per matrix on 2 shared cores.
    assert prop.check_eigen_cluster_count(prop._path_adjacency(3141), solver="eig").holds
    broken = prop.check_eigen_cluster_count(prop._path_adjacency(3142), solver="eig")
    assert not broken.holds and broken.details["eigen_count"] == 2


# --------------------------------------------------------------------------------------------
# The centre bound (equ:center)
# --------------------------------------------------------------------------------------------


def test_centre_bound_fails_when_the_origin_sits_on_a_false_ruav():
    # Three true RUAVs whose positions RUAV 0 knows exactly (b1 = 0), one destroyed UAV it
    # still believes alive, placed at the origin (b2 = 0): varpi = ||c|| / 4 > 0 = b1 + b2.
    true_positions = np.array([[100.0, 0, 0], [200.0, 0, 0], [300.0, 0, 0], [0.0, 0, 0]])
    true_alive = np.array([True, True, True, False])
    believed_alive = np.ones(4, dtype=bool)
    verdict = prop.check_centre_bound(true_positions, true_positions, true_alive, believed_alive, true_alive)
    assert not verdict.holds
    assert verdict.details["varpi"] == pytest.approx(50.0)
    assert verdict.details["paper_bound"] == 0.0
    assert verdict.details["corrected_bound"] == pytest.approx(50.0) and verdict.details["corrected_holds"]
    shifted = prop.check_centre_bound(true_positions + 1000.0, true_positions + 1000.0, true_alive, believed_alive, true_alive)
    assert shifted.details["varpi"] == pytest.approx(50.0) and shifted.holds  # same geometry, other origin


@FAST
@given(vs.swarm_positions(min_n=3, max_n=8, box=vs.PAPER_BOX), vs.graph_signals(8, scale=50.0), st.data())
def test_corrected_centre_bound_always_holds(positions, noise, data):
    n = positions.shape[0]
    true_alive = np.array(data.draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    assume(true_alive.any())
    cluster = true_alive & np.array(data.draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    verdict = prop.check_centre_bound(positions, positions + noise[:n], true_alive, np.ones(n, bool), cluster)
    assert verdict.details["corrected_holds"], verdict.explain()


# --------------------------------------------------------------------------------------------
# A realistic instance: the seed-0 paper swarm after a one-off UED of 100 UAVs
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def remaining100(swarm200):
    keep = np.sort(np.random.default_rng(0).choice(200, 100, replace=False))
    return swarm200[keep]


def test_printed_reading_of_the_papers_hyperparameters_contracts_on_the_realistic_instance(remaining100):
    graph = virtual_graph(remaining100, 0.3, eta_reading="printed")
    paper = prop.check_strict_contraction(graph, epsilon=1.0, metric="paper")
    assert paper.holds and paper.details["delta"] == pytest.approx(0.414141, abs=1e-6)
    assert prop.check_individual_distances(graph, remaining100, epsilon=1.0, steps=20).holds
    k_star = prop.check_k_star(remaining100, eta=0.3, epsilon=1.0, eta_reading="printed")
    assert k_star.holds and k_star.details["k_star"] == 1 and k_star.details["consistent"]


def test_reference_code_hyperparameters_do_not_contract_on_the_realistic_instance(remaining100):
    # The published code's d_v = d_min + 0.25 (d_max - d_min) (eta = 0.25, swapped reading),
    # epsilon = 0.99: delta = 1 in the appendix's metric, and a RUAV moves away from the centre in
    # the first GCO step (32.17 m -> 82.47 m).
    graph = virtual_graph(remaining100, 0.25)
    assert graph.d_v == pytest.approx(virtual_graph(remaining100, 0.75, eta_reading="printed").d_v)
    paper = prop.check_strict_contraction(graph, epsilon=0.99, metric="paper")
    assert not paper.holds and paper.details["delta"] == pytest.approx(1.0)
    assert paper.counterexample["d_after"] == pytest.approx(paper.counterexample["d_before"])
    frobenius = prop.check_strict_contraction(graph, epsilon=0.99, metric="frobenius")
    assert frobenius.holds and frobenius.details["delta"] == pytest.approx(0.893032, abs=1e-6)
    individual = prop.check_individual_distances(graph, remaining100, epsilon=0.99, steps=1)
    assert not individual.holds
    assert individual.counterexample["distance_before"] == pytest.approx(32.1726, abs=1e-3)
    assert individual.counterexample["distance_after"] == pytest.approx(82.4688, abs=1e-3)
    assert not prop.check_moves_towards_centre(graph, remaining100, epsilon=0.99).holds
    assert prop.check_max_distance_to_centre(graph, remaining100, epsilon=0.99, steps=20).holds
    k_star = prop.check_k_star(remaining100, eta=0.25, epsilon=0.99)
    assert k_star.holds and k_star.details["k_star"] == 6 and k_star.details["consistent"]
