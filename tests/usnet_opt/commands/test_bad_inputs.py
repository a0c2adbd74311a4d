"""Bad and odd inputs of every command (issue 32): exit status 2 and one line that names the
option and what was expected, in the command's words (never a traceback or an internal function);
and the odd inputs that are fine (a spreadsheet's CSV) are accepted."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from usnet_opt.cli import main
from usnet_opt.swarm import save_positions

#: Words of the Python API that a command's message must not show.
INTERNAL_WORDS = ("Traceback", "lower_bounds", "solve_misocp", "GCNSettings", "with_changes", "load_positions(",
                  "parameter of", "__init__")

#: Three UAVs 300 m apart, not connected.
TRIANGLE = np.array([[0.0, 0, 0], [300, 0, 0], [0, 300, 0]])


def _run(argv, capsys):
    status = main([str(part) for part in argv])
    return status, capsys.readouterr()


def _refused(argv, capsys, *words):
    """``usnet-opt argv`` exits 2 with one line in the command's words holding ``words``; returns it."""
    status, captured = _run(argv, capsys)
    assert status == 2, captured
    err = captured.err
    assert err.startswith(f"usnet-opt {argv[0]}: error: ") and err.count("\n") == 1, err
    for word in INTERNAL_WORDS:
        assert word not in err, (word, err)
    for word in words:
        assert word in err, (word, err)
    return err


@pytest.fixture
def triangle(tmp_path):
    return save_positions(tmp_path / "triangle.csv", TRIANGLE)


# ------------------------------------------------------------------------------ seeds


SEEDED = {
    "swarm": ["swarm", "--n", "5", "--out", "{tmp}/s.csv"],
    "simulate": ["simulate", "--positions", "{positions}", "--destroy", "1", "--method", "cen"],
    "plan": ["plan", "--positions", "{positions}", "--method", "cen"],
    "bound": ["bound", "--positions", "{positions}"],
    "check": ["check", "--positions", "{positions}", "--targets", "{positions}"],
    "verify": ["verify", "--only", "link-range-120m", "--out", "{tmp}/claims.json"],
    "meta-train": ["meta-train", "--n-min", "2", "--n-max", "2", "--episodes", "1", "--out", "{tmp}/meta"],
}


@pytest.mark.parametrize("seed", ["-1", str(2**32)])
@pytest.mark.parametrize("command", sorted(SEEDED))
def test_every_seed_outside_its_range_is_refused_before_any_work(command, seed, triangle, tmp_path, capsys):
    argv = [part.format(tmp=tmp_path, positions=triangle) for part in SEEDED[command]] + ["--seed", seed]
    _refused(argv, capsys, f"The '--seed' option of usnet-opt {command} must be an integer in [0, 4294967295]",
             f"Got {seed} instead")
    assert sorted(path.name for path in tmp_path.iterdir()) == ["triangle.csv"]  # nothing was written


def test_the_report_sample_seed_has_the_same_range(capsys):
    _refused(["report", "--estimate", "--sample-seed", "-1"], capsys,
             "The '--sample-seed' option of usnet-opt report must be an integer in [0, 4294967295]")


def test_the_largest_seed_is_accepted(triangle, capsys):
    status, captured = _run(["bound", "--positions", triangle, "--seed", str(2**32 - 1), "--json"], capsys)
    assert status == 0 and json.loads(captured.out)["n"] == 3


# ------------------------------------------------------------------------------ positions files


@pytest.mark.parametrize("value", ["1e308", "1.5e154", "-2e9"])
def test_coordinates_beyond_the_bound_are_refused_with_it(value, tmp_path, capsys):
    path = tmp_path / "far.csv"
    path.write_text(f"x,y,z\n0,0,0\n{value},0,0\n5,5,5\n")
    for argv in (["bound"], ["plan", "--method", "misocp"], ["check", "--targets", path]):
        _refused([*argv, "--positions", path], capsys, "Line 3 of the positions file", "(--positions)",
                 "coordinates of at most 1,000,000,000 m in absolute value", f"Got {value!r} instead")


