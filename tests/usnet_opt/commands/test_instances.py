"""``--instance-set NAME --destroyed D --case K`` and ``--speed V`` of simulate, bound and check
(usnet_opt/commands/_instances.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from usnet_opt.cli import main
from usnet_opt.sim.instance_sets import instance_set
from usnet_opt.swarm import load_positions, save_positions


def _run(argv, capsys):
    status = main(argv)
    return status, capsys.readouterr()


def test_simulate_flies_the_benchmarks_case_and_logs_its_step(capsys, tmp_path):
    out = tmp_path / "remaining.csv"
    status, captured = _run(["simulate", "--instance-set", "morphica-n50", "--destroyed", "25", "--case", "2",
                             "--method", "cen", "--json", "--no-progress", "--out-remaining", str(out)], capsys)
    payload = json.loads(captured.out)
    benchmark = instance_set("morphica-n50")
    case = benchmark.case(25, 2)
    assert status == 0 and payload["instance"]["seed_index"] == case.seed_index
    assert payload["instance"]["destroyed_sha256"] == case.destroyed_sha256
    assert payload["horizon"] == benchmark.horizon == 400
    assert payload["instance"]["benchmark_step"] == payload["steps_to_connect"] - 1
    assert np.array_equal(load_positions(str(out)), benchmark.remaining(case))


@pytest.mark.parametrize("argv, words", [
    (["--instance-set", "morphica-n2000", "--destroyed", "50"], "--instance-set"),
    (["--instance-set", "morphica-n1000", "--destroyed", "55"], "--destroyed"),
    (["--instance-set", "morphica-n1000", "--destroyed", "50", "--case", "50"], "--case"),
    (["--instance-set", "morphica-n1000", "--destroyed", "50", "--destroy", "3"], "replaces --positions"),
    (["--destroyed", "50", "--positions", "swarm.csv", "--destroy", "3"], "needs --instance-set"),
    (["--positions", "swarm.csv"], "needs one destruction"),
])
def test_simulate_refuses_bad_instance_options_with_exit_2(argv, words, capsys):
    status, captured = _run(["simulate", *argv, "--method", "cen"], capsys)
    assert status == 2 and words in captured.err and "Traceback" not in captured.err


def test_bound_prints_the_recovery_bracket_of_a_case(capsys):
    status, captured = _run(["bound", "--instance-set", "morphica-n50", "--destroyed", "25", "--case", "0",
                             "--speed", "2", "--json"], capsys)
    payload = json.loads(captured.out)
    assert status == 0
    assert payload["earliest_recovery_step"] == math.ceil(payload["lower_bound"] / 2 - 1e-9)
    assert payload["latest_recovery_step"] == math.ceil(payload["plan_J_s_m"] / 2 - 1e-9)
    assert payload["plan_J_s_m"] >= payload["lower_bound"] - 1e-9


def test_check_prints_the_bracket_and_refuses_a_bad_speed(capsys, tmp_path):
    positions = np.array([[0.0, 0, 0], [200, 0, 0], [400, 0, 0]])
    targets = np.array([[80.0, 0, 0], [200, 0, 0], [320, 0, 0]])  # the optimum: 80 m
    save_positions(tmp_path / "p.csv", positions)
    save_positions(tmp_path / "t.csv", targets)
    status, captured = _run(["check", "--positions", str(tmp_path / "p.csv"), "--targets", str(tmp_path / "t.csv"),
                             "--speed", "1", "--json"], capsys)
    recovery = json.loads(captured.out)["recovery"]
    assert status == 0 and (recovery["earliest_recovery_step"], recovery["latest_recovery_step"]) == (80, 80)
    status, captured = _run(["check", "--positions", str(tmp_path / "p.csv"), "--targets", str(tmp_path / "t.csv"),
                             "--speed", "nan"], capsys)
    assert status == 2 and "--speed" in captured.err


def test_the_parsers_name_every_instance_set_without_importing_the_instance_sets():
    # The parsers list the names from a constant, so that --help and a refused option do not
    # pay the instance sets' imports; the constant must stay the registry's names.
    import subprocess
    import sys

    from usnet_opt.commands._instances import INSTANCE_SET_NAMES
    from usnet_opt.sim.instance_sets import INSTANCE_SETS

    assert INSTANCE_SET_NAMES == tuple(sorted(INSTANCE_SETS))
    script = "import sys\nfrom usnet_opt.cli import build_parser\nbuild_parser()\nprint('usnet_opt.sim.instance_sets' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True)
    assert done.stdout.strip() == "False"
