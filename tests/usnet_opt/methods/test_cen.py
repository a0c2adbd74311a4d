"""Tests of the CEN baseline on hand-made swarms (global information and monitoring)."""

from __future__ import annotations

import numpy as np
import pytest

from usnet_opt.errors import InvalidParameterError
from usnet_opt.links import DEFAULT_LINK_MODEL
from usnet_opt.methods.base import Observation
from usnet_opt.methods.cen import CEN, believed_centroids
from usnet_opt.sim.monitoring import MonitoringState
from usnet_opt.sim.simulator import simulate


def line(xs) -> np.ndarray:
    return np.array([[float(x), 0.0, 0.0] for x in xs])


def observation(positions, alive, *, databases=None, connected=False, destroyed=()):
    return Observation(
        step=1,
        positions=positions,
        alive=np.asarray(alive, dtype=bool),
        destroyed_now=np.asarray(destroyed, dtype=int),
        connected=connected,
        link_model=DEFAULT_LINK_MODEL,
        speed=1.0,
        rng=np.random.default_rng(0),
        information="monitoring" if databases is not None else "global",
        databases=databases,
    )


def test_two_clusters_on_a_line_meet_at_the_centroid():
    # Clusters {0, 1} and {2, 3}, a 300 m gap; everyone flies 1 m/step towards x = 250, so the gap
    # shrinks by 2 m per step and closes to 120 m after exactly 90 steps.
    swarm = line([0, 100, 400, 500])
    velocity = CEN().velocities(observation(swarm, [True] * 4))
    np.testing.assert_allclose(velocity, [[1, 0, 0], [1, 0, 0], [-1, 0, 0], [-1, 0, 0]])
    result = simulate(swarm, CEN(), horizon=200, record_trajectory=True)
    assert result.steps_to_connect == 90
    np.testing.assert_allclose(result.trajectory[90][:, 0], [90, 190, 310, 410])
    # The oracle stop: nobody moves once connected.
    np.testing.assert_allclose(result.trajectory[-1], result.trajectory[90])


def test_destroyed_uavs_are_ignored_and_connected_swarm_stays():
    swarm = line([0, 100, 400, 1000])
    velocity = CEN().velocities(observation(swarm, [True, True, True, False]))
    # Centroid of the remaining three: x = 166.67.
    np.testing.assert_allclose(velocity[:3, 0], [1, 1, -1])
    assert not velocity[3].any()
    assert not CEN().velocities(observation(swarm, [True] * 4, connected=True)).any()


def test_monitoring_uses_each_uavs_own_database():
    # UAV 3 (x = 500) is in a cluster of its own; the others lose track of it when it moves.
    swarm = line([0, 100, 150, 500])
    state = MonitoringState(swarm)
    alive = np.ones(4, dtype=bool)
    state.update(swarm, alive, np.zeros(0, dtype=int))
    moved = swarm.copy()
    moved[3, 0] = 900.0
    state.update(moved, alive, np.zeros(0, dtype=int))
    centres = believed_centroids(observation(moved, alive, databases=state))
    np.testing.assert_allclose(centres[:3, 0], (0 + 100 + 150 + 500) / 4)  # stale view of UAV 3
    np.testing.assert_allclose(centres[3, 0], (0 + 100 + 150 + 900) / 4)
    velocity = CEN().velocities(observation(moved, alive, databases=state))
    np.testing.assert_allclose(velocity[:, 0], [1, 1, 1, -1])


def test_cen_under_monitoring_matches_global_when_clusters_agree():
    # Both clusters know each other's positions only from t = 0, and CEN moves everyone towards
    # the same centroid with monitoring as with global information on a symmetric line.
    swarm = line([0, 100, 400, 500])
    monitored = simulate(swarm, CEN(), horizon=200, information="monitoring")
    assert monitored.steps_to_connect == 90


# --- variant "morphica": MORPHICA's centering_fly_v2 (the flattened-array "centre") -------------

def test_morphica_centre_reads_the_flattened_positions_at_the_remaining_indices():
    from usnet_opt.methods.cen import morphica_centre

    # Remaining UAVs 0, 2 and 3: flat entries 0, 2, 3 are x0, z0 and x1 -- UAV 1's x, although
    # UAV 1 is destroyed -- and never UAV 2's or 3's own coordinates.
    positions = np.array([[10.0, 20.0, 30.0], [40.0, 50.0, 60.0], [700.0, 800.0, 900.0], [1.0, 2.0, 3.0]])
    assert morphica_centre(positions, np.array([True, False, True, True])) == pytest.approx((10 + 30 + 40) / 3)
    with pytest.raises(InvalidParameterError, match="alive"):
        morphica_centre(positions, np.zeros(4, dtype=bool))


def test_morphica_variant_flies_everyone_to_c_c_c_and_stops_within_one_metre():
    # Remaining 0, 1, 2: c = mean(x0, y0, z0) = 100. UAV 0 sits 0.7 m from (100, 100, 100): it
    # stays; the others fly unit steps to that point, not to the centroid of the remaining UAVs.
    positions = np.array([[100.5, 100.0, 99.5], [400.0, 100.0, 100.0], [100.0, 100.0, 500.0], [0.0, 0.0, 0.0]])
    velocity = CEN(variant="morphica").velocities(observation(positions, [True, True, True, False]))
    np.testing.assert_allclose(velocity, [[0, 0, 0], [-1, 0, 0], [0, 0, -1], [0, 0, 0]])
    assert not CEN(variant="morphica").velocities(observation(positions, [True] * 4, connected=True)).any()


def test_morphica_variant_on_a_line_heals_later_than_the_centroid_rule():
    # Two UAVs 300 m apart: (c, c, c) is (0, 0, 0), where UAV 0 already is (the flat entries 0 and
    # 1 are its own x and y), so only UAV 1 flies: 300 -> 120 m after 180 moves. The centroid rule
    # moves both and heals after 90.
    swarm = line([0, 300])
    morphica = simulate(swarm, CEN(variant="morphica"), horizon=400, record_trajectory=True)
    assert morphica.steps_to_connect == 180
    np.testing.assert_allclose(morphica.trajectory[180], [[0, 0, 0], [120, 0, 0]])
    assert simulate(swarm, CEN(), horizon=400).steps_to_connect == 90


def test_variants_are_checked_and_the_default_description_is_unchanged():
    assert CEN().describe() == {"name": "cen", "kind": "controller"}
    assert CEN(variant="morphica").describe() == {"name": "cen", "kind": "controller", "variant": "morphica"}
    with pytest.raises(InvalidParameterError, match="variant"):
        CEN(variant="centre")


def test_morphica_variant_refuses_the_monitoring_mechanism():
    swarm = line([0, 100, 400, 500])
    with pytest.raises(InvalidParameterError, match="information"):
        simulate(swarm, CEN(variant="morphica"), horizon=5, information="monitoring")


@pytest.mark.slow
def test_morphica_variant_reproduces_the_published_cell_at_950_destroyed(morphica_cell):
    # MORPHICA's N = 1,000 table, CEN at D = 950: RMST 1724.0, median 1799.0 [1680.2, 1799.0],
    # 29/50 failures, in their logged steps (steps_to_connect - 1, censored at 1,799).
    steps, row = morphica_cell(lambda: CEN(variant="morphica"), "CEN", 950)
    assert round(steps.mean(), 1) == row.rmst_steps
    assert int((steps >= 1799).sum()) == row.failures
    assert tuple(np.round(np.percentile(steps, [25, 50]), 1)) == (row.q1_steps, row.median_steps)