def test_npy_coordinates_beyond_the_bound_are_refused(tmp_path, capsys):
    path = tmp_path / "far.npy"
    np.save(path, np.array([[0.0, 0, 0], [0, 0, 3e12]]))
    _refused(["bound", "--positions", path], capsys, "coordinates of at most 1,000,000,000 m", "array row 1")


def test_a_swarm_far_from_the_origin_but_inside_the_bound_is_planned(tmp_path, capsys):
    # UTM-like northings: the bound leaves every Earth-fixed frame inside it.
    path = save_positions(tmp_path / "utm.csv", TRIANGLE + [4.5e5, 9.9e6, 0.0])
    near = save_positions(tmp_path / "near.csv", TRIANGLE)
    bounds = []
    for positions in (path, near):
        status, captured = _run(["bound", "--positions", positions, "--json"], capsys)
        assert status == 0
        bounds.append(json.loads(captured.out)["lower_bound"])
    assert bounds[0] == pytest.approx(bounds[1], rel=1e-9) and bounds[0] > 0


def test_one_uav_is_refused_plainly(tmp_path, capsys):
    one = save_positions(tmp_path / "one.csv", TRIANGLE[:1])
    for argv in (["check", "--targets", one], ["bound"], ["plan", "--method", "misocp"], ["plan", "--method", "crmgc"]):
        _refused([*argv, "--positions", one], capsys, "The positions file", "(--positions) must hold at least 2 UAVs",
                 "Got 1 UAV instead")


def test_target_file_errors_call_it_the_targets_file(triangle, tmp_path, capsys):
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    _refused(["check", "--positions", triangle, "--targets", empty], capsys,
             "The targets file", "(--targets) must start with the header 'x,y,z'")
    err = _refused(["check", "--positions", triangle, "--targets", tmp_path / "missing.csv"], capsys,
                   "The targets file", "(--targets) does not exist")
    assert "positions file" not in err


def test_a_spreadsheet_csv_with_a_byte_order_mark_and_crlf_is_read(tmp_path, capsys):
    path = tmp_path / "excel.csv"
    path.write_bytes(b"\xef\xbb\xbfx,y,z\r\n0,0,0\r\n300,0,0\r\n0,300,0\r\n")
    status, captured = _run(["bound", "--positions", path, "--json"], capsys)
    assert status == 0 and json.loads(captured.out)["n"] == 3


# ------------------------------------------------------------------------------ other input files


def test_a_scenario_file_given_to_scenario_names_the_option_that_reads_files(triangle, tmp_path, capsys):
    path = tmp_path / "mine.json"
    path.write_text("{}")
    for given in (str(path), "absent.json"):
        _refused(["simulate", "--positions", triangle, "--scenario", given, "--method", "cen"], capsys,
                 "The '--scenario' option of usnet-opt simulate must be a shipped scenario's name", "--scenario-file FILE")


def test_an_empty_scenario_file_is_refused_with_its_layout(triangle, tmp_path, capsys):
    for name, content, words in [
        ("empty.json", " \n", ("Got an empty file instead",)),
        ("list.json", "[]", ("Got a JSON list instead",)),
        ("broken.json", "{\"scenarios\": [", ("is not JSON", "line 1")),
    ]:
        path = tmp_path / name
        path.write_text(content)
        err = _refused(["simulate", "--positions", triangle, "--scenario-file", path, "--method", "cen"], capsys,
                       f"The scenario file {str(path)!r} must hold a JSON object {{\"scenarios\": [", *words)
        assert content.strip() or "Expecting value" not in err  # the JSON decoder's words for an empty file


@pytest.mark.parametrize("content", ["", "\n  \n", "[]"])
def test_an_empty_destroy_indices_file_is_refused(content, triangle, tmp_path, capsys):
    path = tmp_path / "indices.txt"
    path.write_text(content)
    _refused(["simulate", "--positions", triangle, "--destroy-indices", path, "--method", "cen"], capsys,
             "(--destroy-indices) must list at least one UAV to destroy", "--destroy 0 destroys none")


