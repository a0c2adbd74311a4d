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
