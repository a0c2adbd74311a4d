"""The ``usnet-opt check`` command (usnet_opt/commands/check.py): plans of any method, broken
plans, bad input, ``--json``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from usnet_opt.cli import main
from usnet_opt.swarm import load_positions, save_positions

#: Three UAVs 300 m apart: every planner has to move them.
TRIANGLE = np.array([[0.0, 0, 0], [300, 0, 0], [0, 300, 0]])
#: Three components along x ({0, 1}, {2, 3}, {4}); the cheapest join is 1-2 and 3-4.
BROKEN = np.array([[0.0, 0, 0], [100, 0, 0], [300, 0, 0], [350, 0, 0], [700, 0, 0]])


def _run(argv, capsys):
    status = main(argv)
    return status, capsys.readouterr()


@pytest.fixture
def remaining(tmp_path):
    return str(save_positions(tmp_path / "remaining.csv", TRIANGLE))


# A GCO planner, a controller flown until connected, and a solver planner of the solvers package.
@pytest.mark.parametrize("method", ["gco", "cen", pytest.param("mst-socp", marks=pytest.mark.solver)])
def test_a_plan_from_any_method_checks_the_same(method, remaining, tmp_path, capsys):
    targets = str(tmp_path / f"targets-{method}.npy")
    status, captured = _run(["plan", "--positions", remaining, "--method", method, "--json", "--out", targets], capsys)
    plan = json.loads(captured.out)
    assert status == 0 and plan["connected"] is True
    status, captured = _run(["check", "--positions", remaining, "--targets", targets, "--json"], capsys)
    record = json.loads(captured.out)
    assert status == 0 and record["connected"] is True and record["verdict"].startswith("HEALED")
    assert record["J_s_m"] == pytest.approx(plan["J_s_m"])
    assert record["lower_bound_m"] <= record["J_s_m"] and record["gap"] >= 0


def test_the_human_output_of_a_healed_plan(remaining, tmp_path, capsys):
    targets = str(save_positions(tmp_path / "targets.csv", TRIANGLE * 0.3))
    status, captured = _run(["check", "--positions", remaining, "--targets", targets], capsys)
    out = captured.out
    assert status == 0 and captured.err == ""
    assert "connected:         yes" in out and "lower bound:       " in out and "(stars, certified)" in out
    assert out.splitlines()[-1].startswith("verdict:           HEALED: connected; J_s ")


def test_a_broken_plan_exits_1_with_its_components(tmp_path, capsys):
    path = str(save_positions(tmp_path / "broken.csv", BROKEN))
    status, captured = _run(["check", "--positions", path, "--targets", path], capsys)
    out = captured.out
    assert status == 1
    assert "connected:         NO: 3 components (sizes 2, 2, 1)" in out
    assert "UAV 1 - UAV 2:   200.000 m (80.000 m too long)" in out and "UAV 3 - UAV 4:   350.000 m" in out
    assert "gap:               n/a (the plan is not connected)" in out
    assert "NOT HEALED: 3 components; the shortest missing link is 80.0 m too long (UAV 1 to UAV 2)" in out
    status, captured = _run(["check", "--positions", path, "--targets", path, "--json"], capsys)
    payload = json.loads(captured.out)
    assert status == 1 and payload["components"] == [[0, 1], [2, 3], [4]] and len(payload["missing_links"]) == 2


def test_the_link_model_option_changes_the_answer(tmp_path, capsys):
    path = str(save_positions(tmp_path / "broken.csv", BROKEN))
    status, captured = _run(["check", "--positions", path, "--targets", path, "--link-model", "threshold:400", "--json"],
                            capsys)
    payload = json.loads(captured.out)
    assert status == 0 and payload["connected"] is True and payload["link_range_m"] == 400.0


def test_more_than_fifty_uavs_skip_the_exact_solve(tmp_path, capsys):
    line = np.column_stack([np.arange(60) * 100.0, np.zeros((60, 2))])
    path = str(save_positions(tmp_path / "line.csv", line))
    status, captured = _run(["check", "--positions", path, "--targets", path, "--exact-time-limit", "5"], capsys)
    assert status == 0 and "MISOCP:            not run for 60 UAVs" in captured.out


@pytest.mark.solver
def test_the_exact_solve_in_json(tmp_path, capsys):
    positions = np.array([[0.0, 0, 50], [200, 0, 50], [400, 0, 50]])
    start = str(save_positions(tmp_path / "start.csv", positions))
    targets = str(save_positions(tmp_path / "targets.csv", positions + [[80.0, 0, 0], [0, 0, 0], [-80.0, 0, 0]]))
    argv = ["check", "--positions", start, "--targets", targets, "--exact-time-limit", "10", "--no-progress", "--json"]
    status, captured = _run(argv, capsys)
    payload = json.loads(captured.out)
    assert status == 0 and payload["exact"]["status"] == "optimal"
    assert payload["exact"]["J_s_m"] == pytest.approx(80.0, abs=1e-3) and payload["exact_skipped"] is None


def _refused(argv, capsys, *words):
    status, captured = _run(argv, capsys)
    assert status == 2, captured
    assert "Traceback" not in captured.err and captured.err.startswith("usnet-opt check: error: ")
    assert len(captured.err.strip().splitlines()) == 1 and captured.out == ""
    for word in words:
        assert word in captured.err, (word, captured.err)


def test_bad_input_exits_2_without_a_traceback(remaining, tmp_path, capsys):
    missing = str(tmp_path / "nope.csv")
    _refused(["check", "--positions", remaining, "--targets", missing], capsys, "nope.csv", "does not exist")
    short = str(save_positions(tmp_path / "short.csv", TRIANGLE[:2]))
    _refused(["check", "--positions", remaining, "--targets", short], capsys,
             "'--targets' option of usnet-opt check", "3 targets", "it holds 2 targets")
    nan = tmp_path / "nan.csv"
    nan.write_text("x,y,z\n0,0,0\n1,nan,0\n2,2,2\n")
    _refused(["check", "--positions", remaining, "--targets", str(nan)], capsys, "Line 3", "finite")
    _refused(["check", "--positions", remaining, "--targets", remaining, "--exact-time-limit", "-1"], capsys,
             "'--exact-time-limit' option of usnet-opt check", ">= 1")
    _refused(["check", "--positions", remaining, "--targets", remaining, "--link-model", "wifi"], capsys, "'--link-model'")
    assert load_positions(remaining).shape == (3, 3)  # nothing was written over


def test_help_lists_the_exit_statuses(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["check", "--help"])
    out = capsys.readouterr().out
    assert stop.value.code == 0
    assert "1    the plan is not connected" in out and "--exact-time-limit" in out and "--targets" in out
