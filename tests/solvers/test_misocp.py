import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings

from solvers.bounds import best_lower_bound
from solvers.misocp import build_misocp, candidate_pairs, solve_misocp
from solvers.result import Status
from solvers.tree_socp import improved_tree_socp, solve_tree_socp
from usnet_opt.errors import InvalidParameterError, InvalidPositionsError, SolverUnavailableError, TooFewUAVsError
from usnet_opt.graph import is_connected
from usnet_opt.swarm import generate_connected_swarm

from tests.solvers.conftest import ANSWER_TOLERANCE, KNOWN_ANSWERS, PROOF_TIME_LIMIT, benchmark_instance
from tests.solvers.strategies import small_swarms

pytestmark = pytest.mark.solver


def test_known_answers_through_scip(known_answer):
    name, positions, optimum = known_answer
    result = solve_misocp(positions, tree_search=0, time_limit=PROOF_TIME_LIMIT, shortcut=False)
    assert result.J_s_m == pytest.approx(optimum, abs=ANSWER_TOLERANCE), name
    assert result.status is Status.OPTIMAL
    assert result.connected and is_connected(result.targets)
    assert result.lower_bound_m <= result.J_s_m + 1e-9
    if optimum > 0:
        # With bound raising the last round may be an infeasibility proof of t <= tau.
        assert result.solver == "SCIP" and result.details.scip_status in ("optimal", "gaplimit", "infeasible")
        assert "SCIP Status" in result.log


def _brute_force_optimum(positions):
    """Exact P1 optimum for tiny n: the best tree SOCP over every spanning tree of K_n."""
    n = len(positions)
    best = np.inf
    for tree in nx.SpanningTreeIterator(nx.complete_graph(n)):
        edges = np.array(sorted(tuple(sorted(e)) for e in tree.edges()))
        best = min(best, solve_tree_socp(positions, edges, lower_bound=0.0).J_s_m)
    return best


@settings(max_examples=15)
@given(small_swarms(min_size=2, max_size=4))
def test_misocp_matches_enumeration_of_all_trees(positions):
    result = solve_misocp(positions, tree_search=0, time_limit=PROOF_TIME_LIMIT, shortcut=False)
    assert result.status is Status.OPTIMAL
    assert result.J_s_m == pytest.approx(_brute_force_optimum(positions), rel=2e-4, abs=ANSWER_TOLERANCE)


@settings(max_examples=20)
@given(small_swarms(min_size=2, max_size=5))
def test_bound_below_misocp_below_heuristic_and_pruning_changes_nothing(positions):
    bound, _ = best_lower_bound(positions)
    heuristic = improved_tree_socp(positions)
    pruned = solve_misocp(positions, tree_search=0, time_limit=PROOF_TIME_LIMIT, shortcut=False, prune=True)
    full = solve_misocp(positions, tree_search=0, time_limit=PROOF_TIME_LIMIT, shortcut=False, prune=False)
    for result in (heuristic, pruned, full):
        assert result.connected and is_connected(result.targets)
    assert pruned.status is Status.OPTIMAL and full.status is Status.OPTIMAL
    assert bound <= pruned.J_s_m + 1e-6
    assert pruned.lower_bound_m <= pruned.J_s_m + 1e-6
    assert pruned.J_s_m <= heuristic.J_s_m + 1e-6
    assert pruned.J_s_m == pytest.approx(full.J_s_m, rel=2e-4, abs=ANSWER_TOLERANCE)


@pytest.mark.parametrize(
    "options",
    [
        {"connectivity": "multi-flow"},
        {"connectivity": "single-flow"},
        {"connectivity": "cuts"},
        {"connectivity": "cuts", "cuts": ()},
        {"connectivity": "cuts", "cuts": ("two-hop",), "warm_start": False, "use_bounds": False},
        {"connectivity": "single-flow", "cuts": ("two-hop",)},
        {"cuts": ("two-hop", "coupled-cones")},
        {"warm_start": False, "use_bounds": False},
        {"bisection": False},
    ],
)
@pytest.mark.parametrize("name", ["three-collinear", "uneven-collinear", "two-points-3d", "two-points"])
def test_formulation_variants_keep_the_known_optimum(name, options):
    positions, optimum = KNOWN_ANSWERS[name]
    result = solve_misocp(positions, tree_search=0, time_limit=PROOF_TIME_LIMIT, shortcut=False, **options)
    assert result.status is Status.OPTIMAL
    assert result.J_s_m == pytest.approx(optimum, abs=ANSWER_TOLERANCE)


