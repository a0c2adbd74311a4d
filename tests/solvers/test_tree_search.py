import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from solvers.bounds import best_lower_bound
from solvers.misocp import solve_misocp
from solvers.result import Status
from solvers.tree_search import ForestOracle, tree_branch_and_bound
from solvers.tree_socp import mst_socp, solve_tree_socp
from usnet_opt.errors import InvalidParameterError, InvalidPositionsError, TooFewUAVsError
from usnet_opt.graph import is_connected

from tests.solvers.conftest import ANSWER_TOLERANCE, PROOF_TIME_LIMIT, benchmark_instance, enumerated_sizes, ticking_clock
from tests.solvers.strategies import small_swarms


def _search(positions, **options):
    bound, _ = best_lower_bound(positions)
    start = mst_socp(positions, lower_bound=bound)
    return tree_branch_and_bound(
        positions,
        link_range=120.0,
        upper_objective=start.J_s_m,
        upper_positions=start.targets,
        lower_bound=bound,
        **options,
    )


def _every_tree_optimum(positions):
    """Exact P1 optimum for tiny n: the best tree SOCP over every spanning tree of K_n."""
    best = np.inf
    for tree in nx.SpanningTreeIterator(nx.complete_graph(len(positions))):
        edges = np.array(sorted(tuple(sorted(e)) for e in tree.edges()))
        best = min(best, solve_tree_socp(positions, edges, lower_bound=0.0).J_s_m)
    return best



def test_known_answers(known_answer):
    name, positions, optimum = known_answer
    outcome = _search(positions)
    assert outcome.complete, name
    assert outcome.objective == pytest.approx(optimum, abs=ANSWER_TOLERANCE), name
    assert outcome.lower_bound <= outcome.objective + 1e-9
    assert is_connected(outcome.positions)


def _check_against_enumeration(positions, star_solves):
    outcome = _search(positions, star_solves=star_solves)
    optimum = _every_tree_optimum(positions)
    # The gap closed, or every tree was searched (with a tiny J_s the shrunk range's cost,
    # 1.2e-4 m per link, can exceed the relative gap).
    assert outcome.complete or outcome.stopped_by == "exhausted"
    assert is_connected(outcome.positions)
    assert outcome.objective == pytest.approx(optimum, rel=2e-4, abs=ANSWER_TOLERANCE)
    # The bound is certified: never above the true optimum (up to the shrunk range's cost).
    assert outcome.lower_bound <= optimum + ANSWER_TOLERANCE


def _check_root_star_bound(positions):
    # One node: the root's bound with the stars of 3 components, against every tree's optimum.
    outcome = _search(positions, star_solves=50, node_limit=1)
    assert outcome.lower_bound <= _every_tree_optimum(positions) + ANSWER_TOLERANCE


@settings(max_examples=25)
@given(data=st.data())
@pytest.mark.parametrize("sizes", enumerated_sizes(2))
@pytest.mark.parametrize("star_solves", [0, 8])
def test_search_matches_enumeration_of_all_trees(star_solves, sizes, data):
    _check_against_enumeration(data.draw(small_swarms(min_size=sizes[0], max_size=sizes[1])), star_solves)


@settings(max_examples=30)
@given(data=st.data())
@pytest.mark.parametrize("sizes", enumerated_sizes(3))
def test_star_bound_of_the_root_never_exceeds_the_optimum(sizes, data):
    _check_root_star_bound(data.draw(small_swarms(min_size=sizes[0], max_size=sizes[1])))


def test_a_tree_forced_whole_at_the_root_ends_the_search():
    # Two UAVs 120.03 m apart: their link is a bridge, forced at the root, so the root holds one
    # tree. Its bound (range R, 0.01666 m) is 0.4% below its plan (range R', 0.01672 m), more
    # than the gap: the search must end there (it raised ValueError branching on no cut).
    positions = np.array([[0.0, 0, 0], [0, 118, 22]])
    optimum = (np.linalg.norm(positions[1] - positions[0]) - 120.0) / 2
    outcome = _search(positions)
    assert (outcome.stopped_by, outcome.nodes) == ("exhausted", 1)
    assert outcome.objective == pytest.approx(optimum, abs=ANSWER_TOLERANCE) and is_connected(outcome.positions)
    assert outcome.lower_bound <= optimum
    # The solve that called it ran on (SCIP's bound holds up to the shrunk range, as everywhere).
    result = solve_misocp(positions, time_limit=PROOF_TIME_LIMIT, workers=1)
    assert result.connected and result.J_s_m == pytest.approx(optimum, abs=ANSWER_TOLERANCE)
    assert result.lower_bound_m <= optimum + ANSWER_TOLERANCE


