"""The one-off path at 5,000 remaining UAVs builds no n x n array (issue 13).

Generation, the certified bounds, the MST tree SOCP, one round of the improvement heuristic and the
plan check run under ``tracemalloc`` (numpy's buffers are traced) after a small warm-up run, so
that the imports of cvxpy and pandas do not count. n^2 floats at n = 5,000 are 200 MB; the path
stays more than ten times below that.
"""

from __future__ import annotations

import tracemalloc

import numpy as np

from solvers.bounds import lower_bounds
from solvers.tree_socp import closest_crossing_pairs, improved_tree_socp
from usnet_opt.sim.ued import destroy_random
from usnet_opt.swarm import generate_connected_swarm, paper_density_box
from validation.check import check_plan

N_REMAINING = 5000
N_SQUARED_FLOAT_BYTES = N_REMAINING**2 * 8


def _one_off_path(n: int, seed: int):
    swarm = generate_connected_swarm(n, seed=seed, box=paper_density_box(n))
    remaining = np.delete(swarm, destroy_random(n, n // 2, seed=seed), axis=0)
    bound = lower_bounds(remaining)
    plan = improved_tree_socp(remaining, lower_bound=bound.value, max_rounds=1, time_limit=60)
    return remaining, check_plan(remaining, plan.targets)


def _peak_bytes(function, *args):
    tracemalloc.start()
    try:
        result = function(*args)
        return result, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_the_one_off_path_at_5000_remaining_uavs_stays_far_below_n_squared_floats():
    _one_off_path(100, seed=1)
    (remaining, check), peak = _peak_bytes(_one_off_path, 2 * N_REMAINING, 2)
    assert remaining.shape == (N_REMAINING, 3)
    assert check.connected and check.gap is not None and check.gap >= 0.0
    assert peak < N_SQUARED_FLOAT_BYTES / 10, f"peak {peak / 1e6:.1f} MB"


def test_swap_candidates_between_two_halves_of_5000_uavs_need_no_cross_distance_matrix():
    rng = np.random.default_rng(0)
    positions = rng.uniform(0, 1, (N_REMAINING, 3)) * [7000, 7000, 100]
    left, right = np.arange(0, N_REMAINING, 2), np.arange(1, N_REMAINING, 2)
    closest_crossing_pairs(positions[:10], np.arange(5), np.arange(5, 10), 3)
    pairs, peak = _peak_bytes(closest_crossing_pairs, positions, left, right, 3)
    assert len(pairs) == 3
    # |left| x |right| distances alone would be 50 MB.
    assert peak < len(left) * len(right) * 8 / 10, f"peak {peak / 1e6:.1f} MB"
