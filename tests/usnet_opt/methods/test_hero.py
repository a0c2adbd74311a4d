"""Tests of the HERO baseline (published and fixed variants) on hand-made line swarms."""

from __future__ import annotations

import numpy as np
import pytest

from usnet_opt.errors import InvalidParameterError
from usnet_opt.methods.hero import HERO
from usnet_opt.sim.simulator import simulate
from usnet_opt.sim.ued import DestructionEvent, Scenario


def line(xs) -> np.ndarray:
    return np.array([[float(x), 0.0, 0.0] for x in xs])


def test_published_neighbours_head_to_the_lost_uav_and_others_only_creep():
    # 0 - 1 - [2] - 3 - 4, 100 m apart; destroying 2 leaves clusters {0, 1} and {3, 4} with the
    # centroid at x = 200. UAVs 1 and 3 lost a neighbour: 0.8 towards x = 200 + 0.2 CEN = 1 m/step.
    # UAVs 0 and 4 lost none: the published second rule is always zero, so 0.2 m/step (CEN only).
    swarm = line([0, 100, 200, 300, 400])
    result = simulate(swarm, HERO(), destroyed=[2], horizon=100, record_trajectory=True)
    step = result.trajectory[1] - result.trajectory[0]
    np.testing.assert_allclose(step[[0, 1, 3, 4], 0], [0.2, 1.0, -1.0, -0.2])
    # Gap 1-3 closes at 2 m per step from 200 m to 120 m in 40 steps, but by then the outer UAVs
    # have fallen behind (0 -> 1: 100 + 0.8 x 40 = 132 m): three clusters, not one.
    np.testing.assert_allclose(result.trajectory[40][[0, 1, 3, 4], 0], [8.0, 140.0, 260.0, 392.0])
    assert result.clusters_per_step[40] == 3
    assert not result.healed


def test_later_destruction_published_targets_initial_positions_fixed_where_it_died():
    # UAV 4 dies at step 5 near x = 399. Published: its neighbour 3 (which lost 2 and 4, initial
    # x = 200 and 400) settles at their mean INITIAL position x = 300. Fixed: 3 heads to x = 399.
    swarm = line([0, 100, 200, 300, 400, 600])
    scenario = Scenario("late", (DestructionEvent(step=0, indices=(2,)), DestructionEvent(step=5, indices=(4,))), horizon=30)
    published = simulate(swarm, HERO(), scenario=scenario, record_trajectory=True).trajectory
    fixed = simulate(swarm, HERO(variant="fixed"), scenario=scenario, record_trajectory=True).trajectory
    assert abs(published[30][3, 0] - 300.0) < 1.0
    assert fixed[30][3, 0] > 310.0 and np.all(np.diff(fixed[15:31, 3, 0]) > 0)


def test_fixed_variant_synchronises_motion_with_neighbours():
    # Same line: in the fixed variant UAV 0 follows UAV 1's displacement from step 2 on
    # (0.8 x 1 + 0.2 CEN = 1 m/step) instead of creeping at 0.2 m/step.
    swarm = line([0, 100, 200, 300, 400])
    result = simulate(swarm, HERO(variant="fixed"), destroyed=[2], horizon=100, record_trajectory=True)
    trajectory = result.trajectory
    np.testing.assert_allclose(trajectory[1][0, 0], 0.2)
    np.testing.assert_allclose(trajectory[2][0, 0] - trajectory[1][0, 0], 1.0)
    assert result.steps_to_connect == 40
    np.testing.assert_allclose(trajectory[40][0, 0], 0.2 + 39.0)


def test_runs_under_monitoring_and_documents_information():
    swarm = line([0, 100, 200, 300, 400])
    runs = [
        simulate(swarm, HERO(), destroyed=[2], horizon=3, information=info, record_trajectory=True)
        for info in ("global", "monitoring")
    ]
    # Right after the destruction every database is exact: the first step is the same.
    np.testing.assert_allclose(runs[0].trajectory[1], runs[1].trajectory[1])
    assert "initial" in HERO.information_used


