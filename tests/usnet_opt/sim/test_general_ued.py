"""Every baseline and CR-MGCM under one-off and general UEDs, with global information and with
the monitoring mechanism, plus the ``usnet-opt simulate --scenario`` command."""

from __future__ import annotations

import json

import numpy as np
import pytest

from usnet_opt.methods.registry import get_method
from usnet_opt.sim.simulator import simulate
from usnet_opt.sim.ued import DestructionEvent, Scenario, destroy_breaking
from usnet_opt.swarm import generate_connected_swarm, save_positions

SMALL_GCN = {"width": 8, "layers": 2, "episodes": 2}


def _methods():
    cases = [
        ("cen", {}),
        ("hero", {}),
        ("hero", {"variant": "fixed"}),
        ("sidr", {}),
        ("sidr", {"variant": "fixed"}),
        ("csds", {}),
        ("csds", {"variant": "fixed"}),
        ("crmgcm", {"planner_name": "gco"}),
        ("crmgcm-glob", {"planner_name": "gco", "variant": "published"}),
    ]
    return cases


@pytest.fixture(scope="module")
def swarm():
    return generate_connected_swarm(30, box=(500.0, 500.0, 50.0), seed=2)


@pytest.mark.parametrize("information", ["global", "monitoring"])
@pytest.mark.parametrize("name, options", _methods())
def test_every_controller_runs_one_off_and_general(swarm, name, options, information):
    scenario = Scenario("two", (DestructionEvent(step=3, count=6), DestructionEvent(step=25, count=3)), horizon=50)
    general = simulate(swarm, get_method(name, **options), scenario=scenario, seed=0, information=information)
    assert general.clusters_per_step.shape == (51,)
    assert general.remaining_per_step[-1] == 30 - 9
    assert 0.0 <= general.J_c <= 1.0
    assert general.J_c == pytest.approx(np.count_nonzero(general.clusters_per_step[1:] == 1) / 50)
    destroyed = destroy_breaking(swarm, 6, seed=0)
    one_off = simulate(swarm, get_method(name, **options), destroyed=destroyed, horizon=40, seed=0, information=information)
    assert one_off.clusters_per_step[0] > 1
    assert one_off.information == information


@pytest.mark.parametrize("name", ["gcn2017", "crmgc"])
def test_gcn_planners_run_under_both_information_models(swarm, name):
    scenario = Scenario("one", (DestructionEvent(step=2, count=6),), horizon=12)
    glob = simulate(swarm, get_method(name, **SMALL_GCN), scenario=scenario, seed=0)
    assert 0.0 <= glob.J_c <= 1.0
    # With the monitoring mechanism a planner is run on each distinct view through CR-MGCM.
    monitored = simulate(
        swarm, get_method("crmgcm", planner_name=name, inertia=5, **SMALL_GCN), scenario=scenario, seed=0,
        information="monitoring",
    )
    assert monitored.method_info["planner"] == name
    assert 0.0 <= monitored.J_c <= 1.0


def test_cli_simulate_general_scenario(tmp_path, swarm200, capsys):
    from usnet_opt.cli import main

    path = tmp_path / "swarm.csv"
    save_positions(path, swarm200)
    code = main(["simulate", "--positions", str(path), "--scenario", "general-01", "--method", "cen",
                 "--seed", "0", "--information", "monitoring", "--json"])
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["scenario"] == "general-01" and payload["information"] == "monitoring"
    assert 0.0 <= payload["J_c"] <= 1.0
    assert len(payload["clusters_per_step"]) == 451
    assert payload["steps_connected"] == sum(1 for c in payload["clusters_per_step"][1:] if c == 1)
    code = main(["simulate", "--positions", str(path), "--scenario", "general-01", "--method", "sidr",
                 "--option", "variant=fixed", "--seed", "0"])
    out = capsys.readouterr().out
    assert code == 0 and "J_c:" in out and "longest disconnected:" in out and "wall time:" in out