@settings(max_examples=10)
@given(small_swarms(min_size=3, max_size=4))
def test_optional_cuts_do_not_cut_off_the_optimum(positions):
    plain = solve_misocp(positions, tree_search=0, time_limit=PROOF_TIME_LIMIT, shortcut=False)
    cut = solve_misocp(positions, tree_search=0, time_limit=PROOF_TIME_LIMIT, shortcut=False, cuts=("two-hop", "coupled-cones"), connectivity="multi-flow")
    assert plain.status is Status.OPTIMAL and cut.status is Status.OPTIMAL
    assert cut.J_s_m == pytest.approx(plain.J_s_m, rel=2e-4, abs=ANSWER_TOLERANCE)


def test_pruning_and_big_m_use_the_upper_bound():
    positions = np.array([[0, 0, 0], [200.0, 0, 0], [400.0, 0, 0], [2000.0, 0, 0]])
    pairs, distances = candidate_pairs(positions, link_range=120.0, upper_bound=50.0)
    assert np.all(distances <= 120 + 2 * 50 + 1e-6)
    assert pairs.tolist() == [[0, 1], [1, 2]]
    # U = 80: the end pair (400 m > 120 + 160) can never link; U = 150 keeps it.
    problem, data = build_misocp(positions[:3], link_range=120.0, upper_bound=80.0, lower_bound=80.0)
    assert data["pairs"].tolist() == [[0, 1], [1, 2]]
    assert problem.is_mixed_integer()
    _, data = build_misocp(positions[:3], link_range=120.0, upper_bound=150.0)
    assert data["pairs"].tolist() == [[0, 1], [0, 2], [1, 2]]
    _, data = build_misocp(positions[:3], link_range=120.0, upper_bound=80.0, prune=False)
    assert len(data["pairs"]) == 3


def test_time_limit_is_reported_with_incumbent_and_gap_never_as_optimal():
    swarm = generate_connected_swarm(200, seed=0)
    positions = swarm[np.sort(np.random.default_rng(0).choice(200, 20, replace=False))]
    result = solve_misocp(positions, tree_search=0, time_limit=2.0, shortcut=False)
    assert result.status is Status.TIME_LIMIT
    assert result.targets is not None and result.connected
    assert result.gap > 1e-4
    assert result.lower_bound_m <= result.J_s_m
    assert result.details.scip_status == "timelimit"


def test_bad_inputs(monkeypatch):
    two = KNOWN_ANSWERS["two-points"][0]
    with pytest.raises(TooFewUAVsError):
        solve_misocp(np.zeros((1, 3)))
    with pytest.raises(InvalidPositionsError):
        solve_misocp(np.array([[0, 0, 0], [np.inf, 0, 0]]))
    with pytest.raises(InvalidParameterError):
        solve_misocp(two, time_limit=0)
    with pytest.raises(InvalidParameterError):
        solve_misocp(two, gap_limit=2)
    with pytest.raises(InvalidParameterError):
        build_misocp(two, link_range=120, upper_bound=40, connectivity="magic")
    with pytest.raises(InvalidParameterError):
        solve_misocp(two, cuts=("magic",))
    monkeypatch.setitem(__import__("sys").modules, "pyscipopt", None)
    with pytest.raises(SolverUnavailableError):
        solve_misocp(two)


@pytest.mark.parametrize("connectivity", ["cuts", "single-flow", "multi-flow"])
@pytest.mark.parametrize("distance", [150.0, 200.0, 333.0])
def test_two_points_optimum_is_half_the_excess_in_every_formulation(connectivity, distance):
    positions = np.array([[0.0, 0.0, 0.0], [distance, 0.0, 0.0]])
    result = solve_misocp(positions, tree_search=0, time_limit=PROOF_TIME_LIMIT, shortcut=False, connectivity=connectivity)
    assert result.status is Status.OPTIMAL
    assert result.J_s_m == pytest.approx((distance - 120.0) / 2, abs=ANSWER_TOLERANCE)
    assert result.lower_bound_m <= result.J_s_m + 1e-9


@pytest.mark.parametrize("connectivity", ["cuts", "single-flow"])
def test_connected_swarm_needs_no_move(connectivity):
    positions, _ = KNOWN_ANSWERS["connected"]
    result = solve_misocp(positions, tree_search=0, time_limit=PROOF_TIME_LIMIT, connectivity=connectivity)
    assert result.status is Status.OPTIMAL and result.J_s_m == pytest.approx(0.0, abs=1e-9)


