"""ML-DAGL on MORPHICA's benchmark: fidelity against the published table, time per plan, and
which start (seeded random or pre-trained) gives better plans per second (issue 28, point 3).

Sections (``--section``):

* ``fidelity``: fly ``ml-dagl`` (defaults: the ``benchmark`` preset, MORPHICA's copy of the code)
  on the first ``--cases`` cases of each ``--destroyed`` count of the ``morphica-N`` instance set
  with ``usnet_opt.sim.simulator.simulate`` (horizon ``int(0.8 W)``, 1,800 steps at N = 1,000,
  the destroyed UAVs' last positions known), and print per count the steps to reconnect beside
  the published RMST [95% CI] and median. The published step is their loop index, censored at
  1,799; a run is scored here as ``steps_to_connect`` (the first step t with one cluster), or the
  censor step when it never reconnects, and the median and mean (the RMST of uncensored-at-tau
  samples is their mean of min(step, tau)) over the cases are printed. One JSON line per case
  is appended to ``--out`` (resumable: cases already there are skipped), with the plan's J_s,
  the training steps run, the plan's wall and CPU time and the load average.
* ``pretraining``: a network pre-trained on-line on ``--train-cases`` draws of the same swarm
  disjoint from the benchmark's cases (seed indices from ``--train-offset`` on, far beyond the
  first 50 disconnecting draws of any count), then each test case is planned from that start
  and from the seeded random start; printed: the plans' J_s, connectivity and CPU time.

Example (quote the printed output; the fidelity section at N = 1,000 takes about 2-3 CPU
minutes per case, several times that in wall time on a busy 2-core machine)::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_ml_dagl.py --section fidelity --n 1000 \\
        --destroyed 50 200 500 800 950 --cases 3 --out /tmp/ml_dagl_n1000.jsonl
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_ml_dagl.py --section pretraining --n 200 \\
        --destroyed 20 100 180 --cases 2 --train-cases 6 --out /tmp/ml_dagl_pretraining.jsonl
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np


def _load() -> float:
    return os.getloadavg()[0]


def _records(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def _append(path: Path, record: dict[str, Any]) -> None:
    with path.open("a") as handle:
        handle.write(json.dumps(record) + "\n")


class _Timed:
    """Wraps an MLDAGL so that each plan's CPU time is recorded (process_time, this process)."""

    def __init__(self, method) -> None:
        self.method = method
        self.cpu_s: list[float] = []
        original = method.plan_targets

        def timed(*args, **kwargs):
            start = time.process_time()
            try:
                return original(*args, **kwargs)
            finally:
                self.cpu_s.append(time.process_time() - start)

        method.plan_targets = timed


