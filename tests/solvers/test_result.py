import math

import numpy as np
import pytest

from solvers.result import OPTIMALITY_GAP, SolverResult, Status, finalize, relative_gap
from usnet_opt.links import DistanceThreshold


def test_relative_gap_follows_scip_definition():
    assert relative_gap(2.0, 1.0) == 1.0
    assert relative_gap(1.0, 1.0) == 0.0
    assert relative_gap(0.0, 0.0) == 0.0
    assert math.isinf(relative_gap(1.0, 0.0))
    assert math.isinf(relative_gap(math.nan, 1.0))
    assert relative_gap(110.0, 100.0) == pytest.approx(0.1)


def _finalize(targets, status, lower_bound=10.0):
    positions = np.array([[0.0, 0, 0], [200.0, 0, 0]])
    return finalize(
        positions,
        targets,
        link_model=DistanceThreshold(120.0),
        status=status,
        lower_bound=lower_bound,
        wall_time_s=0.0,
        solver="test",
        formulation="test",
    )


def test_disconnected_plan_is_reported_infeasible_whatever_the_solver_said():
    result = _finalize(np.array([[0.0, 0, 0], [200.0, 0, 0]]), Status.OPTIMAL)
    assert result.status is Status.INFEASIBLE
    assert not result.connected
    assert result.status_before_recheck is Status.OPTIMAL


def test_feasible_plan_with_closed_gap_is_promoted_but_time_limit_is_not():
    targets = np.array([[40.0, 0, 0], [160.0, 0, 0]])
    assert _finalize(targets, Status.FEASIBLE, lower_bound=40.0).status is Status.OPTIMAL
    assert _finalize(targets, Status.FEASIBLE, lower_bound=30.0).status is Status.FEASIBLE
    assert _finalize(targets, Status.TIME_LIMIT, lower_bound=40.0).status is Status.TIME_LIMIT
    result = _finalize(targets, Status.FEASIBLE, lower_bound=40.0 * (1 - 0.5 * OPTIMALITY_GAP))
    assert result.status is Status.OPTIMAL
    assert result.J_s_m == pytest.approx(40.0)


def test_missing_plan_is_an_error_and_to_dict_is_json_safe():
    import json

    result = _finalize(None, Status.FEASIBLE)
    assert result.status is Status.ERROR and result.targets is None
    payload = result.to_dict()
    json.dumps(payload, allow_nan=False)
    assert payload["J_s_m"] is None and payload["gap"] is None
    assert isinstance(result, SolverResult)
