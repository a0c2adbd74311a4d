import json

import numpy as np
import pytest

from solvers.planners import MISOCPPlanner, MSTSOCPPlanner, NLPPlanner
from usnet_opt.errors import InvalidParameterError
from usnet_opt.methods.base import PlannerController
from usnet_opt.methods.registry import get_method

from tests.solvers.conftest import ANSWER_TOLERANCE, KNOWN_ANSWERS

REQUIRED = {"status", "lower_bound", "gap", "solver"}


@pytest.mark.parametrize(
    "name, cls", [("mst-socp", MSTSOCPPlanner), ("misocp", MISOCPPlanner), ("nlp", NLPPlanner)]
)
def test_registry_builds_planners_with_time_limit(name, cls):
    planner = get_method(name, time_limit=20.0)
    assert isinstance(planner, cls) and planner.name == name
    positions, optimum = KNOWN_ANSWERS["three-collinear"]
    plan = planner.plan(positions)
    assert plan.connected
    assert plan.max_displacement == pytest.approx(optimum, abs=ANSWER_TOLERANCE)
    assert REQUIRED <= set(plan.info)
    assert plan.info["status"] == "optimal"
    json.dumps(plan.to_dict(), allow_nan=False)


def test_improved_planner_and_describe():
    planner = MSTSOCPPlanner(improve=True, max_rounds=2)
    assert planner.describe()["improve"] is True
    plan = planner.plan(KNOWN_ANSWERS["uneven-collinear"][0])
    assert plan.info["tree"] in ("improved", "mst") and plan.connected


def test_bonmin_planner_option():
    import casadi

    if not casadi.has_nlpsol("bonmin"):
        pytest.skip("this CasADi build has no Bonmin")
    plan = NLPPlanner(solver="bonmin", time_limit=20).plan(KNOWN_ANSWERS["two-points"][0])
    assert plan.info["solver"] == "BONMIN"
    assert plan.max_displacement == pytest.approx(40.0, abs=ANSWER_TOLERANCE)


def test_planner_flies_as_controller():
    controller = PlannerController(MSTSOCPPlanner())
    assert controller.name == "mst-socp"


def test_bad_options():
    with pytest.raises(InvalidParameterError):
        MISOCPPlanner(time_limit=0)
    with pytest.raises(InvalidParameterError):
        MSTSOCPPlanner(time_limit=-1)
    with pytest.raises(InvalidParameterError):
        NLPPlanner(solver="knitro")
