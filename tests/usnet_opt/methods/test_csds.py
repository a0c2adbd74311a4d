"""Tests of the CSDS baseline (published: CEN at 0.05 m/step; fixed: backups replace cut vertices)."""

from __future__ import annotations

import numpy as np
import pytest

from usnet_opt.errors import InvalidParameterError
from usnet_opt.methods.cen import CEN
from usnet_opt.methods.csds import CSDS, critical_uavs
from usnet_opt.sim.simulator import simulate


def line(xs) -> np.ndarray:
    return np.array([[float(x), 0.0, 0.0] for x in xs])


def test_critical_uavs_are_the_cut_vertices():
    assert critical_uavs(line([0, 100, 200, 300, 400]), __import__("usnet_opt.links").links.DEFAULT_LINK_MODEL).tolist() == [1, 2, 3]
    # Brute force (remove each UAV, recount the clusters) finds the same set.
    from usnet_opt.graph import number_of_clusters

    swarm = line([0, 100, 200, 250, 350, 450])
    brute = [i for i in range(6) if number_of_clusters(np.delete(swarm, i, axis=0)) > 1]
    assert critical_uavs(swarm, __import__("usnet_opt.links").links.DEFAULT_LINK_MODEL).tolist() == brute


def test_published_is_cen_at_five_percent():
    swarm = line([0, 100, 400, 500])
    published = simulate(swarm, CSDS(), destroyed=[], horizon=5, record_trajectory=True)
    cen = simulate(swarm, CEN(), destroyed=[], horizon=1, record_trajectory=True)
    np.testing.assert_allclose(published.trajectory[1] - swarm, 0.05 * (cen.trajectory[1] - swarm))
    # (300 - 120) / (2 x 0.05) = 1800 steps to connect: nothing in 450.
    assert not simulate(swarm, CSDS(), horizon=450).healed


def test_fixed_backup_replaces_the_destroyed_cut_vertex():
    # 0 - 1 - [2] - 3 - 4: critical before the destruction {1, 2, 3}; the nearest non-critical UAV
    # to 2 is 0 (tie with 4, lowest index). UAV 0 flies 0.95 + 0.05 = 1 m/step towards x = 200;
    # UAV 3 creeps back at 0.05 m/step; 0 and 3 link when 300 - 0.05 t - t <= 120: t = 172.
    swarm = line([0, 100, 200, 300, 400])
    csds = CSDS(variant="fixed")
    result = simulate(swarm, csds, destroyed=[2], horizon=450, record_trajectory=True)
    assert csds.substitutions == [(1, 2, 0)]
    np.testing.assert_allclose(result.trajectory[1][:, 0] - swarm[:, 0], [1.0, 0.05, 0.0, -0.05, -0.05])
    assert result.steps_to_connect == 172
    assert result.method_info["substitutions"] == [[1, 2, 0]]


def test_bad_options():
    with pytest.raises(InvalidParameterError, match="csds_weight"):
        CSDS(csds_weight=-0.1)
    with pytest.raises(InvalidParameterError, match="variant"):
        CSDS(variant="published-ish")
