"""Benchmarks of the foundation issue's targets (median of repeated runs).

1. d_min: MST bottleneck versus the literal Algorithm 1 at n = 200 (same value to 1e-9,
   target speed-up >= 1000x).
2. Number of clusters for N = 10,000 UAVs on the sparse KD-tree path (target < 0.5 s).
3. A 450-step one-off simulation with CEN at N = 200 (target < 1 s).

Usage: python benchmarks/bench_foundation.py [--repeats 7] [--json]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time

import numpy as np

from usnet_opt.graph import min_virtual_distance, min_virtual_distance_literal, number_of_clusters
from usnet_opt.sim.simulator import simulate
from usnet_opt.sim.ued import destroy_breaking
from usnet_opt.swarm import generate_connected_swarm


def _time(function, repeats: int) -> tuple[float, object]:
    times, value = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        value = function()
        times.append(time.perf_counter() - start)
    return statistics.median(times), value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results: dict[str, object] = {"machine": f"{platform.processor() or platform.machine()}, {platform.python_version()}"}

    # 1. d_min on damaged 200-UAV layouts (d_min > 120 m, as Algorithm 1 sees them) and on the
    # intact swarm; literal Algorithm 1 timed once per layout (it is slow), MST version median.
    swarm = generate_connected_swarm(200, seed=0)
    ratios, rows = [], []
    for seed in range(3):
        layout = np.random.default_rng(seed).uniform(0, 1, (200, 3)) * [1000, 1000, 100]
        literal_time, literal_value = _time(lambda: min_virtual_distance_literal(layout), 1)
        fast_time, fast_value = _time(lambda: min_virtual_distance(layout), max(args.repeats, 20))
        assert abs(literal_value - fast_value) <= 1e-9, (literal_value, fast_value)
        ratios.append(literal_time / fast_time)
        rows.append({"seed": seed, "d_min_m": fast_value, "literal_s": literal_time, "mst_s": fast_time, "speedup": literal_time / fast_time})
    results["d_min"] = {"n": 200, "layouts": rows, "median_speedup": statistics.median(ratios)}

    # 2. clusters for N = 10,000 (sparse path), density like the paper's swarm (~200 per 1000x1000x100).
    big = np.random.default_rng(1).uniform(0, 1, (10_000, 3)) * [7071, 7071, 100]
    cluster_time, count = _time(lambda: number_of_clusters(big), args.repeats)
    results["clusters_10000"] = {"median_s": cluster_time, "clusters": count}

    # 3. one-off 450-step CEN simulation at N = 200 (100 destroyed, disconnecting).
    destroyed = destroy_breaking(swarm, 100, seed=1)
    sim_time, outcome = _time(lambda: simulate(swarm, "cen", destroyed=destroyed, seed=1), args.repeats)
    results["cen_450_steps"] = {
        "median_s": sim_time,
        "steps_to_connect": outcome.steps_to_connect,
        "horizon": outcome.horizon,
    }

    if args.json:
        print(json.dumps(results, indent=2))
    else:
        print(f"machine: {results['machine']}")
        for row in rows:
            print(
                f"d_min seed {row['seed']}: {row['d_min_m']:.3f} m  literal {row['literal_s']:.3f} s  "
                f"MST {row['mst_s'] * 1e3:.3f} ms  speed-up {row['speedup']:.0f}x"
            )
        print(f"d_min median speed-up: {results['d_min']['median_speedup']:.0f}x (target >= 1000x)")
        print(f"clusters, N = 10,000 (sparse): {cluster_time * 1e3:.1f} ms median, {count} clusters (target < 500 ms)")
        print(
            f"CEN one-off, N = 200, 450 steps: {sim_time * 1e3:.1f} ms median "
            f"(connected after {outcome.steps_to_connect} steps) (target < 1000 ms)"
        )


if __name__ == "__main__":
    main()
