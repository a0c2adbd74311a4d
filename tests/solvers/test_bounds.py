import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from solvers.bounds import (best_lower_bound, line_optimum, lower_bounds, mst_bottleneck_bound, projection_bound,
                            star_bound, stars_admit)
from solvers.tree_search import ForestOracle
from usnet_opt.errors import InvalidParameterError, InvalidPositionsError, TooFewUAVsError
from usnet_opt.links import DistanceThreshold

from tests.solvers.conftest import ANSWER_TOLERANCE, KNOWN_ANSWERS
from tests.solvers.strategies import small_swarms


def test_mst_bound_two_points_is_exact():
    assert mst_bottleneck_bound(np.array([[0, 0, 0], [200.0, 0, 0]]), link_range=120) == pytest.approx(40.0)
    assert mst_bottleneck_bound(np.array([[0, 0, 0], [100.0, 0, 0]]), link_range=120) == 0.0


def test_mst_bound_uses_the_bottleneck_edge():
    # MST edges 100 and 300: the cut across the 300 m edge needs (300 - 120) / 2 = 90.
    positions = np.array([[0, 0, 0], [100.0, 0, 0], [100.0, 300.0, 0]])
    assert mst_bottleneck_bound(positions, link_range=120) == pytest.approx(90.0)


@pytest.mark.parametrize(
    "coordinates, expected",
    [([0, 200], 40), ([0, 200, 400], 80), ([0, 150, 400], 80), ([0, 100], 0), ([400, 0, 200], 80), ([0, 0, 500], 190)],
)
def test_line_optimum_closed_form(coordinates, expected):
    assert line_optimum(np.array(coordinates, dtype=float), link_range=120) == pytest.approx(expected)


@settings(max_examples=60)
@given(st.lists(st.floats(0, 1000), min_size=2, max_size=6), st.floats(10, 200))
def test_line_optimum_is_feasible_and_tight(values, radius):
    """At t = optimum the greedy left-to-right placement connects; slightly below it fails."""
    q = np.sort(np.array(values))
    t = line_optimum(q, link_range=radius)

    def feasible(t):
        reach = q[0] + t
        for value in q[1:]:
            if value - t > reach + radius + 1e-7:
                return False
            reach = max(reach, min(value + t, reach + radius))
        return True

    assert feasible(t + 1e-6)
    if t > 1e-3:
        assert not feasible(t - 1e-3)


def test_projection_bound_is_exact_on_collinear_swarms():
    positions, optimum = KNOWN_ANSWERS["three-collinear"]
    value, direction = projection_bound(positions, link_range=120)
    assert value == pytest.approx(optimum)
    assert abs(direction[0]) == pytest.approx(1.0, abs=1e-6)
    # Twice the cut bound here.
    assert mst_bottleneck_bound(positions, link_range=120) == pytest.approx(optimum / 2)


def test_best_bound_reports_its_source_and_zero_when_connected():
    value, name = best_lower_bound(KNOWN_ANSWERS["three-collinear"][0])
    assert name == "projection" and value == pytest.approx(80.0)
    value, name = best_lower_bound(KNOWN_ANSWERS["two-points"][0])
    assert value == pytest.approx(40.0) and name in ("mst-bottleneck", "projection")
    assert best_lower_bound(KNOWN_ANSWERS["connected"][0]) == (0.0, "connected")
    report = lower_bounds(KNOWN_ANSWERS["three-collinear"][0], link_model=DistanceThreshold(120))
    assert set(report.bounds) == {"mst-bottleneck", "projection", "relays", "stars"}
    assert report.value == max(report.bounds.values())


def test_bounds_never_exceed_a_known_optimum(known_answer):
    _, positions, optimum = known_answer
    assert best_lower_bound(positions)[0] <= optimum + 1e-9