def fidelity(args: argparse.Namespace) -> None:
    from usnet_opt.methods.ml_dagl import MLDAGL
    from usnet_opt.sim.instance_sets import instance_set
    from usnet_opt.sim.morphica_instances import morphica_published_table
    from usnet_opt.sim.simulator import simulate

    benchmark = instance_set(f"morphica-n{args.n}")
    out = Path(args.out)
    done = {(r["n"], r["destroyed"], r["case"], r["options"]) for r in _records(out) if r["section"] == "fidelity"}
    options = json.loads(args.options)
    key = json.dumps(options, sort_keys=True)
    for count in args.destroyed:
        for number in range(args.cases):
            if (args.n, count, number, key) in done:
                continue
            case = benchmark.case(count, number)
            timed = _Timed(MLDAGL(**options))
            load_before = _load()
            start = time.perf_counter()
            result = simulate(benchmark.swarm(), timed.method, destroyed=list(case.destroyed), horizon=benchmark.horizon,
                              link_model=benchmark.link_model(), seed=args.seed)
            plan = timed.method._plans[0]
            record = {
                "section": "fidelity", "n": args.n, "destroyed": count, "case": number, "seed_index": case.seed_index,
                "options": key, "seed": args.seed, "steps_to_connect": result.steps_to_connect,
                "scored_step": result.steps_to_connect if result.steps_to_connect is not None else benchmark.censor_step,
                "plan_js_m": plan.max_displacement, "plan_connected": plan.connected,
                "plan_wall_s": plan.wall_time_s, "plan_cpu_s": timed.cpu_s[0], "run_wall_s": time.perf_counter() - start,
                "episodes_run": plan.info.get("episodes_run"), "best_episode": plan.info.get("best_episode"),
                "hops": plan.info.get("hops"), "fallback_used": plan.info.get("fallback_used"),
                "load_before": load_before, "load_after": _load(),
            }
            _append(out, record)
            print(json.dumps(record), flush=True)
    published = {row.destroyed: row for row in morphica_published_table() if row.method == "ML-DAGL"}
    rows = [r for r in _records(out) if r["section"] == "fidelity" and r["n"] == args.n and r["options"] == key]
    print(f"\nML-DAGL at N = {args.n}, options {key}: steps to reconnect (this toolkit) against the published table")
    print("| D | cases | steps per case | mean | median | published RMST [95% CI] | published median [Q1, Q3] |"
          " plan J_s (m) | plan CPU s (median) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for count in sorted({r["destroyed"] for r in rows}):
        mine = sorted((r for r in rows if r["destroyed"] == count), key=lambda r: r["case"])
        steps = [r["scored_step"] for r in mine]
        row = published.get(count)
        theirs = (f"{row.rmst_steps} [{row.rmst_ci_low}, {row.rmst_ci_high}] | {row.median_steps} "
                  f"[{row.q1_steps}, {row.q3_steps}]") if row is not None else "- | -"
        print(f"| {count} | {len(mine)} | {steps} | {statistics.mean(steps):.1f} | {statistics.median(steps):.1f} | "
              f"{theirs} | {[round(r['plan_js_m'], 1) for r in mine]} | "
              f"{statistics.median(r['plan_cpu_s'] for r in mine):.1f} |")


def _disjoint_training_cases(benchmark_n: int, counts: list[int], how_many: int, offset: int):
    """Draws of the benchmark's rule at seed indices from ``offset`` on that disconnect the swarm."""
    from usnet_opt.graph import is_connected
    from usnet_opt.sim.morphica_instances import benchmark_destroyed, benchmark_link_model, benchmark_swarm

    swarm = benchmark_swarm(benchmark_n)
    link_model = benchmark_link_model()
    found = []
    index = offset
    while len(found) < how_many:
        count = counts[len(found) % len(counts)]
        destroyed = benchmark_destroyed(index, count, n_uavs=benchmark_n)
        if not is_connected(np.delete(swarm, destroyed, axis=0), link_model):
            found.append((index, count, destroyed))
        index += 1
    return found


def pretraining(args: argparse.Namespace) -> None:
    import torch

    from usnet_opt.methods._mdsg_common import torch_threads
    from usnet_opt.methods.ml_dagl import MLDAGL
    from usnet_opt.sim.instance_sets import instance_set

    benchmark = instance_set(f"morphica-n{args.n}")
    swarm = benchmark.swarm()
    link_model = benchmark.link_model()
    out = Path(args.out)
    planner = MLDAGL(threads=1)
    # Pre-training: the on-line training run case after case on one network, keeping the weights
    # of the last case's best connected iterate (the code's commented-out save rule: keep a
    # state whose output is connected).
    state = None
    pretraining_cpu = 0.0
    for index, count, destroyed in _disjoint_training_cases(args.n, args.destroyed, args.train_cases, args.train_offset):
        alive = np.ones(len(swarm), bool)
        alive[destroyed] = False
        start = time.process_time()
        with torch_threads(1):
            trained = planner.online_training(swarm[alive], swarm[~alive], link_model=link_model, seed=index,
                                              initial_state=state)
        pretraining_cpu += time.process_time() - start
        if trained.best_state is not None:
            state = trained.best_state
        print(f"pre-training on seed index {index} (D = {count}): best loss {trained.info['best_loss']:.1f}, "
              f"connected {trained.info['best_clusters'] == 1}", flush=True)
    print(f"pre-training CPU time: {pretraining_cpu:.1f} s over {args.train_cases} cases")
    starts = {"random/benchmark": (MLDAGL(threads=1), None),
              "pretrained/benchmark": (MLDAGL(threads=1), state),
              "pretrained/50-steps": (MLDAGL(threads=1, early_stop=False, episodes=50), state)}
    for count in args.destroyed:
        for number in range(args.cases):
            case = benchmark.case(count, number)
            alive = np.ones(len(swarm), bool)
            alive[list(case.destroyed)] = False
            for name, (method, initial) in starts.items():
                start = time.process_time()
                with torch_threads(1):
                    trained = method.online_training(swarm[alive], swarm[~alive], link_model=link_model, seed=args.seed,
                                                     initial_state=initial)
                cpu = time.process_time() - start
                js = float(np.linalg.norm(trained.targets - swarm[alive], axis=1).max())
                record = {"section": "pretraining", "n": args.n, "destroyed": count, "case": number, "start": name,
                          "js_m": js, "connected": trained.info["best_clusters"] == 1, "cpu_s": cpu,
                          "episodes_run": trained.info["episodes_run"], "load": _load(),
                          "pretraining_cpu_s": pretraining_cpu, "train_cases": args.train_cases}
                _append(out, record)
                print(json.dumps(record), flush=True)
    del torch


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--section", choices=("fidelity", "pretraining"), required=True)
    parser.add_argument("--n", type=int, default=1000, help="swarm size of the morphica-N instance set")
    parser.add_argument("--destroyed", type=int, nargs="+", default=[50, 200, 500, 800, 950])
    parser.add_argument("--cases", type=int, default=3, help="first cases per destroyed count")
    parser.add_argument("--seed", type=int, default=0, help="the run's seed (the network's initialisation)")
    parser.add_argument("--options", default='{"threads": 1}', help="MLDAGL options as JSON")
    parser.add_argument("--train-cases", type=int, default=6)
    parser.add_argument("--train-offset", type=int, default=5000)
    parser.add_argument("--out", required=True, help="JSON-lines file (appended; fidelity resumes from it)")
    args = parser.parse_args()
    (fidelity if args.section == "fidelity" else pretraining)(args)


if __name__ == "__main__":
    main()