def test_a_shared_oracle_gives_the_same_answer_and_keeps_its_solves():
    positions = benchmark_instance(8, seed=3)
    oracle = ForestOracle(positions, 120.0)
    first = _search(positions, oracle=oracle)
    solves = oracle.solves
    again = _search(positions, oracle=oracle)
    fresh = _search(positions)
    assert first.complete and again.complete and fresh.complete
    assert again.objective == pytest.approx(fresh.objective, rel=1e-9)
    # The second search reads the first one's bounds from the cache (only plans are re-solved).
    assert oracle.solves - solves < fresh.oracle_solves


def test_the_time_limit_and_the_trace_are_read_on_the_clock():
    positions = benchmark_instance(15, seed=0)
    # A reading per node, and one per point of the trace: 12 ticks are 8 nodes here (from the
    # relay bound's 119.7 m, the a-priori bound since issue 29, the bound does not rise in them).
    outcome = _search(positions, time_limit=12, clock=ticking_clock())
    assert outcome.stopped_by == "time_limit" and not outcome.complete
    assert outcome.nodes == 8 and outcome.wall_time_s == 13.0  # the last readings: the stop and the end
    assert all(0 <= elapsed <= outcome.wall_time_s for elapsed, _, _ in outcome.trace)


def test_stopped_search_keeps_a_valid_bound_and_says_it_is_incomplete():
    positions = benchmark_instance(20, seed=1)
    full = _search(positions)
    assert full.complete and full.stopped_by in ("gap", "exhausted")
    stopped = _search(positions, node_limit=2)
    assert not stopped.complete and stopped.stopped_by == "node_limit"
    assert stopped.lower_bound <= full.objective + 1e-6
    assert stopped.objective >= full.objective - 1e-6
    assert is_connected(stopped.positions)


def test_a_higher_bound_proven_elsewhere_makes_the_search_stall_sooner():
    # n = 15 seed 0, on a clock that ticks once per reading (about twice per node with a stall
    # time): the search closes the gap in 75 nodes of steady progress of its bound, which never
    # pauses for 50 ticks; counting only better plans, it stalls after 23 nodes.
    positions = benchmark_instance(15, seed=0)
    alone = _search(positions, stall_time=50, time_limit=1e6, outside_bound=lambda: 0.0, clock=ticking_clock())
    assert alone.stopped_by == "gap"
    beside = _search(positions, stall_time=50, time_limit=1e6, outside_bound=lambda: 1e6, clock=ticking_clock())
    assert beside.stopped_by == "stall" and beside.nodes < alone.nodes
    # Its bound stays its own, and valid.
    assert beside.lower_bound <= alone.objective + 1e-6


def test_oracle_single_link_is_half_the_excess_and_grows_with_links():
    positions = np.array([[0.0, 0, 0], [200.0, 0, 0], [400.0, 0, 0]])
    oracle = ForestOracle(positions, 120.0)
    one, _, _ = oracle.bound(((0, 1),))
    two, nodes, planned = oracle.bound(((0, 1), (1, 2)))
    assert one == pytest.approx(40.0, abs=1e-5) and two == pytest.approx(80.0, abs=1e-5)
    assert one <= 40.0 and two <= 80.0  # certified from below
    assert list(nodes) == [0, 1, 2] and planned.shape == (3, 3)
    objective, targets = oracle.plan([(0, 1), (1, 2)])
    assert objective >= two and is_connected(targets)


def test_misocp_uses_the_search_and_agrees_with_scip_alone():
    positions = benchmark_instance(8, seed=3)
    combined = solve_misocp(positions, time_limit=PROOF_TIME_LIMIT)
    alone = solve_misocp(positions, time_limit=PROOF_TIME_LIMIT, tree_search=0)
    assert combined.status is Status.OPTIMAL and alone.status is Status.OPTIMAL
    assert combined.J_s_m == pytest.approx(alone.J_s_m, rel=2e-4)
    assert combined.details.tree_search is not None and alone.details.tree_search is None
    assert alone.lower_bound_name == "scip-dual-bound"


