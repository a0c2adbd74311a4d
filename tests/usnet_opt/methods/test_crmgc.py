"""Tests of the CR-MGC planner (usnet_opt.methods.crmgc)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from usnet_opt.errors import DataFileError, InvalidParameterError
from usnet_opt.gco import iterate_to_connected
from usnet_opt.graph import is_connected
from usnet_opt.methods.base import PlannerController
from usnet_opt.methods.crmgc import CRMGC
from usnet_opt.methods.registry import get_method
from usnet_opt.sim.ued import destroy_breaking

TINY = dict(width=16, layers=8, episodes=5)


@pytest.fixture(scope="module")
def remaining():
    from usnet_opt.swarm import generate_connected_swarm

    swarm = generate_connected_swarm(200, seed=0)
    return np.delete(swarm, destroy_breaking(swarm, 120, seed=4), axis=0)


def test_registry_builds_crmgc_with_options():
    planner = get_method("crmgc", preset="reference-code", width=12, episodes=3, seed=1)
    assert isinstance(planner, CRMGC) and planner.name == "crmgc"
    assert planner.settings.width == 12 and planner.settings.episodes == 3 and planner.settings.eta == 0.25
    with pytest.raises(InvalidParameterError):
        CRMGC(fallback="cen")


def test_plan_reports_gcn_facts(remaining):
    plan = CRMGC(**TINY).plan(remaining, seed=0)
    info = plan.info
    for key in ("gcn_connected", "fallback_used", "episodes", "k_star", "initialisation", "gcn_max_displacement_m"):
        assert key in info
    assert info["initialisation"] == "random" and info["episodes"] == 5
    assert plan.connected == is_connected(plan.targets)
    if info["gcn_connected"]:
        assert not info["fallback_used"]
        assert plan.max_displacement == pytest.approx(info["gcn_max_displacement_m"], rel=1e-5)
    json.dumps(plan.to_dict())


def test_disconnected_gcn_output_falls_back_to_gco(remaining):
    # The displacement output starts at the input (disconnected) and barely moves in 2 episodes.
    options = dict(TINY, episodes=2, output="displacement", displacement_scale=1.0)
    plan = CRMGC(**options).plan(remaining, seed=0)
    assert plan.info["gcn_connected"] is False and plan.info["fallback_used"] is True
    reference = iterate_to_connected(remaining, eta=0.3, epsilon=1.0)
    np.testing.assert_allclose(plan.targets, reference.positions)
    assert plan.info["k_star"] == reference.k_star and plan.connected

    paper = CRMGC(**options, fallback=None).plan(remaining, seed=0)
    assert paper.info["fallback_used"] is False and paper.info["gcn_connected"] is False
    assert not paper.connected  # never reported as healed


def test_already_connected_input_is_left_alone():
    x = np.array([[0.0, 0, 0], [100, 0, 0], [200, 0, 0]])
    plan = CRMGC(**TINY).plan(x)
    assert plan.connected and plan.max_displacement == 0.0 and plan.info["already_connected"]


def test_seed_makes_plans_reproducible(remaining):
    a = CRMGC(**TINY).plan(remaining, seed=3)
    b = CRMGC(**TINY).plan(remaining, seed=3)
    np.testing.assert_array_equal(a.targets, b.targets)
    c = CRMGC(**TINY, seed=3).plan(remaining, seed=99)  # the constructor seed wins
    np.testing.assert_array_equal(a.targets, c.targets)


def test_meta_store_is_used_for_stored_n_only(tmp_path, remaining):
    from usnet_opt.gcn.meta import meta_train_range

    planner = CRMGC(**TINY)
    n = len(remaining)
    meta_train_range(tmp_path / "m", n_min=n, n_max=n, settings=planner.settings, episodes=2, progress=False)
    with_meta = CRMGC(**TINY, meta_store=tmp_path / "m")
    plan = with_meta.plan(remaining, seed=0)
    assert plan.info["initialisation"] == "meta"
    assert with_meta.plan(remaining[:-1], seed=0).info["initialisation"] == "random" or is_connected(remaining[:-1])
    with pytest.raises(DataFileError, match="width"):
        CRMGC(**dict(TINY, width=20), meta_store=tmp_path / "m").plan(remaining)
    with pytest.raises(DataFileError):
        CRMGC(**TINY, meta_store=tmp_path / "missing").plan(remaining)


def test_surrogate_option_is_passed_through(remaining):
    plan = CRMGC(**TINY, surrogate="mst").plan(remaining)
    assert plan.info["surrogate"] == "mst"


def test_flown_as_controller_by_the_planner_adapter():
    controller = PlannerController(CRMGC(**TINY))
    assert controller.name == "crmgc" and controller.describe()["flown_as"] == "controller"


def test_plan_command_with_crmgc(tmp_path, remaining, capsys):
    from usnet_opt.cli import main
    from usnet_opt.swarm import load_positions, save_positions

    path = save_positions(tmp_path / "rest.csv", remaining)
    out = tmp_path / "targets.csv"
    argv = ["plan", "--positions", str(path), "--method", "crmgc", "--option", "width=16", "--option", "episodes=3",
            "--json", "--out", str(out)]
    code = main(argv)
    payload = json.loads(capsys.readouterr().out)
    assert code == (0 if payload["connected"] else 1)
    assert {"max_displacement_m", "connected", "fallback_used", "wall_time_s", "gcn_connected"} <= set(payload)
    assert load_positions(out).shape == remaining.shape


def test_threads_option_is_restored(remaining):
    import torch

    before = torch.get_num_threads()
    seen = []
    planner = CRMGC(**TINY, threads=1)
    original = planner._train
    planner._train = lambda *a, **k: seen.append(torch.get_num_threads()) or original(*a, **k)
    planner.plan(remaining)
    assert seen == [1] and torch.get_num_threads() == before
