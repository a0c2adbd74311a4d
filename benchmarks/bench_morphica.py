"""MORPHICA on its own N = 1,000 benchmark: steps to reconnect against the published table, and cost.

For each destroyed count D it flies ``usnet_opt.methods.morphica.MORPHICA`` (anchored at the
area's centre, as the published code) on the first cases of ``instance_set("morphica-n1000")``
with ``usnet_opt.sim.simulator.simulate`` (horizon 1,800) and converts each run to the published
log's convention: the published step is the 0-based index of the loop iteration after whose
move the swarm was connected (``Swarm.solve()``), i.e. ``steps_to_connect - 1``, and a run that
never reconnected is logged at 1,799. Per D it prints the sample's restricted mean (the mean of
the logged steps capped at 1,799, which is the published RMST when no run is censored), median,
quartiles and failures beside MORPHICA's published RMST [95% CI], median [Q1, Q3] and failures,
whether the sample's mean lies in the published CI, and the time per run (CPU and wall).

At D = 500 the published per-case steps of seed indices 0-49 are known
(``Logs/manuscript_revision/ablation/full_d500_100cases.txt`` at commit b151586, the 50 cases
of the main table's D = 500 row: their mean is its 120.5, their median its 113.5); the script
counts how many of the flown cases give exactly the published step.

Usage: python benchmarks/bench_morphica.py [--counts 50 200 500 800 950] [--cases 5]
       [--option KEY=VALUE ...] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

#: MORPHICA's published steps at D = 500 for seed indices 0-49 (= cases 0-49), full controller.
PUBLISHED_D500_STEPS = (
    113, 91, 114, 163, 146, 123, 104, 118, 110, 74, 157, 161, 97, 181, 60, 177, 119, 91, 161, 205, 143, 98, 89,
    120, 143, 151, 100, 96, 79, 97, 98, 76, 60, 100, 135, 86, 124, 126, 110, 138, 92, 140, 108, 110, 147, 127,
    222, 76, 168, 102,
)


def logged_step(steps_to_connect: int | None, censor_step: int) -> int:
    """The published log's step for a toolkit run (0-based; censored runs at ``censor_step``)."""
    if steps_to_connect is None:
        return censor_step
    return min(max(steps_to_connect - 1, 0), censor_step)


def fly(count: int, cases: int, options: dict) -> list[dict]:
    """Fly the first ``cases`` cases of ``count`` destroyed UAVs; one record per case."""
    from usnet_opt.methods.morphica import MORPHICA
    from usnet_opt.sim.instance_sets import instance_set
    from usnet_opt.sim.morphica_instances import SEED_INDEX_OFFSET
    from usnet_opt.sim.simulator import simulate

    benchmark = instance_set("morphica-n1000")
    swarm, link_model = benchmark.swarm(), benchmark.link_model()
    records = []
    for case in benchmark.cases(count)[:cases]:
        wall, cpu = time.perf_counter(), time.process_time()
        # The seed is the code's observation seed (seed index + 1725): its noise and lost links
        # are then the code's draws (a run without them draws nothing).
        result = simulate(swarm, MORPHICA(area=benchmark.area_m, **options), destroyed=list(case.destroyed),
                          horizon=benchmark.horizon, link_model=link_model, seed=case.seed_index + SEED_INDEX_OFFSET)
        records.append({"destroyed": count, "case": case.case, "seed_index": case.seed_index,
                        "steps_to_connect": result.steps_to_connect,
                        "logged_step": logged_step(result.steps_to_connect, benchmark.censor_step),
                        "healed": bool(result.healed), "wall_s": time.perf_counter() - wall,
                        "cpu_s": time.process_time() - cpu})
    return records


def summary(records: list[dict], published, *, exact: bool) -> dict:
    """The sample's statistics beside the published row."""
    steps = np.array([record["logged_step"] for record in records], dtype=float)
    q1, median, q3 = np.percentile(steps, [25, 50, 75])
    mean = float(steps.mean())
    row = {"destroyed": records[0]["destroyed"], "cases": len(steps), "mean": mean, "median": float(median),
           "q1": float(q1), "q3": float(q3), "failures": sum(not record["healed"] for record in records),
           "published_rmst": published.rmst_steps, "published_ci": [published.rmst_ci_low, published.rmst_ci_high],
           "published_median": published.median_steps, "published_q": [published.q1_steps, published.q3_steps],
           "published_failures": published.failures,
           "mean_in_ci": bool(published.rmst_ci_low <= round(mean, 1) <= published.rmst_ci_high),
           "cpu_s_median": statistics.median(record["cpu_s"] for record in records),
           "cpu_s_max": max(record["cpu_s"] for record in records),
           "wall_s_median": statistics.median(record["wall_s"] for record in records)}
    if exact and row["destroyed"] == 500:
        row["exact_d500"] = sum(record["logged_step"] == PUBLISHED_D500_STEPS[record["case"]] for record in records)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--counts", type=int, nargs="+", default=[50, 200, 500, 800, 950])
    parser.add_argument("--cases", type=int, default=5)
    parser.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                        help="a MORPHICA option (VALUE read as JSON when it can be), e.g. ablation=\"no-S\" or "
                             "delay_steps=3; the published columns stay those of the full, ideal controller")
    parser.add_argument("--json", type=Path, default=None, help="write every case's record and the rows here")
    args = parser.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from usnet_opt.commands._methods import parse_options
    from usnet_opt.sim.morphica_instances import morphica_published_table

    options = parse_options(args.option)

    published = {row.destroyed: row for row in morphica_published_table() if row.method == "MORPHICA"}
    print(f"# python {platform.python_version()}, {platform.machine()}, load {os.getloadavg()[0]:.2f}", file=sys.stderr)
    print("| D | cases | mean [published RMST, 95% CI] | in CI | median [Q1, Q3] | published median [Q1, Q3] "
          "| failures | CPU s per run, median (max) | wall s, median |")
    print("|---|---|---|---|---|---|---|---|---|")
    rows, every = [], []
    for count in args.counts:
        records = fly(count, args.cases, options)
        every.extend(records)
        row = summary(records, published[count], exact=not options)
        rows.append(row)
        exact = f" ({row['exact_d500']}/{row['cases']} cases exactly the published step)" if "exact_d500" in row else ""
        # With options the published columns are the ideal controller's: no verdict against them.
        in_ci = "-" if options else ("yes" if row["mean_in_ci"] else "no")
        print(f"| {count} | {row['cases']} | {row['mean']:.1f} [{row['published_rmst']}, {row['published_ci'][0]}-"
              f"{row['published_ci'][1]}]{exact} | {in_ci} | {row['median']:.1f} "
              f"[{row['q1']:.1f}, {row['q3']:.1f}] | {row['published_median']} [{row['published_q'][0]}, "
              f"{row['published_q'][1]}] | {row['failures']} ({row['published_failures']}) | {row['cpu_s_median']:.2f} "
              f"({row['cpu_s_max']:.2f}) | {row['wall_s_median']:.2f} |", flush=True)
    print(f"# load at the end {os.getloadavg()[0]:.2f}", file=sys.stderr)
    if args.json is not None:
        args.json.write_text(json.dumps({"options": options, "rows": rows, "cases": every}, indent=1))


if __name__ == "__main__":
    main()
