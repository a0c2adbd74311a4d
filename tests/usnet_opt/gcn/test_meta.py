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
    assert lines[0] == "key,n,episode,support_loss,query_loss,accepted" and len(lines) == 1 + 3 * 2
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


# -- the connectivity guard (meta_train(guard="connected")) ------------------------------------------

def _replay_first_episode(settings, n, seed):
    """Gamma^0 and whether the temporary network's output on Z^(1) after its query step is connected.

    Rebuilt by hand from the printed rule (support step, then query step, both at alpha_meta).
    """
    rng = np.random.default_rng([seed, n, 1])
    y = random_disconnected_topology(n, rng)
    z = random_disconnected_topology(n, rng)
    model = build_model(settings, seed=seed)
    gamma0 = {k: v.detach().clone() for k, v in model.state_dict().items()}

    def loss(x):
        matrix, _ = prepare_propagation(x, eta=settings.eta, epsilon=settings.epsilon)
        xt = torch.from_numpy(x).float()
        return restoration_loss(model(xt, matrix), xt).total, matrix

    alpha = settings.meta_learning_rate
    for x in (y, z):  # support step, then query step (first order)
        value, _ = loss(x)
        grads = torch.autograd.grad(value, list(model.parameters()))
        with torch.no_grad():
            for p, g in zip(model.parameters(), grads):
                p -= alpha * g
    matrix, _ = prepare_propagation(z, eta=settings.eta, epsilon=settings.epsilon)
    with torch.no_grad():
        out = model(torch.from_numpy(z).float(), matrix).double().numpy()
    return gamma0, is_connected(out)


@pytest.mark.parametrize(
    "changes, expect_connected",
    [
        # Box output of a fresh network: every UAV near the box centre, one cluster.
        (dict(layers=8, meta_learning_rate=1e-3), True),
        # Displacement output at 1 m per unit: the output stays at the (disconnected) input.
        (dict(output="displacement", displacement_scale=1.0, meta_learning_rate=1e-3), False),
    ],
)
def test_guard_applies_the_query_step_exactly_when_its_output_is_connected(changes, expect_connected):
    settings = S.with_changes(**changes)
    n, seed = 14, 3
    gamma0, connected = _replay_first_episode(settings, n, seed)
    assert connected is expect_connected  # both branches are exercised
    guarded = meta_train(n, settings=settings, seed=seed, episodes=1, guard="connected")
    plain = meta_train(n, settings=settings, seed=seed, episodes=1)
    assert guarded.accepted == [connected] and plain.accepted == [True]
    for name in gamma0:
        # Accepted: the printed update (the unguarded result); rejected: Gamma^1 = Gamma^0.
        expected = plain.state[name] if connected else gamma0[name]
        torch.testing.assert_close(guarded.state[name], expected)
    if connected:  # the printed first-order update is Gamma^0 + (change of the query step)
        assert any(not torch.equal(plain.state[k], gamma0[k]) for k in gamma0)


def test_guard_never_keeps_a_step_that_disconnects_the_query_output():
    """Property over many episodes (code's Adam-delta update): each accepted step leaves Z connected.

    A spy on the guard re-checks every verdict with the core graph code (``is_connected``) on the
    very parameters the guard judged, and the verdicts must be the ones recorded in ``accepted``.
    """
    from usnet_opt.gcn import meta as meta_module

    # Five layers at 1e-2: the outputs drift apart within a few episodes (9 of 25 steps keep Z connected).
    settings = gcn_settings("reference-code", width=8, layers=5, meta_lr_schedule=((0, 1e-2),))
    seen = []
    original = meta_module._query_output_connected

    def spy(params, model, z, p_z, link_model):
        verdict = original(params, model, z, p_z, link_model)
        with torch.no_grad():
            out = torch.func.functional_call(model, params, (z, p_z)).double().numpy()
        seen.append((verdict, is_connected(out, link_model)))
        return verdict

    meta_module._query_output_connected = spy
    try:
        result = meta_train([6, 20, 40], settings=settings, seed=1, episodes=25, guard="connected")
    finally:
        meta_module._query_output_connected = original
    assert len(seen) == 25 and [v for v, _ in seen] == result.accepted
    assert all(truth for verdict, truth in seen if verdict)  # never accepts a disconnected output
    assert all(not truth for verdict, truth in seen if not verdict)
    assert 0 < sum(result.accepted) < 25  # both verdicts occur
    unguarded = meta_train([6, 20, 40], settings=settings, seed=1, episodes=25)
    assert any(not torch.equal(unguarded.state[k], result.state[k]) for k in result.state)


def test_guard_rejecting_everything_leaves_the_initialisation_unchanged():
    settings = S.with_changes(output="displacement", displacement_scale=1.0, meta_learning_rate=1e-3)
    result = meta_train([5, 30], settings=settings, seed=0, episodes=4, guard="connected")
    assert result.accepted == [False] * 4
    initial = build_model(settings, seed=0).state_dict()
    for name in initial:
        torch.testing.assert_close(result.state[name], initial[name])
    pre = pretrain([5, 30], settings=settings, seed=0, episodes=3, guard="connected")
    assert pre.accepted == [False] * 3
    for name in initial:
        torch.testing.assert_close(pre.state[name], initial[name])
    assert all(meta_train(5, settings=settings, seed=0, episodes=2).accepted)


def test_pretrain_draws_the_same_topologies_as_meta_train():
    a = meta_train([4, 9, 30], settings=S, seed=5, episodes=5)
    b = pretrain([4, 9, 30], settings=S, seed=5, episodes=5)
    assert a.n_values == b.n_values
    # Same Gamma^0 and the same first support topology: the first support losses agree.
    assert a.support_losses[0] == pytest.approx(b.support_losses[0])


def test_unknown_guard_is_refused(tmp_path):
    for call in (lambda: meta_train(5, settings=S, episodes=1, guard="yes"),
                 lambda: pretrain(5, settings=S, episodes=1, guard="yes"),
                 lambda: meta_train_range(tmp_path / "g", n_min=2, n_max=2, settings=S, episodes=1, guard="yes",
                                          progress=False)):
        with pytest.raises(InvalidParameterError, match="'guard'"):
            call()


def test_guard_is_recorded_and_a_resume_must_match(tmp_path):
    out = tmp_path / "meta"
    meta_train_range(out, n_min=3, n_max=3, settings=S, episodes=2, guard="connected", mode="shared", progress=False)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["training"] == {"guard": "connected"}
    assert manifest["entries"]["shared"]["accepted_episodes"] <= 2
    assert "accepted" in json.loads((out / "curves" / "shared.json").read_text())
    with pytest.raises(DataFileError, match="training"):
        meta_train_range(out, n_min=3, n_max=3, settings=S, episodes=2, mode="shared", progress=False)


def test_a_store_made_without_the_guard_resumes_without_it(tmp_path):
    out = tmp_path / "plain"
    meta_train_range(out, n_min=3, n_max=3, settings=S, episodes=1, progress=False)
    assert json.loads((out / "manifest.json").read_text())["training"] == {}
    manifest = json.loads((out / "manifest.json").read_text())
    del manifest["training"]  # as written before the option existed
    (out / "manifest.json").write_text(json.dumps(manifest))
    again = meta_train_range(out, n_min=3, n_max=4, settings=S, episodes=1, progress=False)
    assert again["skipped"] == ["n003"] and again["trained"] == ["n004"]
