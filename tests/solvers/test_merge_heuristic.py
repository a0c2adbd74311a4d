import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from solvers.bounds import best_lower_bound
from solvers.merge_heuristic import randomized_merges, ruin_and_recreate
from solvers.misocp.solve import starting_plan
from solvers.tree_search import ForestOracle
from usnet_opt.errors import InvalidParameterError
from usnet_opt.graph import is_connected

from usnet_opt.links import DEFAULT_LINK_MODEL

from tests.solvers.conftest import ANSWER_TOLERANCE, PROOF_TIME_LIMIT, benchmark_instance, enumerated_sizes
from tests.solvers.strategies import small_swarms
from tests.solvers.test_tree_search import _every_tree_optimum

LINE = np.array([[0.0, 0, 0], [200.0, 0, 0], [400.0, 0, 0]])


def test_three_in_a_line_meet_the_known_optimum():
    # Each gap of 200 m needs 80 m of motion shared by its two ends: J_s = 80 m.
    found = randomized_merges(ForestOracle(LINE, 120.0), upper=1000.0, seconds=PROOF_TIME_LIMIT, max_constructions=3)
    assert found.objective == pytest.approx(80.0, abs=ANSWER_TOLERANCE)
    assert is_connected(found.positions)
    assert np.linalg.norm(found.positions - LINE, axis=1).max() == pytest.approx(found.objective)
    assert sorted(found.tree) == [(0, 1), (1, 2)]


def _check_merged_plan(positions):
    found = randomized_merges(ForestOracle(positions, 120.0), upper=1e4, seconds=PROOF_TIME_LIMIT, max_constructions=5)
    optimum = _every_tree_optimum(positions)
    assert found.objective is not None  # every tree's plan is below 10 km in a 500 m box
    assert is_connected(found.positions)
    assert found.objective >= optimum - ANSWER_TOLERANCE
    assert np.linalg.norm(found.positions - positions, axis=1).max() == pytest.approx(found.objective, abs=1e-9)


@settings(max_examples=20, deadline=None)
@given(data=st.data())
@pytest.mark.parametrize("sizes", enumerated_sizes(2))
def test_plans_are_connected_and_never_below_the_optimum(sizes, data):
    _check_merged_plan(data.draw(small_swarms(min_size=sizes[0], max_size=sizes[1])))


def test_the_same_seed_gives_the_same_plans():
    positions = benchmark_instance(10, seed=0)
    runs = [randomized_merges(ForestOracle(positions, 120.0), upper=1e4, seconds=PROOF_TIME_LIMIT, seed=4,
                              max_constructions=6)
            for _ in range(2)]
    assert runs[0].objective == runs[1].objective
    assert runs[0].tree == runs[1].tree
    assert runs[0].improvements != [] and runs[0].constructions == 6


def test_a_cap_below_the_a_priori_bound_abandons_every_construction():
    positions = benchmark_instance(10, seed=0)
    bound, _ = best_lower_bound(positions)
    found = randomized_merges(ForestOracle(positions, 120.0), upper=0.99 * bound, seconds=PROOF_TIME_LIMIT,
                              max_constructions=4)
    assert found.objective is None and found.positions is None
    assert found.constructions == found.abandoned == 4


def test_improvements_are_reported_as_they_are_found_and_fall():
    positions = benchmark_instance(12, seed=1)
    seen = []
    found = randomized_merges(ForestOracle(positions, 120.0), upper=1e4, seconds=PROOF_TIME_LIMIT, max_constructions=8,
                              on_improvement=lambda objective, targets, tree: seen.append(objective))
    assert seen == [value for _, value in found.improvements]
    assert seen == sorted(seen, reverse=True) and seen[-1] == found.objective


def test_should_stop_ends_the_constructions():
    found = randomized_merges(ForestOracle(LINE, 120.0), upper=1000.0, seconds=PROOF_TIME_LIMIT, should_stop=lambda: True)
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


