"""``usnet-opt simulate --json`` (usnet_opt/commands/simulate.py): every key says what it holds,
in its name (units) and in ``--help`` (issue 32, point 7). A reader saw ``J_s_steps`` 215,
``J_s_m`` 215.00000000000966 and ``J_s_script`` 214 beside a plan of 451 m, with no word on
which was what."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from usnet_opt.cli import main
from usnet_opt.commands.simulate import json_keys
from usnet_opt.params import MotionParameters
from usnet_opt.sim.simulator import DEPRECATED_KEYS
from usnet_opt.swarm import save_positions


@pytest.fixture(scope="module")
def gco_run(tmp_path_factory):
    """GCO's plan flown straight after 150 of 200 UAVs are destroyed: the swarm reconnects on
    the way, before the UAVs reach their targets (311 steps against a 441 m plan)."""
    from usnet_opt.swarm import generate_connected_swarm

    swarm = tmp_path_factory.mktemp("simulate") / "swarm.csv"
    save_positions(swarm, generate_connected_swarm(200, seed=0))
    argv = ["simulate", "--positions", str(swarm), "--destroy", "150", "--breaking", "--method", "gco", "--seed", "1",
            "--no-progress"]
    return argv


def _run(argv, capsys):
    status = main(argv)
    captured = capsys.readouterr()
    assert status == 0, captured.err
    return captured.out


def test_json_keys_say_what_they_hold(gco_run, capsys):
    payload = json.loads(_run([*gco_run, "--json"], capsys))
    assert "J_s_script" not in payload  # the published script's count is not the toolkit's
    steps, flown = payload["steps_to_connect"], payload["displacement_at_connection_m"]
    planned = payload["plan_J_s_m"]
    # J_s as flown: at most the steps at the speed, at most the plan's farthest target (the swarm
    # connects on the way), and a measurement in micrometres, not float noise
    assert 0 < flown <= steps * MotionParameters().speed_m_per_step + 1e-6
    assert flown <= planned + 1e-6 and planned == pytest.approx(payload["method_info"]["plans"][0]["J_s_m"])
    assert flown == round(flown, 6)
    # the old names stay for older readers, each with what replaces it
    assert payload["J_s_steps"] == steps and payload["J_s_m"] == flown and payload["plan_max_displacement_m"] == planned
    assert set(payload["deprecated_keys"]) == set(DEPRECATED_KEYS) == {"J_s_steps", "J_s_m", "plan_max_displacement_m"}
    assert "plan_J_s_m" in payload["deprecated_keys"]["plan_max_displacement_m"]
    assert "steps_to_connect" in payload["deprecated_keys"]["J_s_steps"]
    assert "displacement_at_connection_m" in payload["deprecated_keys"]["J_s_m"]


def test_every_json_key_is_documented_in_help(gco_run, capsys):
    payload = json.loads(_run([*gco_run, "--json"], capsys))
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    help_text = capsys.readouterr().out
    keys = re.search(r"JSON keys \(--json\):\n(.*?)\n\n", help_text, re.S).group(1)
    documented = re.findall(r"^  (\w+): ", keys, flags=re.M)
    assert documented == list(json_keys())
    assert set(payload) <= set(documented)
    # units and the convention are stated where they matter
    for key, words in (("steps_to_connect", "the first step, counted after the UAVs' moves"),
                       ("displacement_at_connection_m", "[m]"), ("plan_J_s_m", "farthest target"),
                       ("J_s_steps", "deprecated: use steps_to_connect")):
        entry = re.search(rf"^  {key}: (.*?)(?=^  \w+: |\Z)", keys, flags=re.M | re.S).group(1)
        assert words in " ".join(entry.split()), key


def test_text_output_names_each_number(gco_run, capsys):
    out = _run(gco_run, capsys)
    payload = json.loads(_run([*gco_run, "--json"], capsys))
    assert f"steps to connect:    {payload['steps_to_connect']} (J_s in steps" in out
    assert f"J_s as flown:        {payload['displacement_at_connection_m']:.3f} m (the farthest UAV from its start" in out
    assert f"plan's J_s:          {payload['plan_J_s_m']:.3f} m (its farthest target" in out


def test_a_controller_has_no_plan(tmp_path, capsys):
    swarm = tmp_path / "swarm.npy"
    save_positions(swarm, np.array([[0, 0, 0], [300, 0, 0], [0, 300, 0.0]]))
    payload = json.loads(_run(["simulate", "--positions", str(swarm), "--destroy", "0", "--method", "hero",
                               "--no-progress", "--json", "--horizon", "50"], capsys))
    assert payload["plan_J_s_m"] is None and "plans" not in payload["method_info"]
