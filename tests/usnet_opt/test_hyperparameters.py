"""Tests of the hyper-parameter studies (usnet_opt.hyperparameters), Figs. 6-8."""

from __future__ import annotations

import json

import numpy as np
import pytest

from usnet_opt.gco import iterate_to_connected
from usnet_opt.graph import is_connected
from usnet_opt.errors import InvalidParameterError
from usnet_opt.hyperparameters import epsilon_study, eta_study, gco_sweep, one_off_instances, virtual_distance_study


def test_instances_are_disconnected_and_seeded():
    a = one_off_instances([30, 120], 2, seed=1)
    b = one_off_instances([30, 120], 2, seed=1)
    assert [(i.destroyed, i.repetition) for i in a] == [(30, 0), (30, 1), (120, 0), (120, 1)]
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.positions, y.positions)
        assert x.positions.shape == (200 - x.destroyed, 3) and not is_connected(x.positions)


def test_virtual_distance_study_fig6():
    study = virtual_distance_study([0.0, 0.5, 1.0], destroyed=[40, 140], repetitions=2, seed=0)
    assert study.c == [0.0, 0.5, 1.0] and len(study.clusters_mean) == 2
    for row, raw in zip(study.clusters_mean, study.clusters):
        assert row[-1] == 1.0  # c = 1 is d_v = d_min: connected (Algorithm 1)
        assert row[0] > 1.0  # c = 0 is the 120 m graph itself: split
        assert all(a >= b for a, b in zip(row, row[1:]))  # more range, fewer clusters
        assert len(raw[0]) == 2
    json.dumps(study.to_dict())


def test_gco_sweep_pairs_eta_with_epsilon():
    positions = one_off_instances([100], 1, seed=3)[0].positions
    results = gco_sweep(positions, [0.3, 0.6], [1.0, 0.5], max_iterations=500)
    for result, (eta, epsilon) in zip(results, [(0.3, 1.0), (0.6, 0.5)]):
        alone = iterate_to_connected(positions, eta=eta, epsilon=epsilon, max_iterations=500)
        assert (result.k_star, result.L_max, result.reason) == (alone.k_star, alone.L_max, alone.reason)
    with pytest.raises(InvalidParameterError, match="epsilons"):
        gco_sweep(positions, [0.3, 0.6], [1.0])


def test_eta_and_epsilon_studies_use_the_gco():
    study = eta_study([0.3, 1.0], destroyed=[100], repetitions=2, seed=2)
    instances = one_off_instances([100], 2, seed=2)
    expected = [iterate_to_connected(i.positions, eta=1.0, epsilon=1.0) for i in instances]
    assert study.k_star_mean[0][1] == pytest.approx(np.mean([r.k_star for r in expected]))
    assert study.L_max_mean[0][1] == pytest.approx(np.mean([r.L_max for r in expected]))
    assert study.converged_share == [[1.0, 1.0]] and study.fixed == {"epsilon": 1.0}
    eps = epsilon_study([0.5, 1.0], destroyed=[100], repetitions=2, seed=2)
    assert eps.parameter == "epsilon" and eps.fixed == {"eta": 0.3} and len(eps.L_max_mean[0]) == 2
    json.dumps(eps.to_dict())


@pytest.mark.slow
def test_full_fig7_fig8_grids_run():
    eta = eta_study(destroyed=(50, 100, 150), repetitions=10)
    eps = epsilon_study(destroyed=(50, 100, 150), repetitions=10)
    assert len(eta.values) == 11 and len(eps.values) == 10
