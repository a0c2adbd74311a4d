"""Tests of the PlannerController (a planner flown as a controller) in usnet_opt.methods.base."""

from __future__ import annotations

import numpy as np
import pytest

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


def test_plan_keeps_core_facts_apart_from_method_and_solver_facts():
    import json
    import math

    import pytest

    from usnet_opt.links import DEFAULT_LINK_MODEL
    from usnet_opt.methods.base import Plan, checked_plan
    from usnet_opt.methods.solver_result import MisocpDetails, SolverResult

    positions = np.array([[0.0, 0, 0], [300, 0, 0]])
    targets = np.array([[90.0, 0, 0], [210, 0, 0]])
    outcome = SolverResult(
        status="time_limit", J_s_m=90.0, lower_bound_m=80.0, gap=0.125, solver="SCIP",
        formulation="misocp", wall_time_s=99.0, lower_bound_name="scip-dual-bound",
        details=MisocpDetails(processes=2),
    )
    plan = checked_plan(positions, targets, method="m", link_model=DEFAULT_LINK_MODEL, wall_time_s=1.5,
                        info={"k_star": 3}, solver=outcome)
    payload = json.loads(json.dumps(plan.to_dict(include_targets=True)))
    # The solver's own time never replaces the planner's.
    assert payload["wall_time_s"] == 1.5 and payload["solver"]["wall_time_s"] == 99.0
    assert payload["info"] == {"k_star": 3} and payload["solver"]["lower_bound_m"] == 80.0
    again = Plan.from_dict(payload)
    assert again.solver == outcome and again.info == {"k_star": 3}
    assert np.array_equal(again.targets, targets) and again.connected and again.J_s_m == 90.0
    # An infinite gap travels as null and comes back infinite.
    unknown = SolverResult.from_dict({**outcome.to_dict(), "gap": None})
    assert math.isinf(unknown.gap)
    with pytest.raises(ValueError, match="wall_time_s"):
        checked_plan(positions, targets, method="m", link_model=DEFAULT_LINK_MODEL, wall_time_s=0.0,
                     info={"wall_time_s": 7.0})
    with pytest.raises(ValueError, match="include_targets"):
        Plan.from_dict(plan.to_dict())


def test_solver_result_certifies_only_finished_solves():
    from usnet_opt.methods.solver_result import SolverResult

    base = dict(J_s_m=1.0, lower_bound_m=1.0, gap=0.0, solver="S", formulation="f", wall_time_s=0.0)
    assert SolverResult(status="optimal", **base).certifies
    assert not SolverResult(status="error", **base).certifies
    assert not SolverResult(status="feasible", **{**base, "lower_bound_m": float("nan")}).certifies


def test_solver_outcome_is_a_deprecated_name_of_the_one_result():
    import usnet_opt.methods
    import usnet_opt.methods.base as base
    from usnet_opt.methods.solver_result import SolverResult

    with pytest.warns(DeprecationWarning, match="SolverOutcome"):
        assert base.SolverOutcome is SolverResult
    with pytest.warns(DeprecationWarning, match="SolverOutcome"):
        assert usnet_opt.methods.SolverOutcome is SolverResult
    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        base.Nope
