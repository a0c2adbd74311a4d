"""Tests of the ``usnet-opt`` command line (swarm, simulate, plan)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from usnet_opt.cli import main
from usnet_opt.errors import InvalidParameterError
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
    assert payload["healed"] is True and payload["steps_to_connect"] > 0 and payload["clusters_at_end"] == 1
    assert {"displacement_at_connection_m", "wall_time_s", "steps_to_connect"} <= set(payload)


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
    assert payload["J_s_m"] == pytest.approx(moved)


def test_bad_file_gives_a_clear_error_and_status_2(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b,c\n1,2,3\n")
    status, captured = _run(["plan", "--positions", str(bad), "--method", "gco"], capsys)
    assert status == 2 and "header 'x,y,z'" in captured.err


def test_console_script_runs():
    completed = subprocess.run([sys.executable, "-m", "usnet_opt.cli", "--version"], capture_output=True, text=True)
    assert completed.returncode == 0 and "usnet-opt" in completed.stdout


# ------------------------------------------------------------------ bad input, as a new user tries it


def _swarm10(tmp_path):
    path = tmp_path / "s10.csv"
    save_positions(path, np.random.default_rng(0).uniform(0, 1, (10, 3)) * [100, 100, 10])
    return path


def _refused(argv, capsys, *words):
    """Run ``usnet-opt argv``: exit status 2, one clean error line holding ``words``."""
    status, captured = _run(argv, capsys)
    assert status == 2, captured
    assert "Traceback" not in captured.err and captured.err.startswith(f"usnet-opt {argv[0]}: error: ")
    for word in words:
        assert word in captured.err, (word, captured.err)
    return captured.err


def _unwritable_file(tmp_path):
    """A path no one can write, even root: its parent is a file."""
    blocker = tmp_path / "blocker.txt"
    blocker.write_text("a file, not a folder")
    return blocker / "x"


@pytest.mark.parametrize(
    "argv, suffix",
    [
        (["swarm", "--n", "5", "--box", "50", "50", "5", "--out"], ".csv"),
        (["plan", "--method", "cen", "--out"], ".csv"),
        (["report", "--no-pdf", "--only", "fig11", "--out"], ""),
        (["meta-train", "--n-min", "2", "--n-max", "2", "--episodes", "1", "--out"], ""),
        (["verify", "--only", "link-range-120m", "--out"], ".json"),
    ],
)
def test_an_unwritable_out_is_refused_before_any_work(argv, suffix, tmp_path, capsys, monkeypatch):
    import usnet_opt.cli as cli

    def no_work(args):
        raise AssertionError("the command ran although its --out cannot be written")

    real_parser = cli.build_parser

    def parser_without_work():
        parser = real_parser()
        for action in parser._subparsers._group_actions[0].choices.values():
            action.set_defaults(func=no_work)
        return parser

    monkeypatch.setattr(cli, "build_parser", parser_without_work)
    out = str(_unwritable_file(tmp_path)) + suffix
    if argv[0] == "plan":
        argv = [*argv[:1], "--positions", str(_swarm10(tmp_path)), *argv[1:]]
    _refused([*argv, out], capsys, f"The '--out' option of usnet-opt {argv[0]} must be a", "can be written",
             f"Got {out!r} instead", "is a file, not a folder")
    assert not (tmp_path / "blocker.txt").is_dir()


def test_report_store_and_read_only_folders_are_refused(tmp_path, capsys):
    import os

    blocked = _unwritable_file(tmp_path)
    _refused(["report", "--no-pdf", "--out", str(tmp_path / "r"), "--store", str(blocked / "s.sqlite")], capsys,
             "The '--store' option of usnet-opt report", "is a file, not a folder")
    assert not (tmp_path / "r").exists()  # nothing was started
    if os.geteuid() != 0:  # root writes into read-only folders
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o500)
        try:
            _refused(["swarm", "--n", "5", "--out", str(locked / "s.csv")], capsys, "no file can be created in")
        finally:
            locked.chmod(0o700)


def test_output_checks_leave_nothing_behind_and_accept_new_folders(tmp_path):
    from usnet_opt.commands._common import check_output_path

    # A file in a missing folder is refused (issue 32); in a folder the command creates, accepted.
    with pytest.raises(InvalidParameterError, match="its folder .* does not exist"):
        check_output_path(tmp_path / "a" / "b" / "x.csv", option="--out", command="swarm")
    assert check_output_path(tmp_path / "a" / "x.csv", option="--store", command="report",
                             creates=[tmp_path / "a"]) == tmp_path / "a" / "x.csv"
    assert check_output_path(tmp_path / "new", option="--out", command="report", kind="folder") == tmp_path / "new"
    existing = tmp_path / "old.csv"
    existing.write_text("keep")
    check_output_path(existing, option="--out", command="swarm", suffixes=(".csv",))
    assert existing.read_text() == "keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.csv"]
    with pytest.raises(InvalidParameterError, match="is a folder"):
        check_output_path(tmp_path, option="--out", command="plan")


def test_a_swarm_too_large_for_memory_is_refused_at_once(tmp_path, capsys):
    # 10^10 UAVs at the paper's density need terabytes: refused on any machine, before any draw.
    err = _refused(["swarm", "--n", "10000000000", "--out", str(tmp_path / "big.csv")], capsys,
                   "The '--n' option of usnet-opt swarm must be small enough for the available memory",
                   "Got 10000000000 instead", "needs about", "GB are available")
    assert not (tmp_path / "big.csv").exists() and "generate_connected_swarm" not in err


def test_a_swarm_under_a_memory_limit_is_refused_on_the_estimate(tmp_path):
    import os
    import resource

    def limit():  # 3 GB of address space, as `ulimit -v 3000000`
        resource.setrlimit(resource.RLIMIT_AS, (3 * 10**9, 3 * 10**9))

    completed = subprocess.run(
        # The paper's box, not the paper-density default: 100,000 UAVs in 1000 x 1000 x 100 m need 18 GB.
        [sys.executable, "-m", "usnet_opt.cli", "swarm", "--n", "100000", "--box", "1000", "1000", "100",
         "--out", str(tmp_path / "s.csv")],
        capture_output=True, text=True, timeout=120, preexec_fn=limit,
        env={**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"},
    )
    # Refused on the memory estimate (18 GB named), before any draw: a draw under this limit
    # would end in a MemoryError and another message.
    assert completed.returncode == 2 and "Traceback" not in completed.stderr
    assert "'--n' option of usnet-opt swarm" in completed.stderr and "18." in completed.stderr


def test_running_out_of_memory_is_a_clean_error(tmp_path, capsys, monkeypatch):
    import usnet_opt.swarm as swarm_module

    def exhausted(*args, **kwargs):
        raise MemoryError("Unable to allocate 4.7 GiB")

    monkeypatch.setattr(swarm_module, "generate_connected_swarm", exhausted)
    _refused(["swarm", "--n", "50", "--out", str(tmp_path / "s.csv")], capsys, "out of memory", "4.7 GiB", "fewer UAVs")


def test_a_header_only_csv_is_refused(tmp_path, capsys):
    empty = tmp_path / "empty.csv"
    empty.write_text("x,y,z\n")
    for argv, fewest in ((["plan", "--method", "cen"], "2 UAVs"), (["simulate", "--method", "cen", "--destroy", "0"], "1 UAV"),
                         (["bound"], "2 UAVs")):
        _refused([*argv, "--positions", str(empty)], capsys, f"must hold at least {fewest}. Got 0 UAVs instead")


def test_duplicate_and_outside_destroy_indices_are_refused(tmp_path, capsys):
    swarm = _swarm10(tmp_path)
    for content, words in [
        ("[1, 1, 2]", ("(--destroy-indices) must list each UAV once", "Got [1] more than once")),
        ("1\n2\n2\n", ("must list each UAV once",)),
        ("[3, 10]", ("must hold indices in [0, 9]", "Got [10] instead")),
        ("[1.5]", ("must hold integers",)),
    ]:
        indices = tmp_path / "indices.txt"
        indices.write_text(content)
        _refused(["simulate", "--positions", str(swarm), "--destroy-indices", str(indices), "--method", "cen"],
                 capsys, *words)


def test_out_must_end_in_csv_or_npy(tmp_path, capsys):
    _refused(["swarm", "--n", "5", "--out", str(tmp_path / "s.txt")], capsys,
             "The '--out' option of usnet-opt swarm must be a file name ending in .csv or .npy")
    _refused(["plan", "--positions", str(_swarm10(tmp_path)), "--method", "cen", "--out", str(tmp_path / "t.json")],
             capsys, "'--out' option of usnet-opt plan", ".csv or .npy")
    assert not (tmp_path / "s.txt").exists() and not (tmp_path / "t.json").exists()


def test_a_general_ued_larger_than_the_swarm_is_refused(tmp_path, capsys):
    _refused(["simulate", "--positions", str(_swarm10(tmp_path)), "--scenario", "general-01", "--method", "cen"],
             capsys, "The '--scenario' option of usnet-opt simulate", "general-01 destroys 95 UAVs",
             "has 10", "at least 97 UAVs")


def test_a_garbage_npy_is_not_reported_as_pickled_data(tmp_path, capsys):
    garbage = tmp_path / "g.npy"
    garbage.write_text("garbage\n")
    err = _refused(["plan", "--positions", str(garbage), "--method", "cen"], capsys, "is not a valid .npy array file")
    assert "pickle" not in err


def test_messages_name_the_options_not_the_functions(tmp_path, capsys):
    swarm = str(_swarm10(tmp_path))
    for argv, words, internal in [
        (["simulate", "--positions", swarm, "--destroy", "20", "--method", "cen"],
         ("The '--destroy' option of usnet-opt simulate must be an integer in [0, 9]", "Got 20"), "destroy_random"),
        (["simulate", "--positions", swarm, "--destroy", "9", "--breaking", "--method", "cen"],
         ("'--destroy' option", "with --breaking"), "destroy_breaking"),
        (["plan", "--positions", swarm, "--method", "crmgc", "--option", "nosuch=1"],
         ("The '--option' option of usnet-opt plan", "KEY that method 'crmgc' accepts", "Got 'nosuch=1'"),
         "with_changes"),
        (["plan", "--positions", swarm, "--method", "crmgc", "--option", "width=-1"],
         ("'--option' option", "'width'", "an integer >= 1", "Got 'width=-1'"), "GCNSettings"),
        (["plan", "--positions", swarm, "--method", "crmgc", "--option", "width"], ("'--option' option", "KEY=VALUE"),
         "usnet-opt plan: error: The 'option' parameter"),
        (["plan", "--positions", swarm, "--method", "nosuch"], ("The '--method' option of usnet-opt plan", "'cen'"),
         "'method' parameter"),
        (["plan", "--positions", swarm, "--method", "cen", "--link-model", "bogus"], ("'--link-model' option",),
         "link_model_from_name"),
        (["simulate", "--positions", swarm, "--scenario", "nope", "--method", "cen"], ("'--scenario' option",),
         "scenario_by_name"),
        (["simulate", "--positions", swarm, "--destroy", "1", "--horizon", "0", "--method", "cen"],
         ("'--horizon' option", "an integer >= 1"), "parameter of simulate"),
        (["swarm", "--n", "0", "--out", str(tmp_path / "z.csv")], ("'--n' option", "an integer >= 1"),
         "generate_connected_swarm"),
        (["meta-train", "--width", "0", "--out", str(tmp_path / "m")], ("'--width' option of usnet-opt meta-train",),
         "GCNSettings"),
        (["verify", "--only", "nosuch", "--out", str(tmp_path / "c.json")], ("'--only' option of usnet-opt verify",),
         "run_ledger"),
    ]:
        err = _refused(argv, capsys, *words)
        assert internal not in err, err


def test_file_problems_speak_of_the_files_line_numbers(tmp_path, capsys):
    nan = tmp_path / "nan.csv"
    nan.write_text("x,y,z\n1,2,3\n4,nan,6\n")
    short = tmp_path / "short.csv"
    short.write_text("x,y,z\n\n1,2\n")
    _refused(["plan", "--positions", str(nan), "--method", "cen"], capsys, "Line 3 of the positions file", "'nan'")
    _refused(["plan", "--positions", str(short), "--method", "cen"], capsys, "Line 3 of the positions file",
             "must have 3 values. Got 2")


def test_every_help_has_an_example_and_the_exit_statuses(capsys):
    from usnet_opt.cli import build_parser

    commands = build_parser()._subparsers._group_actions[0].choices
    assert {"swarm", "simulate", "plan", "bound", "meta-train", "verify", "report"} <= set(commands)
    for name in commands:
        with pytest.raises(SystemExit) as stop:
            main([name, "--help"])
        assert stop.value.code == 0
        text = capsys.readouterr().out
        assert "examples:\n  usnet-opt " in text, name
        assert "exit status:" in text and "\n  0    success" in text and "\n  2    bad input" in text, name
    main_help = subprocess.run([sys.executable, "-m", "usnet_opt.cli", "plan", "--help"], capture_output=True, text=True)
    assert "1    the plan is not connected" in main_help.stdout


def test_simulate_writes_the_remaining_positions_for_plan(tmp_path, capsys):
    swarm = _swarm10(tmp_path)
    indices = tmp_path / "i.json"
    indices.write_text("[0, 4, 7]")
    remaining = tmp_path / "remaining.npy"
    status, captured = _run(["simulate", "--positions", str(swarm), "--destroy-indices", str(indices), "--method", "cen",
                             "--out-remaining", str(remaining), "--json"], capsys)
    assert status == 0 and json.loads(captured.out)["out_remaining"] == str(remaining)
    keep = [i for i in range(10) if i not in (0, 4, 7)]
    assert np.array_equal(load_positions(remaining), load_positions(swarm)[keep])
    status, captured = _run(["plan", "--positions", str(remaining), "--method", "gco", "--json"], capsys)
    assert status == 0 and json.loads(captured.out)["n"] == 7
    _refused(["simulate", "--positions", str(swarm), "--scenario", "general-01", "--method", "cen",
              "--out-remaining", str(tmp_path / "r.csv")], capsys, "'--out-remaining' option", "one-off UED")


def test_simulate_shows_its_steps_and_keeps_json_clean(tmp_path, capsys, monkeypatch):
    import usnet_opt.commands.simulate as simulate_command

    class Counter:
        def __init__(self, total, **kwargs):
            self.total, self.count, self.closed, self.enabled = total, 0, False, kwargs["enabled"]

        def update(self, steps):
            self.count += steps

        def close(self):
            self.closed = True

    bars = []
    monkeypatch.setattr(simulate_command, "step_progress", lambda total, **kw: bars.append(Counter(total, **kw)) or bars[-1])
    argv = ["simulate", "--positions", str(_swarm10(tmp_path)), "--destroy", "3", "--method", "cen", "--json",
            "--horizon", "40"]
    status, captured = _run(argv, capsys)
    assert status == 0 and json.loads(captured.out)["horizon"] == 40
    assert (bars[0].total, bars[0].count, bars[0].closed, bars[0].enabled) == (40, 40, True, True)
    _run([*argv, "--no-progress"], capsys)
    assert bars[1].enabled is False