def _star_start(positions):
    """A poor plan to start the ruins from: the star around the last UAV, planned by the oracle."""
    oracle = ForestOracle(positions, 120.0)
    tree = [(i, len(positions) - 1) for i in range(len(positions) - 1)]
    objective, targets = oracle.plan(tree)
    return oracle, objective, targets, tree


def _check_ruined_plan(positions):
    oracle, objective, targets, tree = _star_start(positions)
    found = ruin_and_recreate(oracle, objective=objective, targets=targets, tree=tree, seconds=PROOF_TIME_LIMIT,
                              max_iterations=15)
    optimum = _every_tree_optimum(positions)
    if found.objective is None:
        # Nothing better than the star within 15 steps (random steps need not reach the optimum).
        assert found.positions is None and found.tree is None and found.improvements == []
        return
    assert found.objective < objective
    assert found.objective >= optimum - ANSWER_TOLERANCE
    assert is_connected(found.positions)
    assert np.linalg.norm(found.positions - positions, axis=1).max() == pytest.approx(found.objective, abs=1e-9)
    assert len(found.tree) == len(positions) - 1


@settings(max_examples=20, deadline=None)
@given(data=st.data())
@pytest.mark.parametrize("sizes", enumerated_sizes(3))
def test_ruined_plans_are_connected_better_and_never_below_the_optimum(sizes, data):
    _check_ruined_plan(data.draw(small_swarms(min_size=sizes[0], max_size=sizes[1])))


def test_ruins_reach_the_proven_optimum_from_a_star():
    # n = 10 seed 0 of the benchmark, from the star around its last UAV: 80 steps reach the
    # optimum 171.729 m (proven by solve_misocp, tests/solvers/misocp/test_solve.py).
    positions = benchmark_instance(10, seed=0)
    oracle, objective, targets, tree = _star_start(positions)
    found = ruin_and_recreate(oracle, objective=objective, targets=targets, tree=tree, seconds=PROOF_TIME_LIMIT,
                              max_iterations=80)
    assert found.objective == pytest.approx(171.729, abs=1e-3)
    assert is_connected(found.positions)
    seen = [value for _, value in found.improvements]
    assert seen == sorted(seen, reverse=True) and seen[-1] == found.objective


@pytest.mark.slow
def test_ruins_reach_the_proven_optimum_of_a_hard_benchmark_instance():
    # n = 30, seed 28 of benchmarks/bench_exact.py: the tree-SOCP plan is 137.305 m, and the
    # randomized merges find nothing better within 3 s; the MISOCP proved 121.360 m optimal.
    positions = benchmark_instance(30, seed=28)
    bound, _ = best_lower_bound(positions)
    start = starting_plan(positions, link_model=DEFAULT_LINK_MODEL, lower_bound=bound, time_limit=15.0)
    oracle = ForestOracle(positions, 120.0)
    found = ruin_and_recreate(oracle, objective=start.J_s_m, targets=start.targets,
                              tree=[tuple(edge) for edge in start.details.edges], seconds=PROOF_TIME_LIMIT,
                              max_iterations=80)
    assert found.objective == pytest.approx(121.360, abs=1e-3)
    assert is_connected(found.positions)
    seen = [value for _, value in found.improvements]
    assert seen == sorted(seen, reverse=True) and seen[-1] == found.objective


def test_the_same_seed_gives_the_same_ruins():
    positions = benchmark_instance(10, seed=0)
    runs = []
    for _ in range(2):
        oracle, objective, targets, tree = _star_start(positions)
        runs.append(ruin_and_recreate(oracle, objective=objective, targets=targets, tree=tree, seconds=PROOF_TIME_LIMIT,
                                      seed=3, max_iterations=10))
    assert runs[0].objective == runs[1].objective and runs[0].tree == runs[1].tree
    assert runs[0].improvements != [] and runs[0].constructions == 10


