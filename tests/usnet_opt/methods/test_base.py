"""Tests of the PlannerController (a planner flown as a controller) in usnet_opt.methods.base."""

from __future__ import annotations

import numpy as np

from usnet_opt.methods.base import PlannerController
from usnet_opt.methods.gco import GCOPlanner
from usnet_opt.sim.simulator import simulate
from usnet_opt.sim.ued import DestructionEvent, Scenario
from usnet_opt.swarm import generate_connected_swarm


def test_global_information_replans_once_per_destruction():
    swarm = generate_connected_swarm(200, seed=1)
    scenario = Scenario("t", (DestructionEvent(step=2, count=100), DestructionEvent(step=60, count=10)), horizon=150)
    controller = PlannerController(GCOPlanner())
    result = simulate(swarm, controller, scenario=scenario, seed=0)
    # one plan per destruction that left the swarm disconnected, never more
    assert result.clusters_per_step[2] > 1
    assert 1 <= len(controller.plans) <= 2
    assert all(plan.connected for plan in controller.plans)
    assert 0.0 <= result.J_c <= 1.0


def test_monitoring_plans_once_per_distinct_view():
    swarm = generate_connected_swarm(200, seed=1)
    scenario = Scenario("t", (DestructionEvent(step=2, count=100),), horizon=3)
    controller = PlannerController(GCOPlanner(), replan_interval=1000)
    result = simulate(swarm, controller, scenario=scenario, seed=0, information="monitoring")
    assert result.clusters_per_step[2] > 1
    # At step 2 the survivors replan once per distinct disconnected view, not once per UAV.
    assert 1 <= len(controller.plans) <= result.clusters_per_step[2]
    for plan in controller.plans:
        # a view holds every survivor of its group plus UAVs it still believes remain
        assert plan.targets.shape[0] >= 2
