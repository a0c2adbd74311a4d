import json

import numpy as np
import pytest
import torch

from usnet_opt.errors import DataFileError, InvalidParameterError
from usnet_opt.gcn.loss import restoration_loss
from usnet_opt.gcn.meta import meta_train, meta_train_range, online_curves, pretrain, random_disconnected_topology
from usnet_opt.gcn.model import build_model
from usnet_opt.gcn.online import prepare_propagation
from usnet_opt.gcn.presets import gcn_settings
from usnet_opt.gcn.store import MetaStore
from usnet_opt.graph import is_connected

S = gcn_settings(width=8, layers=3)


def test_random_topologies_are_disconnected():
    rng = np.random.default_rng(0)
    for n in (2, 10, 120):
        x = random_disconnected_topology(n, rng)
        assert x.shape == (n, 3) and not is_connected(x)
        assert np.all(x >= 0) and np.all(x <= [1000, 1000, 100])


def test_gradient_update_is_the_printed_two_step_rule():
    """Gamma^1 = Gamma^0 - alpha grad_{Pi''} L(Pi'', Z), Pi'' = Gamma^0 - alpha grad L(Gamma^0, Y)."""
    n, seed, alpha = 12, 5, 1e-3
    settings = S.with_changes(meta_learning_rate=alpha, output="displacement", displacement_scale=50.0)
    result = meta_train(n, settings=settings, seed=seed, episodes=1)
    # Rebuild the episode by hand (topologies from default_rng([seed, n, 1]), Gamma^0 from seed).
    rng = np.random.default_rng([seed, n, 1])
    y = random_disconnected_topology(n, rng)
    z = random_disconnected_topology(n, rng)
    model = build_model(settings, seed=seed)

    def loss(x):
        matrix, _ = prepare_propagation(x, eta=settings.eta, epsilon=settings.epsilon)
        xt = torch.from_numpy(x).float()
        return restoration_loss(model(xt, matrix), xt).total

    gamma0 = {k: v.detach().clone() for k, v in model.named_parameters()}
    grads = torch.autograd.grad(loss(y), list(model.parameters()))
    with torch.no_grad():
        for p, g in zip(model.parameters(), grads):
            p -= alpha * g
    grads_q = torch.autograd.grad(loss(z), list(model.parameters()))
    for (name, g0), gq in zip(gamma0.items(), grads_q):
        torch.testing.assert_close(result.state[name], g0 - alpha * gq, atol=1e-6, rtol=1e-5)
    assert len(result.support_losses) == len(result.query_losses) == 1


def test_adam_delta_and_shared_training_run_and_change_parameters():
    ref = gcn_settings("reference-code", width=8, layers=3)
    result = meta_train(9, settings=ref, seed=0, episodes=3)
    initial = build_model(ref, seed=0).state_dict()
    assert any(not torch.equal(result.state[k], initial[k]) for k in initial)
    shared = meta_train([4, 9, 30], settings=S, seed=0, episodes=6)
    assert set(shared.n_values) <= {4, 9, 30} and len(shared.n_values) == 6
    with pytest.raises(InvalidParameterError):
        meta_train(1, settings=S, episodes=1)


def test_meta_training_is_seeded():
    a = meta_train(10, settings=S, seed=2, episodes=3)
    b = meta_train(10, settings=S, seed=2, episodes=3)
    assert a.query_losses == b.query_losses
    for k in a.state:
        torch.testing.assert_close(a.state[k], b.state[k])


def test_meta_train_range_resumes_and_saves_curves(tmp_path):
    out = tmp_path / "meta"
    first = meta_train_range(out, n_min=3, n_max=4, settings=S, episodes=2, progress=False)
    assert first["trained"] == ["n003", "n004"] and first["skipped"] == []
    before = (out / "n003.safetensors").read_bytes()
    second = meta_train_range(out, n_min=3, n_max=5, settings=S, episodes=2, progress=False)
    assert second["trained"] == ["n005"] and second["skipped"] == ["n003", "n004"]
    assert (out / "n003.safetensors").read_bytes() == before  # not retrained
    store = MetaStore.open(out)
    assert all(store.has(n) for n in (3, 4, 5))
    lines = (out / "curves.csv").read_text().strip().splitlines()
    assert lines[0] == "key,n,episode,support_loss,query_loss" and len(lines) == 1 + 3 * 2
    assert json.loads((out / "curves" / "n005.json").read_text())["n"] == [5, 5]
    with pytest.raises(DataFileError):
        meta_train_range(out, n_min=3, n_max=5, settings=S.with_changes(width=9), episodes=2, progress=False)


def test_bucket_mode(tmp_path):
    summary = meta_train_range(tmp_path / "b", n_min=2, n_max=9, settings=S, episodes=2, mode="buckets",
                               buckets=[(2, 5), (6, 40)], progress=False)
    assert summary["trained"] == ["b002-005", "b006-009"]
    store = MetaStore.open(tmp_path / "b")
    assert store.has(4) and store.has(9) and not store.has(10)


def test_pretrain_and_online_curves(split60):
    s8 = S.with_changes(layers=8, meta_learning_rate=1e-3)  # 3 layers saturate tanh on raw metres
    meta = meta_train(len(split60), settings=s8, seed=0, episodes=2)
    pre = pretrain(len(split60), settings=s8, seed=0, episodes=2)
    curves = online_curves(split60, meta_state=meta.state, pretrained_state=pre.state, settings=s8, seed=0, episodes=4)
    assert set(curves) == {"meta", "pretrained", "random", "episode"}
    assert all(len(curves[k]) == 5 for k in ("meta", "pretrained", "random"))
    assert curves["meta"][0] != curves["random"][0]
    only_random = online_curves(split60, meta_state=None, pretrained_state=None, settings=S, episodes=2)
    assert set(only_random) == {"random", "episode"}
