"""Cost growth of the one-off repair path from 200 to 10,000 UAVs (issue 13).

For each swarm size n and destroyed share, each seed runs in a fresh Python process (so that its
peak RSS is its own; a 60-UAV warm-up first takes the imports and cvxpy's first compilation out
of the times): a seeded connected swarm at the paper's density, a uniform one-off UED, and
the four timed stages of :func:`validation.experiments.scale.measure_one_off_at_scale`
(generate, bound, the ``mst-socp`` plan, verify), then the improvement heuristic within its budget.
It prints the median time of each stage over the seeds, the peak RSS (largest over the seeds;
imports of numpy, scipy and cvxpy included), the log-log slope of each stage's median time
between consecutive sizes (1 is linear growth, 2 quadratic), and the heuristic's gap.

Targets (issue 13): n = 10,000 with 50% destroyed: generate < 5 s, bound < 1 s, plan < 10 s,
verify < 1 s, peak RSS < 2 GB; with 90% destroyed the heuristic returns within its budget
(10 s) and reports its gap.

Usage: python benchmarks/bench_scale.py [--sizes 200 1000 2000 5000 10000] [--fractions 0.5 0.9]
       [--repeats 3] [--heuristic-budget 10] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path

STAGES = ("generate_s", "bound_s", "plan_s", "verify_s", "heuristic_s")

_CHILD = """
import json, resource, sys
from validation.experiments.scale import measure_one_off_at_scale
n, fraction, seed, budget = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
measure_one_off_at_scale(60, 0.5, seed=seed, heuristic_time_limit_s=1.0)  # warm-up: imports, first cvxpy compile
record = measure_one_off_at_scale(n, fraction, seed=seed, heuristic_time_limit_s=budget).to_dict()
record["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps(record))
"""


def measure(n: int, fraction: float, seed: int, budget: float) -> dict:
    """One seed of one (size, share) in a fresh process; its record and peak RSS."""
    environment = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    root = Path(__file__).resolve().parents[1]
    done = subprocess.run([sys.executable, "-c", _CHILD, str(n), str(fraction), str(seed), str(budget)],
                          capture_output=True, text=True, env=environment, cwd=root, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"n={n} fraction={fraction} seed={seed} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def slope(small: tuple[int, float], large: tuple[int, float]) -> float | None:
    """d log t / d log n between two (n, median time) points (None if a time is not positive)."""
    (n1, t1), (n2, t2) = small, large
    if t1 <= 0 or t2 <= 0 or n1 == n2:
        return None
    return math.log(t2 / t1) / math.log(n2 / n1)


def summarise(rows: list[dict]) -> dict:
    """Medians of the stages, the worst RSS and the heuristic's outcomes of one (size, share)."""
    summary = {stage: statistics.median(row[stage] for row in rows) for stage in STAGES}
    summary["peak_rss_mb"] = max(row["peak_rss_mb"] for row in rows)
    summary["remaining"] = rows[0]["remaining"]
    summary["plan_gap"] = statistics.median(row["plan_gap"] if row["plan_gap"] is not None else math.inf for row in rows)
    summary["heuristic_gap"] = statistics.median(row["heuristic_gap"] for row in rows)
    summary["heuristic_stopped_by"] = sorted({row["heuristic_stopped_by"] for row in rows})
    summary["all_connected"] = all(row["plan_connected"] and row["verified_connected"] and row["heuristic_connected"]
                                   for row in rows)
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", type=int, nargs="+", default=[200, 1000, 2000, 5000, 10000])
    parser.add_argument("--fractions", type=float, nargs="+", default=[0.5, 0.9])
    parser.add_argument("--repeats", type=int, default=3, help="seeds per size and share (median reported)")
    parser.add_argument("--heuristic-budget", type=float, default=10.0, help="seconds (the heuristic's default)")
    parser.add_argument("--json", metavar="PATH", help="also write every record and summary to PATH")
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error(f"--repeats must be at least 1, got {args.repeats}")

    print(f"machine: {platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}; "
          f"median of {args.repeats} seeds, each in a fresh process")
    results: dict = {"machine": platform.platform(), "cpus": os.cpu_count(), "repeats": args.repeats, "cases": []}
    total = len(args.fractions) * len(args.sizes) * args.repeats
    done = 0
    for fraction in args.fractions:
        print(f"\n{fraction:.0%} destroyed")
        header = (f"{'n':>6} {'left':>5} {'generate':>9} {'bound':>8} {'plan':>8} {'verify':>8} {'RSS MB':>7} "
                  f"{'plan gap':>9} {'heuristic':>10} {'its gap':>8}  stopped by")
        print(header)
        previous: dict | None = None
        for n in args.sizes:
            rows = []
            for seed in range(args.repeats):
                rows.append(measure(n, fraction, seed, args.heuristic_budget))
                done += 1
                print(f"  [{done}/{total}] n={n} seed={seed} done", file=sys.stderr, flush=True)
            summary = summarise(rows)
            slopes = None if previous is None else {
                stage: slope((previous["n"], previous[stage]), (n, summary[stage])) for stage in STAGES}
            summary.update({"n": n, "destroyed_fraction": fraction, "slopes_from_previous": slopes})
            results["cases"].append({**summary, "records": rows})
            print(f"{n:>6} {summary['remaining']:>5} {summary['generate_s']:>8.3f}s {summary['bound_s']:>7.3f}s "
                  f"{summary['plan_s']:>7.3f}s {summary['verify_s']:>7.3f}s {summary['peak_rss_mb']:>7.0f} "
                  f"{summary['plan_gap']:>9.2%} {summary['heuristic_s']:>9.2f}s {summary['heuristic_gap']:>8.2%}  "
                  f"{', '.join(summary['heuristic_stopped_by'])}"
                  + ("" if summary["all_connected"] else "  NOT ALL CONNECTED"))
            if slopes is not None:
                print("       slope " + "  ".join(f"{stage[:-2]} {value:.2f}" if value is not None else f"{stage[:-2]} -"
                                              for stage, value in slopes.items()))
            previous = summary
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))
        print(f"\nwrote {args.json}")


if __name__ == "__main__":
    main()
