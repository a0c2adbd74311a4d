import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from solvers.bounds import best_lower_bound, line_optimum, lower_bounds, mst_bottleneck_bound, projection_bound
from usnet_opt.errors import InvalidParameterError, InvalidPositionsError, TooFewUAVsError
from usnet_opt.links import DistanceThreshold

from tests.solvers.conftest import KNOWN_ANSWERS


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
    assert set(report.bounds) == {"mst-bottleneck", "projection"}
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
