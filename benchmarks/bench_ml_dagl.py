"""ML-DAGL on MORPHICA's benchmark: fidelity against the published table, time per plan, and
which start (seeded random or pre-trained) gives better plans per second (issue 28, point 3).

Sections (``--section``):

* ``fidelity``: fly ``ml-dagl`` (defaults: the ``benchmark`` preset, MORPHICA's copy of the code;
  ``--options`` adds constructor options, e.g. the benchmark's area as the experiment
  ``validation/experiments/morphica_n1000.py`` passes it) on the first ``--cases`` cases of each
  ``--destroyed`` count of the ``morphica-N`` instance set with ``usnet_opt.sim.simulator.simulate``
  (horizon ``int(0.8 W)``, 1,800 steps at N = 1,000, the destroyed UAVs' last positions known),
  seeded by the case number as the experiment is (``--seed`` fixes one seed for every case). A
  run is logged in the published convention (``benchmark_step``: the toolkit's
  ``steps_to_connect - 1``, censored at 1,799; ``benchmark_healed``: logged below the censoring
  step). One JSON line per case is appended to ``--out`` (resumable: cases already there are
  skipped, so several processes over disjoint counts can share it), with the plan's J_s, the
  training steps run, the plan's wall and CPU time and the load average before and after. Then
  per count: RMST with its bootstrap 95% CI (``reports.statistics.censored_summary``, MORPHICA's
  bootstrap seed), median, quartiles and failures beside the published row, and whether the
  RMST lies inside the published CI.
* ``pretraining``: a network pre-trained on-line on ``--train-cases`` draws of the same swarm
  disjoint from the benchmark's cases (seed indices from ``--train-offset`` = 5000 on; the
  benchmark's cases use seed indices up to 324 at N = 200 and 130 at N = 1,000), case after
  case, keeping the weights of the last connected best iterate (written to ``--weights`` as
  safetensors, or read from there when the file exists); then each test case is planned from
  the seeded random start (the default ``benchmark`` preset), from the pre-trained start with
  the same preset, and from the pre-trained start with ML-DAGL's 50 steps; printed per plan:
  J_s, whether the best iterate is connected, the steps run and the CPU time.
* ``eigen-count``: plan the cases again and compute the algebraic connectivity of each plan's
  link graph and the cluster count under the code's rule (float32 Laplacian eigenvalues below
  1e-4): a connected plan the code would count as split.

Example (quote the printed output; the fidelity section at N = 1,000 takes about 1-2 CPU
minutes per case, 5-9 times that in wall time on a 2-core machine at load 5-20)::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_ml_dagl.py --section fidelity --n 1000 \\
        --destroyed 50 200 500 800 950 --cases 3 --options '{"threads": 1, "area": [2250, 2250, 100]}' \\
        --out /tmp/ml_dagl_n1000.jsonl
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_ml_dagl.py --section pretraining --n 200 \\
        --destroyed 20 100 180 --cases 2 --train-cases 6 --weights /tmp/ml_dagl_n200.safetensors \\
        --out /tmp/ml_dagl_pretraining.jsonl
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

#: The bootstrap seed of the RMST intervals: MORPHICA's, as bench_morphica_fidelity uses it.
BOOTSTRAP_SEED = 20261009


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
    from reports.statistics import censored_summary
    from usnet_opt.methods.ml_dagl import MLDAGL
    from usnet_opt.sim.instance_sets import instance_set
    from usnet_opt.sim.morphica_instances import benchmark_healed, benchmark_step, morphica_published_table
    from usnet_opt.sim.simulator import simulate

    benchmark = instance_set(f"morphica-n{args.n}")
    out = Path(args.out)
    options = json.loads(args.options)
    key = json.dumps(options, sort_keys=True)
    for count in args.destroyed:
        for number in range(args.cases):
            # The experiment's seed: the case number, unless --seed fixes one for every case.
            seed = number if args.seed is None else args.seed
            # Read again before each case, so that runs over other counts can share the file.
            done = {(r["n"], r["destroyed"], r["case"], r["options"], r["seed"]) for r in _records(out)
                    if r["section"] == "fidelity"}
            if (args.n, count, number, key, seed) in done:
                continue
            case = benchmark.case(count, number)
            timed = _Timed(MLDAGL(**options))
            load_before = _load()
            start = time.perf_counter()
            result = simulate(benchmark.swarm(), benchmark.prepare(timed.method), destroyed=list(case.destroyed),
                              horizon=benchmark.horizon, link_model=benchmark.link_model(), seed=seed)
            plan = timed.method._plans[0]
            record = {
                "section": "fidelity", "n": args.n, "destroyed": count, "case": number, "seed_index": case.seed_index,
                "options": key, "seed": seed, "steps_to_connect": result.steps_to_connect,
                "benchmark_steps": benchmark_step(result.steps_to_connect, benchmark),
                "benchmark_healed": benchmark_healed(result.steps_to_connect, benchmark),
                "plan_J_s_m": plan.J_s_m, "plan_connected": plan.connected,
                "plan_wall_s": plan.wall_time_s, "plan_cpu_s": timed.cpu_s[0], "run_wall_s": time.perf_counter() - start,
                "episodes_run": plan.info.get("episodes_run"), "best_episode": plan.info.get("best_episode"),
                "best_clusters": plan.info.get("best_clusters"), "hops": plan.info.get("hops"),
                "fallback_used": plan.info.get("fallback_used"), "load_before": load_before, "load_after": _load(),
            }
            _append(out, record)
            print(json.dumps(record), flush=True)
    published = {row.destroyed: row for row in morphica_published_table() if row.method == "ML-DAGL"}
    rows = [r for r in _records(out) if r["section"] == "fidelity" and r["n"] == args.n and r["options"] == key
            and (args.seed is None or r["seed"] == args.seed)]
    seeds = "the case number" if args.seed is None else args.seed
    print(f"\nML-DAGL at N = {args.n}, options {key}, seed {seeds}: steps to reconnect (this toolkit) against the "
          "published table")
    print("| D | n | logged step per case | RMST [95% CI] | median [Q1, Q3] | failed | published RMST [95% CI] | "
          "published median [Q1, Q3] | published failed | inside | plan J_s (m) | plan CPU s (median) | load |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    inside_count = 0
    for count in sorted({r["destroyed"] for r in rows}):
        mine = sorted((r for r in rows if r["destroyed"] == count), key=lambda r: r["case"])
        steps = np.array([r["benchmark_steps"] for r in mine], dtype=float)
        stats = censored_summary(steps, [bool(r["benchmark_healed"]) for r in mine], benchmark.censor_step,
                                 seed=BOOTSTRAP_SEED)
        low, high = stats.restricted_mean_interval
        q1, median, q3 = np.percentile(steps, [25, 50, 75])
        row = published.get(count)
        inside = row is not None and row.rmst_ci_low <= stats.restricted_mean <= row.rmst_ci_high
        inside_count += inside
        theirs = (f"{row.rmst_steps} [{row.rmst_ci_low}, {row.rmst_ci_high}] | {row.median_steps} "
                  f"[{row.q1_steps}, {row.q3_steps}] | {row.failures}/{row.cases}") if row is not None else "- | - | -"
        loads = [load for r in mine for load in (r["load_before"], r["load_after"])]
        print(f"| {count} | {stats.n} | {[int(step) for step in steps]} | {stats.restricted_mean:.1f} [{low:.1f}, "
              f"{high:.1f}] | {median:.1f} [{q1:.1f}, {q3:.1f}] | {stats.failures}/{stats.n} | {theirs} | "
              f"{'yes' if inside else 'no'} | {[round(r['plan_J_s_m'], 1) for r in mine]} | "
              f"{statistics.median(r['plan_cpu_s'] for r in mine):.1f} | {min(loads):.1f}-{max(loads):.1f} |")
    print(f"\nRMST inside the published 95% CI at {inside_count} of {len({r['destroyed'] for r in rows})} D")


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


def _pretrain(args: argparse.Namespace, swarm: np.ndarray, link_model) -> tuple[dict[str, Any] | None, float]:
    """The on-line training run case after case on one network; the start of each case and the
    result are the weights of the last best iterate that was connected (the code's commented-out
    save rule: keep a state whose output is connected)."""
    from usnet_opt.methods._mdsg_common import torch_threads
    from usnet_opt.methods.ml_dagl import MLDAGL

    planner = MLDAGL(threads=1)
    state = None
    cpu = 0.0
    for index, count, destroyed in _disjoint_training_cases(args.n, args.destroyed, args.train_cases, args.train_offset):
        alive = np.ones(len(swarm), bool)
        alive[destroyed] = False
        start = time.process_time()
        with torch_threads(1):
            trained = planner.online_training(swarm[alive], swarm[~alive], link_model=link_model, seed=index,
                                              initial_state=state)
        cpu += time.process_time() - start
        connected = trained.info["best_clusters"] == 1
        if connected:
            state = trained.best_state
        print(f"pre-training on seed index {index} (D = {count}): best loss {trained.info['best_loss']:.1f}, "
              f"connected {connected}, {trained.info['episodes_run']} steps", flush=True)
    return state, cpu


def pretraining(args: argparse.Namespace) -> None:
    from safetensors.torch import load_file, save_file

    from usnet_opt.methods._mdsg_common import torch_threads
    from usnet_opt.methods.ml_dagl import MLDAGL
    from usnet_opt.sim.instance_sets import instance_set

    benchmark = instance_set(f"morphica-n{args.n}")
    swarm = benchmark.swarm()
    link_model = benchmark.link_model()
    out = Path(args.out)
    weights = Path(args.weights)
    if weights.exists():
        state, pretraining_cpu = load_file(str(weights)), float("nan")
        print(f"pre-trained start read from {weights}")
    else:
        state, pretraining_cpu = _pretrain(args, swarm, link_model)
        if state is None:
            raise SystemExit("no pre-training case gave a connected best iterate")
        save_file({name: tensor.contiguous() for name, tensor in state.items()}, str(weights))
        print(f"pre-training CPU time: {pretraining_cpu:.1f} s over {args.train_cases} cases; weights in {weights}")
    starts = {"random/benchmark": (MLDAGL(threads=1), None),
              "pretrained/benchmark": (MLDAGL(threads=1), state),
              "pretrained/50-steps": (MLDAGL(threads=1, early_stop=False, episodes=50), state)}
    for count in args.test_destroyed or args.destroyed:
        for number in range(args.cases):
            case = benchmark.case(count, number)
            alive = np.ones(len(swarm), bool)
            alive[list(case.destroyed)] = False
            for name, (method, initial) in starts.items():
                if args.starts and name not in args.starts:
                    continue
                start = time.process_time()
                with torch_threads(1):
                    trained = method.online_training(swarm[alive], swarm[~alive], link_model=link_model,
                                                     seed=0 if args.seed is None else args.seed,
                                                     initial_state=initial)
                cpu = time.process_time() - start
                js = float(np.linalg.norm(trained.targets - swarm[alive], axis=1).max())
                record = {"section": "pretraining", "n": args.n, "destroyed": count, "case": number, "start": name,
                          "weights": str(weights), "J_s_m": js, "connected": trained.info["best_clusters"] == 1,
                          "cpu_s": cpu, "episodes_run": trained.info["episodes_run"],
                          "best_episode": trained.info["best_episode"], "load": _load(),
                          "pretraining_cpu_s": pretraining_cpu}
                _append(out, record)
                print(json.dumps(record), flush=True)


def eigen_count(args: argparse.Namespace) -> None:
    """Would the code's cluster count accept this toolkit's plans? The code counts the float32
    Laplacian's eigenvalues below 1e-4; a connected plan whose algebraic connectivity is below
    that counts as two or more clusters there, so the code would have kept an earlier iterate."""
    import torch

    from usnet_opt.graph import adjacency, laplacian
    from usnet_opt.methods.ml_dagl import MLDAGL
    from usnet_opt.sim.instance_sets import instance_set

    benchmark = instance_set(f"morphica-n{args.n}")
    swarm = benchmark.swarm()
    out = Path(args.out)
    for count in args.destroyed:
        for number in range(args.cases):
            case = benchmark.case(count, number)
            alive = np.ones(len(swarm), bool)
            alive[list(case.destroyed)] = False
            seed = number if args.seed is None else args.seed
            plan = MLDAGL(**json.loads(args.options)).plan_after(swarm[alive], swarm[~alive],
                                                                 link_model=benchmark.link_model(), seed=seed)
            matrix = np.asarray(laplacian(np.asarray(adjacency(plan.targets, benchmark.link_model(),
                                                                  representation="dense"), dtype=float)))
            exact = np.linalg.eigvalsh(matrix)
            single = torch.linalg.eigvalsh(torch.as_tensor(matrix, dtype=torch.float32)).numpy()
            record = {"section": "eigen-count", "n": args.n, "destroyed": count, "case": number, "seed": seed,
                      "plan_J_s_m": plan.J_s_m, "connected": plan.connected,
                      "algebraic_connectivity": float(exact[1]) if len(exact) > 1 else None,
                      "code_cluster_count": int(np.sum(single < 1e-4)),
                      "code_smallest_eigenvalues": [float(value) for value in single[:3]], "load": _load()}
            _append(out, record)
            print(json.dumps(record), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--section", choices=("fidelity", "pretraining", "eigen-count"), required=True)
    parser.add_argument("--n", type=int, default=1000, help="swarm size of the morphica-N instance set")
    parser.add_argument("--destroyed", type=int, nargs="+", default=[50, 200, 500, 800, 950])
    parser.add_argument("--cases", type=int, default=3, help="first cases per destroyed count")
    parser.add_argument("--seed", type=int, default=None,
                        help="the run's seed (the network's initialisation); default: the case number, as the experiment")
    parser.add_argument("--options", default='{"threads": 1}', help="MLDAGL options as JSON")
    parser.add_argument("--train-cases", type=int, default=6)
    parser.add_argument("--train-offset", type=int, default=5000)
    parser.add_argument("--weights", default="/tmp/ml_dagl_pretrained.safetensors",
                        help="pretraining: the pre-trained start (read when it exists, else trained and written)")
    parser.add_argument("--starts", nargs="*", default=None,
                        choices=("random/benchmark", "pretrained/benchmark", "pretrained/50-steps"),
                        help="pretraining: the starts compared (default: all three)")
    parser.add_argument("--test-destroyed", type=int, nargs="*", default=None,
                        help="pretraining: the destroyed counts of the test cases (default: --destroyed)")
    parser.add_argument("--out", required=True, help="JSON-lines file (appended; fidelity resumes from it)")
    args = parser.parse_args()
    {"fidelity": fidelity, "pretraining": pretraining, "eigen-count": eigen_count}[args.section](args)


if __name__ == "__main__":
    main()
