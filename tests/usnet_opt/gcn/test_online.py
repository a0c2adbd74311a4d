import numpy as np
import pytest
import torch

from usnet_opt.gcn.loss import faithful_loss_value
from usnet_opt.gcn.model import build_model
from usnet_opt.gcn.online import prepare_propagation, train_online
from usnet_opt.gcn.presets import gcn_settings
from usnet_opt.graph import is_connected, number_of_clusters
from usnet_opt.links import DistanceThreshold

SMALL = gcn_settings(width=16, layers=3, episodes=8)


def test_returns_the_best_iterate(split60):
    result = train_online(split60, settings=SMALL, seed=1)
    assert len(result.losses) == SMALL.episodes + 1
    assert result.loss == pytest.approx(min(result.losses))
    assert result.losses[result.best_episode] == pytest.approx(result.loss)
    # The reported facts are those of the returned targets.
    assert result.clusters == number_of_clusters(result.targets)
    assert result.connected == is_connected(result.targets)
    assert result.max_displacement == pytest.approx(np.linalg.norm(result.targets - split60, axis=1).max(), rel=1e-5)
    assert result.loss == pytest.approx(
        faithful_loss_value(result.targets, split60, link_model=DistanceThreshold(120), tau=1000), rel=1e-5
    )
    assert result.episodes_run == SMALL.episodes and not result.stopped_early
    assert result.graph_time_s > 0 and result.network_time_s > 0


def test_seeded_and_reproducible(split60):
    a = train_online(split60, settings=SMALL, seed=3)
    b = train_online(split60, settings=SMALL, seed=3)
    c = train_online(split60, settings=SMALL, seed=4)
    np.testing.assert_array_equal(a.targets, b.targets)
    assert a.losses == b.losses
    assert a.losses != c.losses


def test_training_lowers_the_loss_from_random_init(split60):
    # Eight layers keep the output out of tanh saturation for raw-metre inputs (three do not).
    result = train_online(split60, settings=SMALL.with_changes(layers=8, episodes=30, learning_rate=1e-3), seed=0)
    assert result.loss < result.losses[0]


def test_initial_state_is_used(split60):
    model = build_model(SMALL, seed=11)
    state = model.state_dict()
    matrix, _ = prepare_propagation(split60, eta=SMALL.eta, epsilon=SMALL.epsilon)
    expected = model(torch.from_numpy(split60).float(), matrix).detach().double().numpy()
    result = train_online(split60, settings=SMALL, initial_state=state, seed=0, episodes=0)
    np.testing.assert_allclose(result.targets, expected, atol=1e-4)
    assert result.episodes_run == 0 and len(result.losses) == 1


def test_reference_early_stop_triggers_on_disconnected_outputs(split60):
    # The displacement output starts near the (disconnected) input: every loss is above tau,
    # so after the warm-up the rule drops the rate and stops after max_bad_steps + 1 bad steps.
    settings = gcn_settings("reference-code", width=8, layers=2, output="displacement", warmup_steps=3, episodes=100)
    result = train_online(split60, settings=settings, seed=0)
    assert result.stopped_early
    assert result.episodes_run == 3 + settings.max_bad_steps
    assert not result.connected


def test_dropout_keeps_deterministic_iterate(split60):
    settings = SMALL.with_changes(dropout=0.3)
    result = train_online(split60, settings=settings, seed=0)
    assert result.loss == pytest.approx(min(result.losses))


def test_subset_of_positions_and_kipf_propagation(split60):
    result = train_online(split60[:25], settings=SMALL, propagation="kipf-welling", seed=0)
    assert result.targets.shape == (25, 3) and result.graph is None


@pytest.mark.parametrize("seed", [0, 5])
def test_untraced_training_keeps_the_same_iterate_with_fewer_counts(split60, seed):
    settings = SMALL.with_changes(layers=8, episodes=40)
    traced = train_online(split60, settings=settings, seed=seed)
    untraced = train_online(split60, settings=settings, seed=seed, trace=False)
    np.testing.assert_array_equal(untraced.targets, traced.targets)
    assert (untraced.best_episode, untraced.loss, untraced.clusters) == (traced.best_episode, traced.loss, traced.clusters)
    assert traced.clusters_counted == 41 and len(traced.losses) == 41
    assert untraced.losses == [] and 1 <= untraced.clusters_counted < traced.clusters_counted


def test_fused_and_autograd_engines_train_alike(split60):
    settings = SMALL.with_changes(layers=4, episodes=3)
    fused = train_online(split60, settings=settings, seed=2, engine="fused")
    autograd = train_online(split60, settings=settings, seed=2, engine="autograd")
    assert (fused.engine, autograd.engine) == ("fused", "autograd")
    np.testing.assert_allclose(fused.losses, autograd.losses, rtol=1e-4)
    for mine, theirs in zip(fused.model.parameters(), autograd.model.parameters()):
        torch.testing.assert_close(mine, theirs, rtol=1e-4, atol=1e-6)
    # The returned optimiser carries on where the fused steps stopped.
    assert int(float(fused.optimizer.state[next(fused.model.parameters())]["step"])) == 3


def test_engine_choice_and_errors(split60):
    assert train_online(split60, settings=SMALL.with_changes(dropout=0.2), seed=0).engine == "autograd"
    with pytest.raises(ValueError, match="'engine' parameter"):
        train_online(split60, settings=SMALL.with_changes(dropout=0.2), seed=0, engine="fused")
    with pytest.raises(ValueError, match="engine"):
        train_online(split60, settings=SMALL, seed=0, engine="jit")
    assert train_online(split60, settings=SMALL.with_changes(precision="auto"), seed=0).precision == "float32"


def test_patience_stops_only_once_the_kept_iterate_is_connected(split60):
    # A wide link range connects every output: the run stops `patience` episodes after the best.
    wide = DistanceThreshold(5000.0)
    stopped = train_online(split60, settings=SMALL.with_changes(episodes=60, patience=3), seed=0, link_model=wide)
    assert stopped.connected and stopped.stopped_early
    assert stopped.episodes_run == stopped.best_episode + 3 < 60
    # The displacement output barely moves: never connected, so patience never stops it.
    stuck = SMALL.with_changes(episodes=12, patience=2, output="displacement", displacement_scale=1e-3)
    result = train_online(split60, settings=stuck, seed=0)
    assert not result.connected and not result.stopped_early and result.episodes_run == 12