def test_cut_formulation_has_no_flow_and_rejects_unknown_formulations():
    positions, _ = KNOWN_ANSWERS["three-collinear"]
    _, data = build_misocp(positions, link_range=120.0, upper_bound=150.0, connectivity="cuts")
    assert data["f"] is None and data["connectivity"] == "cuts"
    assert len(data["pairs"]) == 3


def test_cut_handler_forces_a_spanning_tree_when_the_cheap_choice_is_disconnected():
    # Two tight clusters far apart plus a relay: without the connectivity constraints the model
    # would link each cluster internally (t = 0); the cuts force links to the relay.
    positions = np.array([[0.0, 0, 0], [10.0, 0, 0], [200.0, 0, 0], [400.0, 0, 0], [410.0, 0, 0]])
    for connectivity in ("cuts", "single-flow"):
        result = solve_misocp(positions, tree_search=0, time_limit=PROOF_TIME_LIMIT, shortcut=False, bisection=False, connectivity=connectivity)
        assert result.status is Status.OPTIMAL and is_connected(result.targets)
        # Exact on a line (solvers.bounds.line_optimum): (400 - 10 - 2 R) / 2 = 75.
        assert result.J_s_m == pytest.approx(75.0, abs=ANSWER_TOLERANCE)
        assert result.details.options["connectivity"] == connectivity


@settings(max_examples=15)
@given(small_swarms(min_size=2, max_size=4))
def test_cut_formulation_matches_enumeration_of_all_trees(positions):
    result = solve_misocp(positions, tree_search=0, time_limit=PROOF_TIME_LIMIT, shortcut=False, connectivity="cuts", cuts=("two-hop",))
    assert result.status is Status.OPTIMAL
    assert result.lower_bound_m <= result.J_s_m + 1e-6
    assert result.J_s_m == pytest.approx(_brute_force_optimum(positions), rel=2e-4, abs=ANSWER_TOLERANCE)


def test_time_limited_cut_formulation_is_never_called_optimal():
    swarm = generate_connected_swarm(200, seed=0)
    positions = swarm[np.sort(np.random.default_rng(0).choice(200, 20, replace=False))]
    result = solve_misocp(positions, tree_search=0, time_limit=2.0, shortcut=False, connectivity="cuts", cuts=("two-hop",))
    assert result.status is Status.TIME_LIMIT
    assert result.connected and result.gap > 1e-4
    assert result.lower_bound_m <= result.J_s_m


def test_forest_propagator_changes_no_optimum():
    positions = benchmark_instance(7, seed=2)
    with_propagator = solve_misocp(positions, tree_search=0, time_limit=PROOF_TIME_LIMIT, shortcut=False, propagate=True)
    without = solve_misocp(positions, tree_search=0, time_limit=PROOF_TIME_LIMIT, shortcut=False, propagate=False)
    assert with_propagator.status is Status.OPTIMAL and without.status is Status.OPTIMAL
    assert with_propagator.J_s_m == pytest.approx(without.J_s_m, rel=2e-4)
    assert with_propagator.details.options["propagate"] and not without.details.options["propagate"]



def test_side_by_side_solve_agrees_with_one_process():
    positions = benchmark_instance(10, seed=0)
    parallel = solve_misocp(positions, time_limit=PROOF_TIME_LIMIT, workers=2)
    sequential = solve_misocp(positions, time_limit=PROOF_TIME_LIMIT, workers=1)
    assert parallel.details.processes == 2 and sequential.details.processes == 1
    assert parallel.status is Status.OPTIMAL and sequential.status is Status.OPTIMAL
    assert parallel.J_s_m == pytest.approx(sequential.J_s_m, rel=2e-4)


def test_side_by_side_solve_stopped_by_time_is_not_called_optimal():
    # Seed 14 at n = 20 needs about half a minute even side by side.
    positions = benchmark_instance(20, seed=14)
    result = solve_misocp(positions, time_limit=4.0, workers=2)
    assert result.status is Status.TIME_LIMIT and result.gap > 1e-4
    assert result.lower_bound_m <= result.J_s_m and result.connected


def test_unknown_scip_parameter_is_a_clear_error_in_both_modes():
    positions = benchmark_instance(10, seed=0)
    for workers in (1, 2):
        with pytest.raises(InvalidParameterError, match="scip_params"):
            solve_misocp(positions, time_limit=5, workers=workers, scip_params={"no/such/parameter": 1})
    with pytest.raises(InvalidParameterError, match="workers"):
        solve_misocp(positions, workers=3)
