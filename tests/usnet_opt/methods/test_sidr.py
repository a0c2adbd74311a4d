"""Tests of the SIDR baseline (published scalar-mean bug and fixed centroid)."""

from __future__ import annotations

import numpy as np
import pytest

from usnet_opt.errors import InvalidParameterError
from usnet_opt.methods.sidr import SIDR
from usnet_opt.sim.simulator import simulate


def two_singletons() -> np.ndarray:
    return np.array([[300.0, 500.0, 50.0], [700.0, 500.0, 50.0]])


def test_published_direction_uses_one_scalar_mean():
    # Cluster means are one number each: (300 + 500 + 50) / 3 and (700 + 500 + 50) / 3, so both
    # UAVs fly with equal x and y components and sink (z < 0), in nearly the same direction.
    swarm = two_singletons()
    result = simulate(swarm, SIDR(), horizon=3, record_trajectory=True)
    step = result.trajectory[1] - result.trajectory[0]
    for row, m in zip(step, [850.0 / 3, 1250.0 / 3]):
        expected = np.array([500.0 - m, 500.0 - m, 50.0 - m])
        np.testing.assert_allclose(row, expected / np.linalg.norm(expected))
    assert np.all(step[:, 2] < 0) and np.allclose(step[:, 0], step[:, 1])
    assert not result.healed


def test_fixed_clusters_converge_on_the_rally_point():
    # Each singleton flies 1 m/step towards (500, 500, 50): the 400 m gap closes to 120 m in 140 steps.
    result = simulate(two_singletons(), SIDR(variant="fixed"), horizon=300, record_trajectory=True)
    assert result.steps_to_connect == 140
    np.testing.assert_allclose(result.trajectory[140][:, 0], [440.0, 560.0])


def test_members_of_one_cluster_share_one_velocity():
    swarm = np.array([[100.0, 100.0, 50.0], [150.0, 100.0, 50.0], [900.0, 900.0, 50.0]])
    result = simulate(swarm, SIDR(variant="fixed"), horizon=2, record_trajectory=True)
    step = result.trajectory[1] - result.trajectory[0]
    np.testing.assert_allclose(step[0], step[1])
    centroid = swarm[:2].mean(axis=0)
    expected = np.array([500.0, 500.0, 50.0]) - centroid
    np.testing.assert_allclose(step[0], expected / np.linalg.norm(expected))
    monitored = simulate(swarm, SIDR(variant="fixed"), horizon=2, record_trajectory=True, information="monitoring")
    np.testing.assert_allclose(monitored.trajectory, result.trajectory)


def test_bad_options():
    with pytest.raises(InvalidParameterError, match="rally_point"):
        SIDR(rally_point=(1.0, 2.0))
    with pytest.raises(InvalidParameterError, match="variant"):
        SIDR(variant="x")
