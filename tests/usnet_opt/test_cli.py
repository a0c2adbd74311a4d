"""Tests of the ``usnet-opt`` command line (swarm, simulate, plan)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from usnet_opt.cli import main
from usnet_opt.swarm import load_positions, save_positions


def _run(argv, capsys):
    status = main(argv)
    return status, capsys.readouterr()


def test_help_lists_the_commands(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    for command in ("swarm", "simulate", "plan"):
        assert command in out


def test_swarm_then_simulate_json(tmp_path, capsys):
    swarm_file = tmp_path / "swarm.csv"
    status, _ = _run(["swarm", "--n", "200", "--seed", "2", "--out", str(swarm_file)], capsys)
    assert status == 0 and load_positions(swarm_file).shape == (200, 3)
    status, captured = _run(
        ["simulate", "--positions", str(swarm_file), "--destroy", "100", "--breaking", "--method", "cen", "--seed", "1", "--json"],
        capsys,
    )
    payload = json.loads(captured.out)
    assert status == 0
    assert payload["healed"] is True and payload["J_s_steps"] > 0 and payload["clusters_at_end"] == 1
    assert {"J_s_m", "wall_time_s", "steps_to_connect"} <= set(payload)


def test_simulate_scenario_prints_jc(tmp_path, capsys):
    swarm_file = tmp_path / "swarm.npy"
    save_positions(swarm_file, np.random.default_rng(0).uniform(0, 1, (200, 3)) * [1000, 1000, 100])
    status, captured = _run(
        ["simulate", "--positions", str(swarm_file), "--scenario", "general-01", "--method", "cen", "--json"], capsys
    )
    payload = json.loads(captured.out)
    assert status == 0 and 0.0 <= payload["J_c"] <= 1.0 and payload["scenario"] == "general-01"
    assert len(payload["clusters_per_step"]) == 451


def test_plan_writes_targets_and_reports(tmp_path, capsys):
    remaining = tmp_path / "remaining.csv"
    save_positions(remaining, np.array([[0, 0, 0], [300, 0, 0], [0, 300, 0.0]]))
    out = tmp_path / "targets.csv"
    status, captured = _run(["plan", "--positions", str(remaining), "--method", "gco", "--json", "--out", str(out)], capsys)
    payload = json.loads(captured.out)
    assert status == 0 and payload["connected"] is True
    targets = load_positions(out)
    moved = np.linalg.norm(targets - load_positions(remaining), axis=1).max()
    assert payload["max_displacement_m"] == pytest.approx(moved)


def test_bad_file_gives_a_clear_error_and_status_2(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b,c\n1,2,3\n")
    status, captured = _run(["plan", "--positions", str(bad), "--method", "gco"], capsys)
    assert status == 2 and "header 'x,y,z'" in captured.err


def test_console_script_runs():
    completed = subprocess.run([sys.executable, "-m", "usnet_opt.cli", "--version"], capture_output=True, text=True)
    assert completed.returncode == 0 and "usnet-opt" in completed.stdout
