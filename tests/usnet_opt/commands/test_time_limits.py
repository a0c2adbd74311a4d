"""``--time-limit`` of ``plan`` and ``--exact-time-limit`` of ``check`` are the command's wall time,
start-up included (issue 32): the solver gets what the start-up left of it. A stand-in clock
says how long the command has run; no wall-clock bound is asserted."""

from __future__ import annotations

import json

import numpy as np
import pytest

import usnet_opt.commands._common as common
from usnet_opt.cli import main
from usnet_opt.errors import InvalidParameterError
from usnet_opt.swarm import save_positions

#: Two UAVs 200 m apart: the MISOCP's optimum is 40 m.
TWO = np.array([[0.0, 0, 0], [200.0, 0, 0]])


@pytest.fixture
def two(tmp_path):
    return str(save_positions(tmp_path / "two.csv", TWO))


def test_the_solver_gets_what_the_start_up_left(monkeypatch):
    monkeypatch.setattr(common.COMMAND_CLOCK, "elapsed", lambda: 2.5)
    assert common.time_limit_left(3.0, "--time-limit", "plan") == pytest.approx(3.0 - 2.5 - common.END_RESERVE_S)
    # A limit spent before the solve leaves the least time: the solver still returns its first plan.
    assert common.time_limit_left(1.0, "--time-limit", "plan") == common.MIN_SOLVE_S
    assert common.time_limit_left(None, "--time-limit", "plan") is None
    for bad in (0.0, -1.0, float("nan"), float("inf"), 0.001, 0.999):
        with pytest.raises(InvalidParameterError, match=r"The '--time-limit' option of usnet-opt plan must be a finite "
                                                        r"number of seconds >= 1\. Got"):
            common.time_limit_left(bad, "--time-limit", "plan")


def test_a_limit_no_command_can_keep_is_refused_before_any_solve(two, capsys):
    # Start-up and the first certified plan take about a second: a shorter promise could only be broken.
    assert main(["plan", "--positions", two, "--method", "misocp", "--time-limit", "0.001", "--json"]) == 2
    err = capsys.readouterr().err
    assert "The '--time-limit' option of usnet-opt plan must be a finite number of seconds >= 1. Got 0.001" in err
    assert "start-up" in err and "Traceback" not in err


def test_the_clock_counts_from_main_in_python_and_from_the_process_for_the_console_script(monkeypatch):
    monkeypatch.setattr(common, "_process_age_s", lambda: 1000.0)
    clock = common._CommandClock()
    clock.start()  # usnet_opt.cli.main called from Python (a test, a notebook): from the call
    assert 0.0 <= clock.elapsed() < 1000.0
    clock.start(whole_process=True)  # the console script: the process is the command
    assert clock.elapsed() == 1000.0


@pytest.mark.solver
def test_plan_passes_the_time_left_down_to_the_solver(two, monkeypatch, capsys):
    monkeypatch.setattr(common.COMMAND_CLOCK, "elapsed", lambda: 4.0)
    assert main(["plan", "--positions", two, "--method", "misocp", "--time-limit", "10", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    left = 10.0 - 4.0 - common.END_RESERVE_S
    assert payload["time_limit_s"] == 10.0 and payload["solver_time_limit_s"] == pytest.approx(left)
    assert payload["time_before_solve_s"] == 4.0
    assert payload["solver"]["details"]["options"]["time_limit"] == pytest.approx(left)
    assert payload["J_s_m"] == pytest.approx(40.0, abs=1e-3)


def test_check_passes_the_time_left_down_to_the_exact_solve(two, monkeypatch, capsys):
    import validation.check as check_module

    given = []
    real = check_module.check_plan

    def check_plan(*args, exact_time_limit=None, **kwargs):
        given.append(exact_time_limit)
        return real(*args, exact_time_limit=None, **kwargs)

    monkeypatch.setattr(check_module, "check_plan", check_plan)
    monkeypatch.setattr(common.COMMAND_CLOCK, "elapsed", lambda: 1.5)
    main(["check", "--positions", two, "--targets", two, "--exact-time-limit", "30", "--json"])
    assert given == [pytest.approx(30.0 - 1.5 - common.END_RESERVE_S)]


def test_a_bad_exact_time_limit_names_the_option(two, capsys):
    assert main(["check", "--positions", two, "--targets", two, "--exact-time-limit", "inf"]) == 2
    assert "The '--exact-time-limit' option of usnet-opt check must be a finite number of seconds >= 1" in capsys.readouterr().err


def test_the_console_script_flushes_its_output_and_runs_the_exit_handlers(two, tmp_path):
    # It skips the interpreter's teardown of the modules (0.6 s at load 12), nothing else.
    import subprocess
    import sys

    marker = tmp_path / "exit-handler-ran"
    script = (
        "import atexit, pathlib, sys\n"
        "from usnet_opt.cli import console\n"
        f"atexit.register(lambda: pathlib.Path({str(marker)!r}).write_text('yes'))\n"
        f"sys.argv = ['usnet-opt', 'bound', '--positions', {two!r}, '--json']\n"
        "console()\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["lower_bound"] == pytest.approx(40.0, abs=1e-6)
    assert marker.read_text() == "yes"
    refused = subprocess.run([sys.executable, "-c", script.replace("'--json'", "'--seed', '-1'")],
                             capture_output=True, text=True, timeout=120)
    assert refused.returncode == 2 and "The '--seed' option of usnet-opt bound" in refused.stderr
