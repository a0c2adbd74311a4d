import json

import numpy as np
import pytest

from solvers.planners import MISOCPPlanner, MSTSOCPPlanner, NLPPlanner
from usnet_opt.errors import InvalidParameterError
from usnet_opt.methods.base import PlannerController
from usnet_opt.methods.registry import get_method

from tests.solvers.conftest import ANSWER_TOLERANCE, KNOWN_ANSWERS



@pytest.mark.parametrize(
    "name, cls", [("mst-socp", MSTSOCPPlanner), ("misocp", MISOCPPlanner), ("nlp", NLPPlanner)]
)
def test_registry_builds_planners_with_time_limit(name, cls):
    planner = get_method(name, time_limit=20.0)
    assert isinstance(planner, cls) and planner.name == name
    positions, optimum = KNOWN_ANSWERS["three-collinear"]
    plan = planner.plan(positions)
    assert plan.connected
    assert plan.J_s_m == pytest.approx(optimum, abs=ANSWER_TOLERANCE)
    solver = plan.solver
    assert solver is not None and solver.status == "optimal" and plan.info == {}
    assert solver.J_s_m == pytest.approx(plan.J_s_m)
    assert solver.lower_bound_m == pytest.approx(optimum, abs=ANSWER_TOLERANCE) and solver.gap <= 1e-3
    # The planner's wall time includes the solver's, and neither overwrites the other.
    payload = json.loads(json.dumps(plan.to_dict(), allow_nan=False))
    assert payload["wall_time_s"] >= payload["solver"]["wall_time_s"] > 0.0


def test_improved_planner_and_describe():
    planner = MSTSOCPPlanner(improve=True, max_rounds=2)
    assert planner.describe()["improve"] is True
    plan = planner.plan(KNOWN_ANSWERS["uneven-collinear"][0])
    assert plan.solver.details.tree in ("improved", "mst") and plan.connected


def test_bonmin_planner_option():
    import casadi

    if not casadi.has_nlpsol("bonmin"):
        pytest.skip("this CasADi build has no Bonmin")
    plan = NLPPlanner(solver="bonmin", time_limit=20).plan(KNOWN_ANSWERS["two-points"][0])
    assert plan.solver.solver == "BONMIN"
    assert plan.J_s_m == pytest.approx(40.0, abs=ANSWER_TOLERANCE)


def test_planner_flies_as_controller():
    from usnet_opt.sim.simulator import simulate

    positions, optimum = KNOWN_ANSWERS["three-collinear"]
    controller = PlannerController(MSTSOCPPlanner())
    result = simulate(positions, controller, destroyed=[], seed=0, record_trajectory=True)
    assert controller.name == "mst-socp" and len(controller.plans) == 1
    # At v_0 = 1 m/step the ends need ceil(80) steps to reach their targets, which are tight at
    # the link range: the swarm connects exactly when they land.
    assert result.healed and result.steps_to_connect == int(np.ceil(optimum - ANSWER_TOLERANCE))
    assert np.allclose(result.trajectory[result.steps_to_connect], controller.plans[0].targets, atol=1e-9)
    assert result.J_s_m == pytest.approx(optimum, abs=ANSWER_TOLERANCE)


def test_bad_options():
    with pytest.raises(InvalidParameterError):
        MISOCPPlanner(time_limit=0)
    with pytest.raises(InvalidParameterError):
        MSTSOCPPlanner(time_limit=-1)
    with pytest.raises(InvalidParameterError):
        NLPPlanner(solver="knitro")
