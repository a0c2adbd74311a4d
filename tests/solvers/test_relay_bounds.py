import itertools

import numpy as np
import pytest
from hypothesis import given, settings

from solvers.bounds import line_optimum, lower_bounds, projection_bound
from solvers.relay_bounds import region_relay_bound, relay_bound
from solvers.tree_search import tree_branch_and_bound
from usnet_opt.errors import InvalidParameterError, InvalidPositionsError, TooFewUAVsError

from tests.solvers.conftest import ANSWER_TOLERANCE, KNOWN_ANSWERS
from tests.solvers.strategies import small_swarms

R = 120.0


def _optimum(positions: np.ndarray) -> float:
    """P1's optimum (to 1e-7 relative) by the tree search run to the end, from the plan "all at the centroid"."""
    centre = np.broadcast_to(positions.mean(axis=0), positions.shape).copy()
    start = float(np.linalg.norm(positions - centre, axis=1).max())
    outcome = tree_branch_and_bound(positions, link_range=R, upper_objective=start, upper_positions=centre,
                                    gap_limit=1e-7, time_limit=120.0)
    # "exhausted": no tree is left that could improve on the incumbent, which is then optimal.
    assert outcome.stopped_by in ("exhausted", "gap")
    return outcome.objective


def _regions(n: int):
    for size in range(1, n):
        for region in itertools.combinations(range(n), size):
            yield np.array(region)


@pytest.mark.parametrize("name", ["three-collinear", "uneven-collinear", "two-points", "two-points-3d"])
def test_the_relay_bound_is_exact_on_chains(name):
    positions, optimum = KNOWN_ANSWERS[name]
    value, _ = relay_bound(positions, link_range=R)
    assert value == pytest.approx(optimum, abs=ANSWER_TOLERANCE)


def test_five_in_a_line_need_every_relay():
    # The far end is 800 m from the first UAV with three UAVs nearer: (800 - 4 R) / 2 = 160.
    positions = np.column_stack([np.arange(5) * 200.0, np.zeros(5), np.zeros(5)])
    assert region_relay_bound(positions, np.arange(1, 5), link_range=R) == pytest.approx(160.0)
    assert relay_bound(positions, link_range=R)[0] == pytest.approx(160.0)
    # A UAV beside the chain, 700 m from the first, is one more possible relay of the far end
    # ((800 - 5 R) / 2 = 100), and the best left is the UAV at 600 m with two nearer: 120.
    beside = np.vstack([positions, [[0.0, 700.0, 0.0]]])
    assert region_relay_bound(beside, np.arange(1, 6), link_range=R) == pytest.approx(120.0)


def test_the_relay_bound_proves_more_than_the_other_bounds_and_stays_below_the_optimum():
    # Six UAVs over 1.1 km (found by a seeded search): the two at the bottom left are 622.6 and
    # 1,028.2 m from the rest, so the farther needs a relay, and only the nearer can be one:
    # (1,028.2 - 2 R) / 2 = 394.1 m, where the cut bound gives (622.6 - R) / 2 = 251.3 m.
    positions = np.array([[612.0, 41, 28], [1132, 382, 59], [1032, 640, 45], [628, 1030, 37], [296, 1105, 49],
                          [78, 101, 9]])
    report = lower_bounds(positions)
    assert report.name == "relays" and report.bounds["relays"] == pytest.approx(394.0866, abs=1e-3)
    assert report.bounds["relays"] > max(report.bounds["mst-bottleneck"], report.bounds["projection"]) + 60.0
    assert report.value <= _optimum(positions) + ANSWER_TOLERANCE  # 436.072 m


@settings(max_examples=40, deadline=None)
@given(small_swarms(min_size=2, max_size=5, box=(900.0, 900.0, 60.0)))
def test_no_region_proves_more_than_the_optimum(positions):
    optimum = _optimum(positions)
    for region in _regions(len(positions)):
        assert region_relay_bound(positions, region, link_range=R) <= optimum + ANSWER_TOLERANCE
    assert relay_bound(positions, link_range=R)[0] <= optimum + ANSWER_TOLERANCE
    assert lower_bounds(positions).value <= optimum + ANSWER_TOLERANCE