# ------------------------------------------------------------------------------ output paths


def test_an_output_in_a_missing_folder_is_refused_before_any_work(triangle, tmp_path, capsys):
    missing = tmp_path / "no-such-folder"
    for argv, option in [
        (["plan", "--positions", triangle, "--method", "cen", "--out", missing / "t.csv"], "--out"),
        (["swarm", "--n", "5", "--out", missing / "s.csv"], "--out"),
        (["simulate", "--positions", triangle, "--destroy", "1", "--method", "cen",
          "--out-remaining", missing / "sub" / "r.csv"], "--out-remaining"),
        (["verify", "--only", "link-range-120m", "--out", missing / "claims.json"], "--out"),
        (["report", "--no-pdf", "--out", tmp_path / "r", "--store", missing / "s.sqlite"], "--store"),
    ]:
        _refused(argv, capsys, f"The '{option}' option of usnet-opt {argv[0]}", "does not exist (create it first)")
    assert not missing.exists() and not (tmp_path / "r").exists()


# ------------------------------------------------------------------------------ methods and limits


@pytest.mark.parametrize("method", ["crmgcm", "cen", "gco"])
def test_a_time_limit_for_a_method_without_one_is_refused(method, triangle, capsys):
    _refused(["plan", "--positions", triangle, "--method", method, "--time-limit", "5"], capsys,
             "The '--time-limit' option of usnet-opt plan must be given only with a method that takes a time limit",
             f"method {method!r} has none")


def test_an_unknown_option_of_a_method_speaks_of_the_method(triangle, capsys):
    _refused(["plan", "--positions", triangle, "--method", "hero", "--option", "speed_up=2"], capsys,
             "method 'hero' has no option 'speed_up'")
    _refused(["plan", "--positions", triangle, "--method", "cen", "--option", "x=1"], capsys,
             "method 'cen' has no option 'x'")


def test_gco_reconnects_two_uavs_5_km_apart_at_once(tmp_path, capsys):
    # At epsilon = 1 the GCO swaps the two UAVs for ever; it ran 10,000 steps (7 s) and reported
    # them not connected with J_s 0. The planner now contracts at the authors' epsilon = 0.99.
    path = save_positions(tmp_path / "apart.csv", np.array([[0.0, 0, 0], [5000.0, 0, 0]]))
    status, captured = _run(["plan", "--positions", path, "--method", "gco", "--json"], capsys)
    plan = json.loads(captured.out)
    assert status == 0 and plan["connected"] is True
    assert 2440.0 <= plan["J_s_m"] < 2600.0  # the optimum is (5000 - 120) / 2
    assert plan["info"]["gco_oscillated"] is True and plan["info"]["epsilon_used"] == 0.99


# ------------------------------------------------------------------------------ output closed early


