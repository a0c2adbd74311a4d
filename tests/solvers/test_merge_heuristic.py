import numpy as np
import pytest
from hypothesis import given, settings

from solvers.bounds import best_lower_bound
from solvers.merge_heuristic import randomized_merges
from solvers.tree_search import ForestOracle
from usnet_opt.errors import InvalidParameterError
from usnet_opt.graph import is_connected

from tests.solvers.conftest import ANSWER_TOLERANCE, benchmark_instance
from tests.solvers.strategies import small_swarms
from tests.solvers.test_tree_search import _every_tree_optimum

LINE = np.array([[0.0, 0, 0], [200.0, 0, 0], [400.0, 0, 0]])


def test_three_in_a_line_meet_the_known_optimum():
    # Each gap of 200 m needs 80 m of motion shared by its two ends: J_s = 80 m.
    found = randomized_merges(ForestOracle(LINE, 120.0), upper=1000.0, seconds=5.0, max_constructions=3)
    assert found.objective == pytest.approx(80.0, abs=ANSWER_TOLERANCE)
    assert is_connected(found.positions)
    assert np.linalg.norm(found.positions - LINE, axis=1).max() == pytest.approx(found.objective)
    assert sorted(found.tree) == [(0, 1), (1, 2)]


@settings(max_examples=20, deadline=None)
@given(small_swarms(min_size=2, max_size=5))
def test_plans_are_connected_and_never_below_the_optimum(positions):
    found = randomized_merges(ForestOracle(positions, 120.0), upper=1e4, seconds=5.0, max_constructions=5)
    optimum = _every_tree_optimum(positions)
    assert found.objective is not None  # every tree's plan is below 10 km in a 500 m box
    assert is_connected(found.positions)
    assert found.objective >= optimum - ANSWER_TOLERANCE
    assert np.linalg.norm(found.positions - positions, axis=1).max() == pytest.approx(found.objective, abs=1e-9)


def test_the_same_seed_gives_the_same_plans():
    positions = benchmark_instance(20, seed=1)
    runs = [randomized_merges(ForestOracle(positions, 120.0), upper=1e4, seconds=60.0, seed=4, max_constructions=6)
            for _ in range(2)]
    assert runs[0].objective == runs[1].objective
    assert runs[0].tree == runs[1].tree
    assert runs[0].improvements != [] and runs[0].constructions == 6


def test_a_cap_below_the_a_priori_bound_abandons_every_construction():
    positions = benchmark_instance(20, seed=1)
    bound, _ = best_lower_bound(positions)
    found = randomized_merges(ForestOracle(positions, 120.0), upper=0.99 * bound, seconds=60.0, max_constructions=4)
    assert found.objective is None and found.positions is None
    assert found.constructions == found.abandoned == 4


def test_improvements_are_reported_as_they_are_found_and_fall():
    positions = benchmark_instance(20, seed=1)
    seen = []
    found = randomized_merges(ForestOracle(positions, 120.0), upper=1e4, seconds=60.0, max_constructions=8,
                              on_improvement=lambda objective, targets, tree: seen.append(objective))
    assert seen == [value for _, value in found.improvements]
    assert seen == sorted(seen, reverse=True) and seen[-1] == found.objective


def test_should_stop_ends_the_constructions():
    found = randomized_merges(ForestOracle(LINE, 120.0), upper=1000.0, seconds=60.0, should_stop=lambda: True)
    assert found.constructions == 0 and found.objective is None


@pytest.mark.parametrize(
    "name, value",
    [("upper", 0.0), ("upper", np.nan), ("seconds", -1.0), ("seed", -1), ("choices", 0), ("patience", 0.0),
     ("max_constructions", 0)],
)
def test_bad_parameters_are_named(name, value):
    options = {"upper": 100.0, "seconds": 1.0, name: value}
    with pytest.raises(InvalidParameterError, match=name):
        randomized_merges(ForestOracle(LINE, 120.0), **options)


def test_an_oracle_is_required():
    with pytest.raises(InvalidParameterError, match="oracle"):
        randomized_merges(LINE, upper=100.0, seconds=1.0)