@pytest.mark.slow
@settings(max_examples=15, deadline=None)
@given(small_swarms(min_size=6, max_size=7, box=(1200.0, 1200.0, 60.0)))
def test_the_relay_bound_stays_below_the_optimum_of_six_and_seven(positions):
    assert relay_bound(positions, link_range=R)[0] <= _optimum(positions) + ANSWER_TOLERANCE


@settings(max_examples=40, deadline=None)
@given(small_swarms(min_size=2, max_size=6, box=(900.0, 900.0, 60.0)))
def test_the_regions_hold_every_line_map(positions):
    """The reduction in region_relay_bound's notes: the projection bound is at most the best region's."""
    best = max(region_relay_bound(positions, region, link_range=R) for region in _regions(len(positions)))
    assert projection_bound(positions, link_range=R)[0] <= best + ANSWER_TOLERANCE
    # And the line of the distances to the region's complement proves at least the region's bound.
    for region in _regions(len(positions)):
        outside = np.setdiff1d(np.arange(len(positions)), region)
        distances = np.linalg.norm(positions[:, None] - positions[outside][None], axis=2).min(axis=1)
        assert line_optimum(distances, link_range=R) >= region_relay_bound(positions, region, link_range=R) - 1e-9


@pytest.mark.parametrize("n, region_size", [(7, 32), (12, 4), (30, 6)])
def test_the_search_finds_the_best_of_its_regions(n, region_size):
    """The vectorised search against every region it means to try, each evaluated from scratch."""
    rng = np.random.default_rng(n)
    positions = np.column_stack([rng.uniform(0, 400 * np.sqrt(n), n), rng.uniform(0, 400 * np.sqrt(n), n),
                                 rng.uniform(0, 60, n)])
    nearest = np.argsort(np.linalg.norm(positions[:, None] - positions[None], axis=2), axis=1)
    tried = [nearest[b, :j] for b in range(n) for j in range(1, min(region_size, n - 1) + 1)]
    tried += [np.setdiff1d(np.arange(n), region) for region in tried]
    best = max(region_relay_bound(positions, region, link_range=R) for region in tried)
    value, region = relay_bound(positions, link_range=R, region_size=region_size)
    assert value == pytest.approx(best, abs=1e-9)
    assert value == region_relay_bound(positions, region, link_range=R)


@pytest.mark.parametrize("seed, optimum", [(1, 189.18169), (9, 252.96613), (10, 244.32876)])
def test_the_relay_bound_stays_below_proven_optima_of_dispersed_remnants(seed, optimum):
    # The 10-UAV remnants at the N = 1,000 benchmark's 950-destroyed density of test_bounds.py,
    # their optima proven by solvers.misocp.solve_misocp.
    from tests.solvers.test_bounds import _dispersed

    value, _ = relay_bound(_dispersed(seed), link_range=R)
    assert 0.0 < value <= optimum


def test_the_bound_reports_list_the_relays():
    report = lower_bounds(KNOWN_ANSWERS["three-collinear"][0])
    assert report.bounds["relays"] == pytest.approx(80.0, abs=ANSWER_TOLERANCE)
    # A tie keeps the earlier bound's name.
    assert report.name == "projection"


def test_bad_inputs():
    positions = np.array([[0.0, 0, 0], [300, 0, 0], [600, 0, 0]])
    with pytest.raises(TooFewUAVsError):
        relay_bound(positions[:1], link_range=R)
    with pytest.raises(InvalidPositionsError):
        relay_bound(np.array([[0.0, 0, np.nan], [1, 0, 0]]), link_range=R)
    with pytest.raises(InvalidParameterError, match="link_range"):
        relay_bound(positions, link_range=0.0)
    with pytest.raises(InvalidParameterError, match="region_size"):
        relay_bound(positions, link_range=R, region_size=0)
    for region in (np.zeros(3, dtype=bool), np.ones(3, dtype=bool), np.array([], dtype=int)):
        with pytest.raises(InvalidParameterError, match="region"):
            region_relay_bound(positions, region, link_range=R)
    with pytest.raises(InvalidParameterError, match="region"):
        region_relay_bound(positions, np.array([0, 3]), link_range=R)
    with pytest.raises(InvalidParameterError, match="region"):
        region_relay_bound(positions, np.array([True, False]), link_range=R)
    with pytest.raises(InvalidParameterError, match="region"):
        region_relay_bound(positions, np.array([0.5]), link_range=R)