@pytest.mark.slow
def test_misocp_proves_a_twenty_uav_instance_that_scip_alone_left_open():
    # Seed 1 of benchmarks/bench_solvers.py at n = 20: SCIP alone ended at gap 18% in 60 s.
    positions = benchmark_instance(20, seed=1)
    result = solve_misocp(positions, time_limit=PROOF_TIME_LIMIT)
    assert result.status is Status.OPTIMAL and result.gap <= 1e-4
    assert result.lower_bound_name in ("tree-search", "scip-dual-bound")
    assert result.connected


def test_bad_inputs():
    start = np.array([[0.0, 0, 0], [200.0, 0, 0]])
    options = {"link_range": 120.0, "upper_objective": 40.0, "upper_positions": start}
    with pytest.raises(TooFewUAVsError):
        tree_branch_and_bound(start[:1], **{**options, "upper_positions": start[:1]})
    with pytest.raises(InvalidPositionsError):
        tree_branch_and_bound(np.array([[0.0, 0, 0], [np.nan, 0, 0]]), **options)
    with pytest.raises(InvalidParameterError, match="time_limit"):
        tree_branch_and_bound(start, time_limit=0, **options)
    with pytest.raises(InvalidParameterError, match="upper_positions"):
        tree_branch_and_bound(start, **{**options, "upper_positions": np.zeros((3, 3))})
    with pytest.raises(InvalidParameterError, match="upper_objective"):
        tree_branch_and_bound(start, **{**options, "upper_objective": np.inf})
    with pytest.raises(InvalidParameterError, match="tree_search"):
        solve_misocp(start, tree_search=1.5)
    with pytest.raises(InvalidParameterError, match="oracle"):
        tree_branch_and_bound(start, oracle=ForestOracle(start + 1.0, 120.0), **options)
    with pytest.raises(InvalidParameterError, match="oracle"):
        tree_branch_and_bound(start, oracle=ForestOracle(start, 100.0), **options)


def test_a_single_link_in_closed_form_matches_its_socp():
    positions = np.array([[0.0, 0, 0], [150.0, 200.0, 30.0], [10.0, 20.0, 0.0]])
    oracle = ForestOracle(positions, 120.0)
    value, nodes, planned = oracle.bound(((0, 1),))
    _, lower, _, _ = oracle._solve(((0, 1),), 120.0)
    assert value == pytest.approx(lower, abs=1e-5) and value <= (np.linalg.norm(positions[1]) - 120.0) / 2
    assert np.linalg.norm(planned[0] - planned[1]) == pytest.approx(120.0)
    assert oracle.bound(((0, 2),))[0] == 0.0  # already linked: nobody moves


def test_anchored_uavs_hold_their_targets_and_the_rest_is_solved_around_them():
    positions = np.array([[0.0, 0, 0], [200.0, 0, 0], [400.0, 0, 0]])
    anchors = positions.copy()
    anchors[2] = [330.0, 0.0, 0.0]  # the third UAV held 70 m in
    fixed = np.array([False, False, True])
    oracle = ForestOracle(positions, 120.0, anchors=anchors, fixed=fixed)
    # Free: UAVs 0 and 1. UAV 1 must reach 210 m (within R of 330), UAV 0 then 90 m (within R of it).
    value, nodes, _ = oracle.bound(((0, 1), (1, 2)))
    assert nodes.tolist() == [0, 1] and value == pytest.approx(90.0, abs=1e-4)
    objective, targets = oracle.plan([(0, 1), (1, 2)])
    assert np.array_equal(targets[2], anchors[2]) and objective == pytest.approx(90.0, abs=1e-3)
    assert is_connected(targets)
    # Two held UAVs farther apart than 2 R around one free UAV: no plan links them.
    apart = ForestOracle(positions, 120.0, anchors=positions, fixed=np.array([True, False, True]))
    assert apart.bound(((0, 1), (1, 2)))[0] == np.inf
