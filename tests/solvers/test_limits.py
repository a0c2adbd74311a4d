"""The certified bracket on the best possible recovery time (solvers.limits)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usnet_opt.errors import InvalidParameterError, InvalidPositionsError, TooFewUAVsError
from usnet_opt.graph import is_connected
from usnet_opt.methods.base import FixedTargetsPlanner
from usnet_opt.methods.registry import get_method
from usnet_opt.sim.instance_sets import instance_set
from usnet_opt.sim.simulator import simulate

from solvers.limits import certified_limit, recovery_steps

from tests.solvers.conftest import ANSWER_TOLERANCE, KNOWN_ANSWERS


@pytest.fixture(scope="module")
def small_case():
    benchmark = instance_set("morphica-n50")
    case = benchmark.case(25, 0)
    return benchmark, case, benchmark.remaining(case)


def test_flying_the_certified_plan_reconnects_within_its_bracket(small_case):
    benchmark, case, remaining = small_case
    bracket = certified_limit(remaining, link_model=benchmark.link_model(), time_limit=20, workers=1)
    earliest, latest = bracket.steps(benchmark.speed_m_per_step)
    assert bracket.lower_bound_m <= bracket.plan_J_s_m and earliest <= latest
    result = simulate(benchmark.swarm(), FixedTargetsPlanner(bracket.targets), destroyed=list(case.destroyed), seed=0,
                      horizon=benchmark.horizon, link_model=benchmark.link_model())
    assert result.healed and earliest <= result.steps_to_connect <= latest
    # No method beats the lower end: CEN, flown on the same case, reconnects at or after it.
    cen = simulate(benchmark.swarm(), get_method("cen"), destroyed=list(case.destroyed), seed=0,
                   horizon=benchmark.horizon, link_model=benchmark.link_model())
    assert not cen.healed or cen.steps_to_connect >= earliest
    assert cen.J_s_m is None or cen.J_s_m >= bracket.lower_bound_m - 1e-6


def test_three_collinear_uavs_have_a_proven_limit():
    # Spacing 200 m at range 120: the middle UAV stays, the outer ones fly 80 m in (the projection bound).
    bracket = certified_limit(np.array([[0.0, 0, 0], [200, 0, 0], [400, 0, 0]]), time_limit=5, workers=1)
    assert bracket.status == "optimal"
    assert bracket.lower_bound_m == pytest.approx(80.0, abs=1e-6)
    assert bracket.steps(1.0)[0] == 80 and bracket.steps(1.0)[1] in (80, 81)
    assert bracket.steps(2.0)[0] == 40


def test_a_connected_swarm_needs_no_step():
    bracket = certified_limit(np.array([[0.0, 0, 0], [100, 0, 0]]), time_limit=5, workers=1)
    assert (bracket.lower_bound_m, bracket.plan_J_s_m, bracket.steps(1.0)) == (0.0, 0.0, (0, 0))


@settings(deadline=None, max_examples=50)
@given(lower=st.floats(0, 1e4), extra=st.floats(0, 1e3), speed=st.floats(0.1, 10))
def test_recovery_steps_bracket_the_continuous_times(lower, extra, speed):
    earliest, latest = recovery_steps(lower, lower + extra, speed)
    assert earliest <= latest
    assert earliest >= lower / speed - 1e-6 and earliest - 1 < lower / speed
    assert latest >= (lower + extra) / speed - 1e-6


@pytest.mark.parametrize("call, error", [
    (lambda: certified_limit(np.zeros((1, 3))), TooFewUAVsError),
    (lambda: certified_limit(np.array([[0.0, 0, 0], [500, 0, 0]]), time_limit=0), InvalidParameterError),
    (lambda: certified_limit(np.array([[0.0, 0, np.nan], [500, 0, 0]])), InvalidPositionsError),
    (lambda: recovery_steps(10.0, 5.0, 1.0), InvalidParameterError),
    (lambda: recovery_steps(1.0, 5.0, 0.0), InvalidParameterError),
])
def test_bad_inputs_are_refused(call, error):
    with pytest.raises(error):
        call()


def test_a_large_remnant_is_bracketed_without_the_misocp(monkeypatch):
    # The large-swarm path (heuristic, ruins of one region at a time, the tree search's bound),
    # forced on a known answer: its bracket holds the optimum.
    import solvers.limits

    monkeypatch.setattr(solvers.limits, "LARGE_SWARM", 3)
    positions, optimum = KNOWN_ANSWERS["tripod"]
    bracket = certified_limit(positions, time_limit=10, workers=1)
    assert bracket.lower_bound_m <= optimum + ANSWER_TOLERANCE <= bracket.plan_J_s_m + 2 * ANSWER_TOLERANCE
    assert bracket.status == "optimal" and bracket.plan_name.startswith("large/")
    assert is_connected(bracket.targets)


def test_the_star_bound_brackets_a_case_where_the_cut_bound_is_loose():
    positions, optimum = KNOWN_ANSWERS["tripod"]
    bracket = certified_limit(positions, time_limit=10, workers=1)
    assert bracket.lower_bound_name == "stars" and bracket.status == "optimal"
    assert bracket.plan_J_s_m == pytest.approx(optimum, abs=ANSWER_TOLERANCE)
    assert bracket.plan_name.startswith("misocp/")