def test_output_closed_early_is_not_a_traceback(triangle):
    process = subprocess.Popen(
        [sys.executable, "-m", "usnet_opt.cli", "bound", "--positions", str(triangle)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env={**os.environ, "OMP_NUM_THREADS": "1"},
    )
    process.stdout.close()  # before the command writes: its first write meets a closed pipe
    err = process.stderr.read().decode()
    assert process.wait(timeout=120) == 141
    assert "Traceback" not in err and "BrokenPipeError" not in err


# ------------------------------------------------------------------------------ found by trying odd inputs


@pytest.mark.parametrize("box", [["inf", "10", "10"], ["1e300", "1e300", "1e300"], ["0", "10", "10"]])
def test_a_swarm_box_must_be_finite_and_inside_the_coordinate_bound(box, tmp_path, capsys):
    _refused(["swarm", "--n", "3", "--box", *box, "--out", tmp_path / "s.csv"], capsys,
             "The '--box' option of usnet-opt swarm must be three positive lengths of at most 1,000,000,000 m")


def test_a_swarm_that_cannot_connect_is_refused_in_the_commands_words(tmp_path, capsys):
    _refused(["swarm", "--n", "5", "--box", "1", "1", "1", "--link-model", "threshold:0.001", "--out",
              tmp_path / "s.csv"], capsys, "No connected swarm of 5 UAVs in a box of 1 x 1 x 1 m with link range 0.001 m",
             "--seed 0", "--method joined")


def test_a_complex_npy_is_refused_not_cast(tmp_path, capsys):
    path = tmp_path / "complex.npy"
    np.save(path, TRIANGLE.astype(complex) + 1j)
    _refused(["bound", "--positions", path], capsys, "must hold a real numeric array of shape (n, 3)", "complex128")


def test_usage_errors_are_one_line(triangle, capsys):
    with pytest.raises(SystemExit) as stop:
        main(["plan", "--positions", str(triangle), "--method", "cen", "--option"])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and err.count("\n") == 1 and "usage:" not in err
    assert err == "usnet-opt plan: error: argument --option: expected one argument (see usnet-opt plan --help)\n"


def test_a_diverging_gco_is_refused_with_the_range_of_epsilon(tmp_path, capsys):
    apart = save_positions(tmp_path / "apart.csv", np.array([[0.0, 0, 0], [5000.0, 0, 0]]))
    _refused(["plan", "--positions", apart, "--method", "gco", "--option", "epsilon=3"], capsys,
             "The GCO diverged at epsilon = 3", "epsilon must be in (0, 1]")


def test_unknown_scip_parameters_are_refused_in_the_options_words(triangle, capsys):
    pytest.importorskip("pyscipopt")
    _refused(["plan", "--positions", triangle, "--method", "misocp", "--option", 'scip_params={"no/such": 1}'], capsys,
             "The '--option' option of usnet-opt plan must be a value of 'scip_params' that method 'misocp' accepts")


@pytest.mark.parametrize(("event", "words"), [
    ({"step": -5, "destroy": 3}, "must give the 'step' of event 1 of scenario 'a' as an integer >= 0. Got -5"),
    ({"step": 5, "destroy": -3}, "the 'destroy' count of event 1 of scenario 'a' as an integer >= 0. Got -3"),
    ({"step": 5, "destroy": 2.7}, "the 'destroy' count of event 1 of scenario 'a' as an integer >= 0. Got 2.7"),
    ({"step": 100000, "destroy": 3}, "must time event 1 of scenario 'a' within its horizon of 450 steps"),
    ({"step": 5, "indices": [1, 1]}, "must list each UAV of event 1 of scenario 'a' once. Got [1] more than once"),
])
def test_scenario_file_events_are_checked(event, words, triangle, tmp_path, capsys):
    path = tmp_path / "scenario.json"
    path.write_text(json.dumps({"scenarios": [{"name": "a", "events": [event]}]}))
    _refused(["simulate", "--positions", triangle, "--scenario-file", path, "--method", "cen"], capsys, words)


def test_a_scenario_file_horizon_is_checked(triangle, tmp_path, capsys):
    path = tmp_path / "scenario.json"
    path.write_text(json.dumps({"horizon_steps": -3, "scenarios": [{"name": "a", "events": []}]}))
    _refused(["simulate", "--positions", triangle, "--scenario-file", path, "--method", "cen"], capsys,
             "must give 'horizon_steps' as an integer >= 1. Got -3 instead")


@pytest.mark.parametrize(("content", "shown"), [("1.5\n", "'1.5'"), ("1e3", "'1e3'"), ("[true]", "True"), ("{}", "'{}'")])
def test_destroy_indices_that_are_not_integers_name_the_entry(content, shown, triangle, tmp_path, capsys):
    path = tmp_path / "indices.txt"
    path.write_text(content)
    err = _refused(["simulate", "--positions", triangle, "--destroy-indices", path, "--method", "cen"], capsys,
                   "(--destroy-indices) must hold integers", f"Got {shown} instead")
    assert "int()" not in err and "literal" not in err
