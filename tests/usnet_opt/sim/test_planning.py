"""Tests of usnet_opt.sim.planning: one helper plans with a planner or a controller."""

from __future__ import annotations

import numpy as np
import pytest

from usnet_opt.methods.base import Controller, Planner
from usnet_opt.methods.cen import CEN
from usnet_opt.methods.gco import GCOPlanner
from usnet_opt.params import MotionParameters
from usnet_opt.sim.planning import ControllerPlanner, as_planner, plan_with

TWO_APART = np.array([[0.0, 0, 0], [300, 0, 0]])


def test_a_controller_is_flown_until_connected():
    plan = plan_with(CEN(), TWO_APART)
    # Both fly 1 m per step towards the centroid: 300 - 2 t <= 120 from t = 90 on.
    assert plan.connected and plan.info == {"steps_to_connect": 90, "healed": True}
    assert plan.J_s_m == pytest.approx(90.0)
    assert plan.method == "cen" and plan.solver is None


def test_a_short_horizon_is_reported_as_not_healed():
    plan = plan_with(CEN(), TWO_APART, motion=MotionParameters(horizon_steps=10))
    assert not plan.connected and plan.info == {"steps_to_connect": None, "healed": False}
    assert plan.J_s_m == pytest.approx(10.0)


def test_a_planner_plans_itself():
    planner = GCOPlanner()
    assert as_planner(planner) is planner
    broken_line = np.array([[0.0, 0, 0], [100, 0, 0], [200, 0, 0], [420, 0, 0], [520, 0, 0]])
    direct, through = planner.plan(broken_line, seed=2), plan_with(planner, broken_line, seed=2)
    assert np.array_equal(direct.targets, through.targets) and direct.info == through.info


def test_the_adapter_is_a_planner_and_refuses_other_things():
    adapter = as_planner(CEN())
    assert isinstance(adapter, Planner) and isinstance(adapter, ControllerPlanner)
    assert adapter.describe()["flown_as"] == "planner"
    with pytest.raises(TypeError, match="Planner or a Controller"):
        plan_with(object(), TWO_APART)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="Controller"):
        ControllerPlanner(GCOPlanner())  # type: ignore[arg-type]


def test_cen_itself_does_not_reach_up_into_the_simulator():
    assert not hasattr(CEN, "plan") and issubclass(CEN, Controller)


def test_a_controller_flown_with_the_destruction_sees_the_destroyed_uavs():
    from usnet_opt.errors import InvalidPositionsError
    from usnet_opt.methods.mdsg_apf import MDSGAPF

    remaining = np.array([[0.0, 0, 50], [300, 0, 50], [600, 0, 50]])
    lost = np.array([[150.0, 0, 50], [450, 0, 50], [700, 400, 50]])
    # CEN steers by the remaining UAVs only: the destroyed ones change nothing.
    blind, knowing = plan_with(CEN(), remaining, seed=1), plan_with(CEN(), remaining, seed=1, destroyed_positions=lost)
    assert np.array_equal(blind.targets, knowing.targets)
    # MDSG-APF flies towards the destroyed UAVs' centroid, which it now knows.
    blind, knowing = plan_with(MDSGAPF(), remaining, seed=1), plan_with(MDSGAPF(), remaining, seed=1, destroyed_positions=lost)
    assert knowing.targets.shape == remaining.shape and knowing.connected and blind.connected
    assert not np.allclose(blind.targets, knowing.targets)
    with pytest.raises(InvalidPositionsError, match="destroyed_positions"):
        ControllerPlanner(CEN(), destroyed_positions=np.zeros((2, 2)))
