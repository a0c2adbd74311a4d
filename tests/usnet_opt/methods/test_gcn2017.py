"""Tests of the GCN-2017 baseline (usnet_opt.methods.gcn2017)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from usnet_opt.errors import InvalidParameterError
from usnet_opt.methods.crmgc import CRMGC
from usnet_opt.methods.gcn2017 import GCN2017
from usnet_opt.methods.registry import get_method
from usnet_opt.sim.ued import destroy_breaking

from tests.usnet_opt.methods.large_swarms import SquareTensorSpy, large_remaining, peak_numpy_bytes

TINY = dict(width=16, layers=8, episodes=4)


@pytest.fixture(scope="module")
def remaining():
    from usnet_opt.swarm import generate_connected_swarm

    swarm = generate_connected_swarm(200, seed=1)
    return np.delete(swarm, destroy_breaking(swarm, 100, seed=2), axis=0)


def test_preset_defaults():
    ref = GCN2017(preset="reference-code")
    assert ref.settings.learning_rate == 1e-5 and ref.settings.episodes == 1000 and not ref.settings.early_stop
    default = GCN2017()
    assert default.settings == CRMGC().settings and default.fallback is None
    assert GCN2017(preset="paper").settings.episodes == 50
    assert GCN2017(preset="reference-code", episodes=7).settings.episodes == 7
    with pytest.raises(InvalidParameterError):
        GCN2017(meta_store="x")


def test_uses_kipf_welling_propagation(remaining, monkeypatch):
    import usnet_opt.gcn.online as online

    seen = []
    original = online.prepare_propagation
    monkeypatch.setattr(online, "prepare_propagation", lambda *a, **k: seen.append(k["kind"]) or original(*a, **k))
    plan = get_method("gcn2017", **TINY).plan(remaining)
    assert seen == ["kipf-welling"]
    assert plan.method == "gcn2017" and plan.info["initialisation"] == "random"


def test_gcn2017_differs_from_crmgc(remaining):
    from usnet_opt.methods.crmgc import CRMGC

    a = GCN2017(**TINY, seed=0).plan(remaining)
    b = CRMGC(**TINY, seed=0, fallback=None).plan(remaining)
    assert not np.allclose(a.targets, b.targets)


def test_persistent_network_keeps_training(remaining):
    planner = GCN2017(**TINY, persistent=True, seed=0)
    first = planner.plan(remaining)
    state = {k: v.clone() for k, v in planner._model.state_dict().items()}
    second = planner.plan(remaining[:-3])
    assert first.info["initialisation"] == "random" and second.info["initialisation"] == "persistent"
    assert any(not torch.equal(state[k], v) for k, v in planner._model.state_dict().items())
    # Non-persistent planners restart from the same random init every time.
    fresh = GCN2017(**TINY, seed=0)
    np.testing.assert_array_equal(fresh.plan(remaining).targets, first.targets)
    planner.reset()
    np.testing.assert_array_equal(planner.plan(remaining).targets, first.targets)


# ---------------------------------------------------------------- large swarms: no n x n array
def test_gcn2017_on_1700_uavs_builds_no_dense_n_by_n_tensor():
    positions = large_remaining(3400, seed=13)
    spy = SquareTensorSpy(positions.shape[0])
    with spy.mode:
        plan = GCN2017(width=8, layers=2, episodes=2).plan(positions, seed=0)
    assert plan.info["episodes"] == 2
    assert spy.seen == []
    from usnet_opt.gcn.online import prepare_propagation

    with spy.mode:
        prepare_propagation(positions, kind="kipf-welling", representation="dense")
    assert spy.seen


def test_gcn2017_on_3200_uavs_stays_far_below_n_squared_memory():
    positions = large_remaining(6400, seed=14)
    n = positions.shape[0]
    planner = GCN2017(width=8, layers=2, episodes=2, output="displacement")
    peak = peak_numpy_bytes(lambda: planner.plan(positions, seed=0))
    assert peak < n * n / 2, f"peak {peak / 1e6:.1f} MB against n^2 = {n * n / 1e6:.1f} MB"
