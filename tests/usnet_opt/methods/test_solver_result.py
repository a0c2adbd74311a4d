"""Tests of the one solver result type (usnet_opt.methods.solver_result)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from usnet_opt.methods.solver_result import (
    MinlpDetails,
    MisocpDetails,
    NlpDetails,
    SolverResult,
    Status,
    TreeSocpDetails,
)


def _result(**changes):
    fields = dict(status=Status.FEASIBLE, J_s_m=90.0, lower_bound_m=80.0, gap=0.125, solver="CLARABEL",
                  formulation="tree-socp", wall_time_s=1.0, lower_bound_name="star", connected=True,
                  targets=np.array([[1.0, 2, 3], [4, 5, 6]]),
                  details=TreeSocpDetails(tree="mst", edges=[[0, 1]], edge_duals=[0.5], stopped_by="optimal"))
    return SolverResult(**{**fields, **changes})


def test_result_is_frozen_and_replace_builds_a_new_one():
    result = _result()
    with pytest.raises(AttributeError):
        result.J_s_m = 1.0
    later = result.replace(wall_time_s=7.0)
    assert later.wall_time_s == 7.0 and result.wall_time_s == 1.0 and later.details is result.details


def test_status_is_one_enum_that_reads_as_its_string():
    result = _result(status="time_limit", status_before_recheck="optimal")
    assert result.status is Status.TIME_LIMIT and result.status == "time_limit"
    assert result.status_before_recheck is Status.OPTIMAL
    with pytest.raises(ValueError):
        _result(status="done")


def test_json_round_trip_keeps_the_numbers_and_leaves_large_facts_out():
    result = _result(gap=math.inf)
    payload = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert payload["J_s_m"] == 90.0 and payload["lower_bound_m"] == 80.0 and payload["gap"] is None
    assert payload["details"] == {"tree": "mst", "stopped_by": "optimal"}
    again = SolverResult.from_dict(payload)
    assert again == result and math.isinf(again.gap) and again.targets is None
    assert isinstance(again.details, TreeSocpDetails) and again.details.tree == "mst"
    full = result.to_dict(include_targets=True, include_large=True, include_log=True)
    assert full["details"]["edges"] == [[0, 1]] and full["targets"][1] == [4.0, 5.0, 6.0] and full["log"] == ""


def test_details_of_each_formulation_are_read_back_by_their_type():
    for formulation, details in (("misocp", MisocpDetails(processes=2, trace=[[0.0, 2.0, 1.0]])),
                                 ("nlp", NlpDetails(ipopt_status="Solve_Succeeded")),
                                 ("minlp", MinlpDetails(bonmin_status="SUCCESS"))):
        again = SolverResult.from_dict(_result(formulation=formulation, details=details).to_dict())
        assert type(again.details) is type(details) and again.details == details
    with pytest.raises(ValueError, match="no details type"):
        SolverResult.from_dict(_result(formulation="other").to_dict())
    with pytest.raises(ValueError, match="no fields"):
        TreeSocpDetails.from_dict({"tree": "mst", "bogus": 1})


def test_last_release_keys_are_read_with_a_warning():
    # The last release's keys (rename: keep)
    old = {"status": "optimal", "objective_m": 50.0, "lower_bound_m": 50.0, "gap": 0.0, "solver": "SCIP",  # rename: keep
           "formulation": "misocp", "wall_time_s": 2.0, "lower_bound_name": "tree-search", "local_optimum": False,
           "details": {"heuristic_objective": 51.0, "a_priori_bound": 40.0, "processes": 1, "lower_bound_name": "x"}}
    with pytest.warns(DeprecationWarning, match="objective_m"):  # rename: keep
        result = SolverResult.from_dict(old)
    assert result.J_s_m == 50.0 and result.details.heuristic_J_s_m == 51.0 and result.details.a_priori_bound_m == 40.0
    assert result.details.processes == 1


def test_old_attribute_names_warn_and_give_the_same_numbers():
    result = _result(status_before_recheck=Status.OPTIMAL)
    with pytest.warns(DeprecationWarning, match="objective"):
        assert result.objective == 90.0
    with pytest.warns(DeprecationWarning, match="lower_bound"):
        assert result.lower_bound == 80.0
    with pytest.warns(DeprecationWarning, match="positions"):
        assert result.positions is result.targets
    with pytest.warns(DeprecationWarning, match="info"):
        info = result.info
    assert info["tree"] == "mst" and info["lower_bound_name"] == "star" and info["status_before_recheck"] == "optimal"
    assert "rounds" not in info
    with pytest.warns(DeprecationWarning, match=r"details\['tree'\]"):
        assert result.details["tree"] == "mst"
    with pytest.warns(DeprecationWarning):
        assert result.details.get("rounds", 3) == 3


def test_certifies_only_finished_solves_with_a_finite_bound():
    assert _result().certifies
    assert not _result(status=Status.ERROR).certifies
    assert not _result(lower_bound_m=math.nan).certifies