def test_bad_inputs():
    with pytest.raises(TooFewUAVsError):
        best_lower_bound(np.zeros((1, 3)))
    with pytest.raises(InvalidPositionsError):
        best_lower_bound(np.array([[0, 0, 0], [np.nan, 0, 0]]))
    with pytest.raises(InvalidParameterError):
        mst_bottleneck_bound(np.zeros((2, 3)), link_range=0)
    with pytest.raises(ValueError):
        projection_bound(np.array([[0, 0, 0], [300.0, 0, 0]]), link_range=120, directions=np.zeros((2, 3)))


def _enumerated_optimum(positions: np.ndarray) -> float:
    """The optimum of P1 for a few UAVs: the least certified tree-SOCP bound over every spanning tree."""
    import networkx as nx

    oracle = ForestOracle(positions, 120.0)
    return min(oracle.bound(tuple(sorted(tuple(sorted(edge)) for edge in tree.edges())))[0]
               for tree in nx.SpanningTreeIterator(nx.complete_graph(len(positions))))


def test_the_star_bound_proves_the_tripod_where_the_others_do_not():
    positions, optimum = KNOWN_ANSWERS["tripod"]
    report = lower_bounds(positions)
    assert report.name == "stars" and report.value == pytest.approx(optimum, abs=ANSWER_TOLERANCE)
    assert report.bounds["mst-bottleneck"] == pytest.approx(90.0) and report.bounds["projection"] < 110.0
    # The outer UAVs each hold one link below 180 m, the centre two: 5 link ends, a tree of 4 needs 6.
    assert not stars_admit(positions, 179.9, link_range=120.0) and stars_admit(positions, 180.1, link_range=120.0)


def test_the_star_bound_is_exact_on_three_in_a_line():
    positions, optimum = KNOWN_ANSWERS["three-collinear"]
    assert star_bound(positions, link_range=120.0) == pytest.approx(optimum, abs=ANSWER_TOLERANCE)


@settings(max_examples=40, deadline=None)
@given(small_swarms(min_size=2, max_size=5, box=(900.0, 900.0, 60.0)))
def test_the_stars_admit_every_optimum_and_the_bound_stays_below_it(positions):
    optimum = _enumerated_optimum(positions)
    # The check is a necessary condition of a plan with J_s <= tau: the optimum passes it.
    assert stars_admit(positions, optimum + ANSWER_TOLERANCE, link_range=120.0)
    assert star_bound(positions, link_range=120.0) <= optimum + ANSWER_TOLERANCE
    assert best_lower_bound(positions)[0] <= optimum + ANSWER_TOLERANCE


def _dispersed(seed: int) -> np.ndarray:
    """10 UAVs at the density of the N = 1,000 benchmark's 950-destroyed cases (50 in a 2,250 m box)."""
    rng = np.random.default_rng(seed)
    side = 2250.0 * np.sqrt(10 / 50)
    return np.column_stack([rng.uniform(0, side, 10), rng.uniform(0, side, 10), rng.uniform(0, 100, 10)])


@pytest.mark.parametrize("seed, optimum", [(1, 189.18169), (9, 252.96613), (10, 244.32876)])
def test_the_star_bound_stays_below_proven_optima_of_dispersed_remnants(seed, optimum):
    # Optima proven by solvers.misocp.solve_misocp (gap below 1e-6, issue 29); the star bound
    # raises the a-priori bound on these (seed 9: 173.8 -> 205.5 m) and stays below the optimum.
    positions = _dispersed(seed)
    report = lower_bounds(positions)
    assert report.name == "stars" and report.bounds["stars"] > max(report.bounds["mst-bottleneck"],
                                                                   report.bounds["projection"])
    assert report.value <= optimum


def test_star_bound_bad_inputs():
    with pytest.raises(InvalidParameterError, match="link_range"):
        star_bound(np.array([[0, 0, 0], [300.0, 0, 0]]), link_range=-1.0)
    with pytest.raises(InvalidParameterError, match="max_roots"):
        star_bound(np.array([[0, 0, 0], [300.0, 0, 0]]), link_range=120.0, max_roots=0)
    with pytest.raises(TooFewUAVsError):
        star_bound(np.zeros((1, 3)), link_range=120.0)
