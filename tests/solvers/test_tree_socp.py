import numpy as np
import pytest

from solvers.bounds import best_lower_bound
from solvers.result import Status
from solvers.tree_socp import check_edges, improved_tree_socp, mst_socp, shrunk_range, solve_tree_socp
from usnet_opt.errors import InvalidParameterError, InvalidPositionsError, SolverUnavailableError, TooFewUAVsError
from usnet_opt.graph import is_connected, pairwise_distances
from usnet_opt.swarm import generate_connected_swarm

from tests.solvers.conftest import ANSWER_TOLERANCE, KNOWN_ANSWERS


def test_known_answers(known_answer):
    name, positions, optimum = known_answer
    for solve in (mst_socp, improved_tree_socp):
        result = solve(positions)
        assert result.connected and is_connected(result.positions)
        assert result.objective == pytest.approx(optimum, abs=ANSWER_TOLERANCE), name
        assert result.status is Status.OPTIMAL  # the certified bound closes the gap on these
        assert result.lower_bound <= result.objective + 1e-9


def test_shrunk_range_margin_makes_tight_links_pass_the_exact_check():
    result = mst_socp(KNOWN_ANSWERS["two-points"][0])
    distance = pairwise_distances(result.positions)[0, 1]
    assert distance <= 120.0
    assert distance == pytest.approx(shrunk_range(120.0), abs=1e-5)


def test_fixed_tree_on_the_wrong_topology_is_worse():
    positions = KNOWN_ANSWERS["three-collinear"][0]
    path = solve_tree_socp(positions, np.array([[0, 1], [1, 2]]))
    star_at_end = solve_tree_socp(positions, np.array([[0, 1], [0, 2]]))
    assert path.objective == pytest.approx(80.0, abs=ANSWER_TOLERANCE)
    # Linking a-c needs 400 - 2t <= 120 -> t >= 140.
    assert star_at_end.objective == pytest.approx(140.0, abs=ANSWER_TOLERANCE)
    assert star_at_end.status is Status.FEASIBLE and star_at_end.gap > 0.5


def test_improvement_heuristic_never_worse_and_respects_bound():
    swarm = generate_connected_swarm(200, seed=2)
    keep = np.sort(np.random.default_rng(2).choice(200, 50, replace=False))
    positions = swarm[keep]
    base = mst_socp(positions)
    better = improved_tree_socp(positions, max_rounds=3)
    bound = best_lower_bound(positions)[0]
    assert better.connected and base.connected
    assert bound <= better.objective <= base.objective + 1e-9
    assert better.info["mst_objective"] == pytest.approx(base.objective)
    assert better.info["extra_socp_solves"] >= 1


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
