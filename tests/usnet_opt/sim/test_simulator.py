"""Tests of usnet_opt.sim.simulator with hand-made swarms whose outcome is known."""

from __future__ import annotations

import numpy as np
import pytest

from usnet_opt.errors import InvalidParameterError
from usnet_opt.graph import number_of_clusters
from usnet_opt.methods.base import Controller
from usnet_opt.methods.cen import CEN
from usnet_opt.methods.gco import GCOPlanner
from usnet_opt.params import MotionParameters
from usnet_opt.sim.simulator import simulate
from usnet_opt.sim.ued import DestructionEvent, Scenario


def _line(*xs: float) -> np.ndarray:
    return np.array([[x, 0.0, 0.0] for x in xs])


def test_cen_two_uavs_on_a_line_known_js():
    # 0 and 300 m apart: both fly 1 m/step to the centroid at 150; the gap shrinks 2 m per step
    # and reaches 120 m after (300 - 120) / 2 = 90 steps.
    result = simulate(_line(0, 300), CEN(), horizon=200)
    assert result.healed
    assert result.steps_to_connect == 90
    assert result.J_s_m == pytest.approx(90.0)
    assert result.script_js == 89
    assert result.clusters_per_step[89] == 2 and result.clusters_per_step[90] == 1
    # CEN stops at connection: nothing moves afterwards and J_c counts steps 90..200.
    assert result.J_c == pytest.approx((200 - 89) / 200)


def test_cen_after_one_off_destruction_of_the_middle():
    # A chain 0-100-200-300; destroying the two middle UAVs leaves 0 and 300.
    result = simulate(_line(0, 100, 200, 300), CEN(), destroyed=[1, 2], horizon=150, record_trajectory=True)
    assert result.steps_to_connect == 90
    assert result.remaining_per_step[0] == 2
    # destroyed UAVs never move
    assert np.allclose(result.trajectory[:, 1], [100, 0, 0]) and np.allclose(result.trajectory[:, 2], [200, 0, 0])
    # the reported J_s matches the trajectory
    alive = result.alive
    moved = np.linalg.norm(result.trajectory[result.steps_to_connect][alive] - result.trajectory[0][alive], axis=1)
    assert moved.max() == pytest.approx(result.J_s_m)


def test_not_healed_when_the_horizon_is_too_short():
    result = simulate(_line(0, 300), CEN(), horizon=50)
    assert not result.healed and result.steps_to_connect is None and result.J_s_m is None
    assert result.J_c == 0.0 and result.script_js == 50
    summary = result.to_dict()
    assert summary["steps_to_connect"] is None and summary["displacement_at_connection_m"] is None
    assert summary["J_s_steps"] is None and "J_s_steps" in summary["deprecated_keys"]  # the old alias, marked


def test_connected_destruction_gives_zero_js():
    result = simulate(_line(0, 100, 200), CEN(), destroyed=[2], horizon=10)
    assert result.steps_to_connect == 0 and result.J_s_m == 0.0 and result.J_c == 1.0


def test_planner_is_flown_to_its_targets(swarm200):
    destroyed = np.arange(0, 200, 2)
    planner = GCOPlanner()
    result = simulate(swarm200, planner, destroyed=destroyed, seed=3)
    plan = planner.plan(swarm200[result.alive])
    # Flying straight at 1 m/step, the swarm connects no later than the longest flight.
    assert result.healed
    assert result.steps_to_connect <= int(np.ceil(plan.J_s_m)) + 1
    assert result.method_info["plans"][0]["connected"]


def test_general_ued_applies_events_at_their_steps():
    positions = _line(0, 100, 200, 300, 400)
    scenario = Scenario(name="t", events=(DestructionEvent(step=5, indices=(2,)), DestructionEvent(step=7, count=1)))
    result = simulate(positions, CEN(), scenario=scenario, horizon=20, seed=0)
    assert [step for step, _ in result.events] == [5, 7]
    assert result.remaining_per_step[4] == 5 and result.remaining_per_step[5] == 4 and result.remaining_per_step[7] == 3
    assert result.clusters_per_step[4] == 1 and result.clusters_per_step[5] == 2
    assert 0.0 <= result.J_c <= 1.0
    assert result.steps_to_connect is None


def test_same_seed_same_result():
    positions = np.random.default_rng(0).uniform(0, 400, (30, 3))
    scenario = Scenario(name="t", events=(DestructionEvent(step=2, count=10), DestructionEvent(step=30, count=5)))
    first = simulate(positions, "cen", scenario=scenario, seed=11, horizon=80)
    second = simulate(positions, "cen", scenario=scenario, seed=11, horizon=80)
    other = simulate(positions, "cen", scenario=scenario, seed=12, horizon=80)
    assert first.events == second.events and np.array_equal(first.clusters_per_step, second.clusters_per_step)
    assert first.events != other.events


class _TooFast(Controller):
    name = "too-fast"

    def velocities(self, observation):
        velocity = np.zeros_like(observation.positions)
        velocity[:, 0] = 5.0
        return velocity


class _Broken(Controller):
    name = "broken"

    def velocities(self, observation):
        return np.full_like(observation.positions, np.nan)


def test_speed_is_clipped_and_reported():
    result = simulate(_line(0, 300), _TooFast(), horizon=3, motion=MotionParameters(speed_m_per_step=1.0))
    assert result.speed_clipped_steps == 3


def test_bad_inputs_raise_clear_errors():
    with pytest.raises(InvalidParameterError, match="velocities"):
        simulate(_line(0, 300), _Broken(), horizon=3)
    with pytest.raises(InvalidParameterError, match="'destroyed'"):
        simulate(_line(0, 300), CEN(), destroyed=[5])
    with pytest.raises(InvalidParameterError, match="'information'"):
        simulate(_line(0, 300), CEN(), information="psychic")
    with pytest.raises(ValueError, match="finite"):
        simulate(np.array([[0, 0, np.nan]]), CEN())


def test_clusters_trace_matches_the_graph_code():
    positions = np.random.default_rng(5).uniform(0, 600, (40, 3))
    result = simulate(positions, CEN(), horizon=60, record_trajectory=True)
    for step in (0, 10, 30, 60):
        assert result.clusters_per_step[step] == number_of_clusters(result.trajectory[step])
    frame = result.to_pandas()
    assert list(frame.columns) == ["step", "clusters", "remaining", "connected"] and len(frame) == 61
