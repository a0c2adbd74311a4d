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
