import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import cdist

from solvers.bounds import best_lower_bound
from solvers.result import Status, relative_gap
from solvers.tree_socp import (
    DEFAULT_TIME_BUDGET_S,
    check_edges,
    closest_crossing_pairs,
    improved_tree_socp,
    mst_socp,
    shrunk_range,
    solve_tree_socp,
)
from usnet_opt.errors import InvalidParameterError, InvalidPositionsError, SolverUnavailableError, TooFewUAVsError
from usnet_opt.graph import is_connected, pairwise_distances
from usnet_opt.swarm import generate_connected_swarm

from tests.solvers.conftest import ANSWER_TOLERANCE, KNOWN_ANSWERS, ticking_clock
from validation import strategies as vs


def test_known_answers(known_answer):
    name, positions, optimum = known_answer
    for solve in (mst_socp, improved_tree_socp):
        result = solve(positions)
        assert result.connected and is_connected(result.targets)
        assert result.J_s_m == pytest.approx(optimum, abs=ANSWER_TOLERANCE), name
        assert result.status is Status.OPTIMAL  # the certified bound closes the gap on these
        assert result.lower_bound_m <= result.J_s_m + 1e-9


def test_shrunk_range_margin_makes_tight_links_pass_the_exact_check():
    result = mst_socp(KNOWN_ANSWERS["two-points"][0])
    distance = pairwise_distances(result.targets)[0, 1]
    assert distance <= 120.0
    assert distance == pytest.approx(shrunk_range(120.0), abs=1e-5)


def test_fixed_tree_on_the_wrong_topology_is_worse():
    positions = KNOWN_ANSWERS["three-collinear"][0]
    path = solve_tree_socp(positions, np.array([[0, 1], [1, 2]]))
    star_at_end = solve_tree_socp(positions, np.array([[0, 1], [0, 2]]))
    assert path.J_s_m == pytest.approx(80.0, abs=ANSWER_TOLERANCE)
    # Linking a-c needs 400 - 2t <= 120 -> t >= 140.
    assert star_at_end.J_s_m == pytest.approx(140.0, abs=ANSWER_TOLERANCE)
    assert star_at_end.status is Status.FEASIBLE and star_at_end.gap > 0.5


def test_improvement_heuristic_never_worse_and_respects_bound():
    swarm = generate_connected_swarm(200, seed=2)
    keep = np.sort(np.random.default_rng(2).choice(200, 50, replace=False))
    positions = swarm[keep]
    base = mst_socp(positions)
    better = improved_tree_socp(positions, max_rounds=3)
    bound = best_lower_bound(positions)[0]
    assert better.connected and base.connected
    assert bound <= better.J_s_m <= base.J_s_m + 1e-9
    assert better.details.mst_J_s_m == pytest.approx(base.J_s_m)
    assert better.details.extra_socp_solves >= 1


@settings(max_examples=60)
@given(vs.swarm_positions(min_n=2, max_n=30), st.integers(1, 5), st.randoms(use_true_random=False))
def test_closest_crossing_pairs_are_the_brute_force_closest(positions, count, random):
    order = list(range(positions.shape[0]))
    random.shuffle(order)
    cut = random.randint(1, len(order) - 1)
    left, right = np.array(sorted(order[:cut])), np.array(sorted(order[cut:]))
    pairs = closest_crossing_pairs(positions, left, right, count)
    gaps = cdist(positions[left], positions[right])
    expected = np.sort(gaps, axis=None)[: min(count, gaps.size)]
    found = np.sort([np.linalg.norm(positions[a] - positions[b]) for a, b in pairs])
    assert len(pairs) == len(set(pairs)) == expected.size
    assert all(a < b and ((a in left) != (b in left)) for a, b in pairs)
    assert found == pytest.approx(expected, abs=1e-9)


def test_the_heuristic_keeps_to_its_time_budget_and_reports_the_gap():
    swarm = generate_connected_swarm(200, seed=7)
    keep = np.sort(np.random.default_rng(7).choice(200, 60, replace=False))
    positions = swarm[keep]
    unlimited = improved_tree_socp(positions, max_rounds=2, time_limit=None)
    assert unlimited.details.stopped_by in {"optimal", "no improvement", "max_rounds"}
    assert unlimited.details.time_limit_s is None
    # On a clock that ticks once per reading (one before each candidate tree), a limit of 3
    # ticks leaves time for 3 tree SOCPs on any machine.
    limited = improved_tree_socp(positions, max_rounds=50, time_limit=3, clock=ticking_clock())
    assert limited.details.stopped_by == "time_limit" and limited.details.extra_socp_solves == 3
    assert limited.details.time_limit_s == 3
    assert limited.connected and limited.gap == pytest.approx(relative_gap(limited.J_s_m, limited.lower_bound_m))
    assert limited.gap > 0.01  # this remnant's bound is not reached, and the result says so
    assert DEFAULT_TIME_BUDGET_S == 10.0


def test_bad_inputs():
    with pytest.raises(TooFewUAVsError):
        mst_socp(np.zeros((1, 3)))
    with pytest.raises(InvalidPositionsError):
        mst_socp(np.array([[0, 0, 0], [np.nan, 1, 2]]))
    with pytest.raises(InvalidParameterError):
        improved_tree_socp(KNOWN_ANSWERS["two-points"][0], time_limit=0)
    with pytest.raises(InvalidParameterError):
        check_edges(np.array([[0, 1]]), 3, "test")  # does not reach UAV 2
    with pytest.raises(InvalidParameterError):
        check_edges(np.array([[0, 5]]), 3, "test")
    with pytest.raises(SolverUnavailableError):
        solve_tree_socp(KNOWN_ANSWERS["two-points"][0], np.array([[0, 1]]), solver="NO_SUCH_SOLVER")
