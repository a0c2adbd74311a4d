"""The ``usnet-opt bound`` command (usnet_opt/commands/bound.py) and ``plan`` with the solver planners."""

import json

import numpy as np
import pytest

from usnet_opt.cli import main
from usnet_opt.swarm import save_positions

from tests.solvers.conftest import KNOWN_ANSWERS


@pytest.fixture
def three_file(tmp_path):
    return str(save_positions(tmp_path / "remaining.csv", KNOWN_ANSWERS["three-collinear"][0]))


def test_bound_json(three_file, capsys):
    assert main(["bound", "--positions", three_file, "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["lower_bound"] == pytest.approx(80.0)
    assert payload["bound"] == "projection"
    assert payload["bounds"]["mst-bottleneck"] == pytest.approx(40.0)
    assert payload["n"] == 3


def test_bound_text_and_connected(tmp_path, capsys):
    path = str(save_positions(tmp_path / "c.npy", KNOWN_ANSWERS["connected"][0]))
    assert main(["bound", "--positions", path]) == 0
    out = capsys.readouterr().out
    assert "given by:          connected" in out and "0.000000 m" in out


def test_bound_bad_file(tmp_path, capsys):
    path = tmp_path / "bad.csv"
    path.write_text("x,y,z\n1,2\n")
    assert main(["bound", "--positions", str(path)]) == 2
    assert "error" in capsys.readouterr().err


@pytest.mark.solver
def test_plan_misocp_json(three_file, capsys):
    assert main(["plan", "--positions", three_file, "--method", "misocp", "--time-limit", "10", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    solver = payload["solver"]
    assert solver["status"] == "optimal" and solver["formulation"] == "misocp"
    assert solver["lower_bound_m"] == pytest.approx(80.0)
    assert solver["gap"] <= 1e-4
    assert payload["J_s_m"] == pytest.approx(80.0, abs=1e-3)
