"""Tests of tools/rename_issue31.py (issue 31: one name per quantity) and of the aliases it leaves."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _script():
    spec = importlib.util.spec_from_file_location("rename_issue31", ROOT / "tools" / "rename_issue31.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_nothing_is_left_to_rename_in_the_tree(capsys):
    # A merge that brings back an old name fails here: run the script again (its module doc).
    assert _script().main(["--check", str(ROOT)]) == 0, capsys.readouterr().out


def test_rules_rename_each_layer_and_leave_kept_lines_and_the_gcn_alone():
    rewrite = _script().rewrite
    assert rewrite('row["plan_max_displacement_m"], plan.max_displacement\n', "reports/x.py") == 'row["plan_J_s_m"], plan.J_s_m\n'  # rename: keep
    assert rewrite('{"max_displacement_m": exact.objective_m}\n', "validation/x.py") == '{"J_s_m": exact.J_s_m}\n'  # rename: keep
    assert rewrite('objective.max_displacement\n', "usnet_opt/gcn/loss.py") == 'objective.max_displacement\n'  # rename: keep
    assert rewrite('"gcn_max_displacement_m"\n', "usnet_opt/x.py") == '"gcn_max_displacement_m"\n'  # rename: keep
    kept = 'data["max_displacement_m"]  # rename: keep\n'
    assert rewrite(kept, "usnet_opt/methods/base.py") == kept
    # A test that renamed J_s_m away now renames the old name back in, and is kept from then on.
    turned = rewrite('    metrics["J_s_m"] = metrics.pop("max_displacement_m")\n', "tests/reports/test_html.py")
    assert turned == '    metrics["max_displacement_m"] = metrics.pop("J_s_m")  # rename: keep\n'
    assert rewrite(turned, "tests/reports/test_html.py") == turned
    # The simulate command's JSON keeps its key; the plans inside it are renamed.
    line = 'payload["plan_max_displacement_m"], plans[0]["max_displacement_m"]\n'  # rename: keep
    assert rewrite(line, "usnet_opt/commands/simulate.py") == 'payload["plan_max_displacement_m"], plans[0]["J_s_m"]\n'  # rename: keep


def test_versions_are_bumped_only_for_the_records_that_change_and_the_pins_follow():
    script = _script()
    text = ('SPECS = (ExperimentSpec("a", "x",\n    "m:f", Record, version="3"),\n'
            '         ExperimentSpec("b", "y",\n    "m:g", LimitRecord, version="1"))\n')
    bumped = {}
    once = script._bump_versions(text, "validation/experiments/one_off.py", bumped)
    assert 'Record, version="4"' in once and 'LimitRecord, version="2"' in once and bumped == {"a": "4", "b": "2"}
    assert once.count("# Version 4: issue 31's names") == 1
    bumped = {}
    only = script._bump_versions(text, "validation/experiments/morphica_n1000.py", bumped)
    assert 'Record, version="4"' in only and 'LimitRecord, version="1"' in only and bumped == {"a": "4"}
    # A version this script set is found again, also in a module a merge brought in unchanged.
    assert script._issue31_versions(once) == {"a": "4", "b": "2"}
    assert script._issue31_versions(text) == {}
    pins = 'assert versions == {"a": "3", "b": "1", "c": "2"}\n'
    assert script._pin_versions(pins, {"a": "4"}) == 'assert versions == {"a": "4", "b": "1", "c": "2"}\n'


def test_the_old_python_names_warn_and_read_the_new_fields():
    from usnet_opt.links import DEFAULT_LINK_MODEL
    from usnet_opt.methods.base import Plan, checked_plan
    from usnet_opt.methods.gco import GCOPlanner
    from usnet_opt.sim.simulator import simulate
    from validation.check import ExactCheck

    plan = checked_plan(np.zeros((2, 3)), np.array([[0, 0, 0], [50, 0, 0.0]]), method="m",
                        link_model=DEFAULT_LINK_MODEL, wall_time_s=0.0)
    with pytest.warns(DeprecationWarning, match="Plan.max_displacement"):
        assert plan.max_displacement == plan.J_s_m == 50.0  # rename: keep
    old = {key: value for key, value in plan.to_dict(include_targets=True).items() if key != "J_s_m"}
    with pytest.warns(DeprecationWarning, match="max_displacement_m"):
        assert Plan.from_dict({**old, "max_displacement_m": 50.0}).J_s_m == 50.0  # rename: keep
    exact = ExactCheck(time_limit_s=1.0, status="optimal", J_s_m=3.0, lower_bound_m=3.0, lower_bound_name=None,
                       solver_gap=0.0, plan_gap=0.0, wall_time_s=0.1)
    with pytest.warns(DeprecationWarning, match="ExactCheck.objective_m"):
        assert exact.objective_m == 3.0  # rename: keep
    positions = np.array([[0.0, 0, 0], [100, 0, 0], [200, 0, 0]])
    run = simulate(positions, GCOPlanner(), destroyed=[1], horizon=200, seed=0)
    with pytest.warns(DeprecationWarning, match="SimulationResult.max_displacement"):
        assert run.max_displacement == run.J_s_m  # rename: keep