def test_ruins_stop_when_asked():
    oracle, objective, targets, tree = _star_start(LINE)
    found = ruin_and_recreate(oracle, objective=objective, targets=targets, tree=tree, seconds=PROOF_TIME_LIMIT,
                              should_stop=lambda: True)
    assert found.constructions == 0 and found.objective is None


@pytest.mark.parametrize(
    "name, value",
    [("objective", 0.0), ("objective", np.nan), ("seconds", -1.0), ("seed", -1), ("choices", 0), ("patience", 0.0),
     ("max_iterations", 0), ("targets", np.zeros((2, 3))), ("targets", np.full((3, 3), np.nan)),
     ("tree", [(0, 1), (0, 1)]), ("tree", [(0, 1)]), ("tree", [(0, 1), (1, 3)])],
)
def test_bad_ruin_parameters_are_named(name, value):
    oracle, objective, targets, tree = _star_start(LINE)
    options = {"objective": objective, "targets": targets, "tree": tree, "seconds": 1.0, name: value}
    with pytest.raises(InvalidParameterError, match=name):
        ruin_and_recreate(oracle, **options)


@settings(max_examples=15, deadline=None)
@given(small_swarms(min_size=3, max_size=5, box=(700.0, 700.0, 60.0)))
# A plateau move whose J_s was a rounding error above the best once left the reported J_s 3e-8 m
# below the returned plan's.
@example(np.array([[87.0, 636.0, 37.0], [380.0, 347.0, 45.0], [0.0, 0.0, 0.0], [155.0, 10.0, 0.0]]))
def test_local_ruins_only_lower_j_s_and_never_below_the_optimum(positions):
    oracle, objective, targets, tree = _star_start(positions)
    found = ruin_and_recreate(oracle, objective=objective, targets=targets, tree=tree, seconds=20.0, region=3,
                        max_iterations=12)
    if found.objective is None:
        assert found.positions is None and found.improvements == []
        return
    optimum = _every_tree_optimum(positions)
    assert optimum - ANSWER_TOLERANCE <= found.objective < objective
    assert is_connected(found.positions) and len(found.tree) == len(positions) - 1
    assert np.linalg.norm(found.positions - positions, axis=1).max() == pytest.approx(found.objective, abs=1e-9)
    seen = [value for _, value in found.improvements]
    assert seen == sorted(seen, reverse=True) and seen[-1] == found.objective


def test_local_ruins_mend_a_star_on_a_line():
    # The star around the end UAV of three in a line: the ruins of a region that holds all three
    # find the path, whose optimum is 80 m.
    positions = LINE[[1, 2, 0]]
    oracle = ForestOracle(positions, 120.0)
    tree = [(0, 2), (1, 2)]
    objective, targets = oracle.plan(tree)
    found = ruin_and_recreate(oracle, objective=objective, targets=targets, tree=tree, seconds=20.0, region=3,
                        max_iterations=30)
    assert objective > 100.0 and found.objective == pytest.approx(80.0, abs=ANSWER_TOLERANCE)
    assert sorted(found.tree) == [(0, 1), (0, 2)]


def test_the_same_seed_gives_the_same_local_ruins():
    positions = benchmark_instance(20, seed=1)
    runs = []
    for _ in range(2):
        oracle, objective, targets, tree = _star_start(positions)
        runs.append(ruin_and_recreate(oracle, objective=objective, targets=targets, tree=tree, seconds=60.0, seed=5,
                                region=8, max_iterations=10))
    assert runs[0].objective == runs[1].objective and runs[0].tree == runs[1].tree
    assert runs[0].constructions == 10


@pytest.mark.parametrize("name, value", [("region", 1), ("objective", -1.0), ("tree", [(0, 1)]),
                                         ("targets", np.zeros((2, 3)))])
def test_bad_local_ruin_parameters_are_named(name, value):
    oracle, objective, targets, tree = _star_start(LINE)
    options = {"objective": objective, "targets": targets, "tree": tree, "seconds": 1.0, name: value}
    with pytest.raises(InvalidParameterError, match=name):
        ruin_and_recreate(oracle, **options)