def test_bad_options():
    with pytest.raises(InvalidParameterError, match="variant"):
        HERO(variant="buggy")
    with pytest.raises(InvalidParameterError, match="hero_weight"):
        HERO(hero_weight=1.5)
    with pytest.raises(InvalidParameterError, match="centering"):
        HERO(centering="middle")


def test_morphica_centering_swaps_only_the_cen_term():
    # MORPHICA's HERO is 0.8 HERO + 0.2 centering_fly_v2: the same HERO term, the CEN term towards
    # (c, c, c) instead of towards the centroid x = 200. Remaining 0, 1, 3, 4: c is the mean of
    # the flat entries 0, 1, 3, 4 (x0, y0, x1, y1) = (0 + 0 + 100 + 0) / 4 = 25.
    swarm = line([0, 100, 200, 300, 400])
    first_step = []
    for centering in ("centroid", "morphica"):
        result = simulate(swarm, HERO(centering=centering), destroyed=[2], horizon=1, record_trajectory=True)
        first_step.append(result.trajectory[1] - result.trajectory[0])
    offset = np.array([25.0, 25.0, 25.0]) - swarm
    towards_c = offset / np.linalg.norm(offset, axis=1, keepdims=True)
    towards_centroid = np.sign(200.0 - swarm[:, :1]) * np.array([[1.0, 0.0, 0.0]])
    expected = first_step[0] + 0.2 * (towards_c - towards_centroid)
    expected[2] = 0.0
    np.testing.assert_allclose(first_step[1], expected, atol=1e-12)
    # UAV 1 lost its neighbour at x = 200: 0.8 towards it, 0.2 back towards x = 25.
    np.testing.assert_allclose(first_step[1][1, 0], 0.8 - 0.2 * 75.0 / np.sqrt(75.0**2 + 2 * 25.0**2))
    assert HERO(centering="morphica").describe()["centering"] == "morphica"
    assert set(HERO().describe()) == {"name", "kind", "variant", "hero_weight"}


class _UncachedHERO(HERO):
    """HERO recomputing the published goals at every step (the cache's reference)."""

    def _published_goals(self, observation):
        self._published_cache = None
        return super()._published_goals(observation)


@pytest.mark.parametrize("information", ["global", "monitoring"])
def test_cached_published_goals_follow_every_destruction(information):
    swarm = line([0, 100, 200, 300, 400, 500, 600, 700])
    scenario = Scenario("two waves", (DestructionEvent(step=0, indices=(2,)), DestructionEvent(step=6, indices=(5,))),
                        horizon=40)
    runs = [simulate(swarm, cls(), scenario=scenario, information=information, record_trajectory=True).trajectory
            for cls in (HERO, _UncachedHERO)]
    np.testing.assert_array_equal(runs[0], runs[1])
    # The wave at step 6 turns UAVs 4 and 6 towards where UAV 5 started: the step-6 move differs.
    assert not np.allclose(runs[0][6] - runs[0][5], runs[0][5] - runs[0][4])


@pytest.mark.slow
def test_morphica_centering_reproduces_the_published_cell_at_50_destroyed(morphica_cell):
    # MORPHICA's N = 1,000 table, HERO at D = 50: RMST 869.4, median 34.5 [11.0, 1799.0], 24/50
    # failures, in their logged steps (steps_to_connect - 1, censored at 1,799).
    steps, row = morphica_cell(lambda: HERO(centering="morphica"), "HERO", 50)
    assert round(steps.mean(), 1) == row.rmst_steps
    assert int((steps >= 1799).sum()) == row.failures
    assert tuple(np.round(np.percentile(steps, [25, 50, 75]), 1)) == (row.q1_steps, row.median_steps, row.q3_steps)
