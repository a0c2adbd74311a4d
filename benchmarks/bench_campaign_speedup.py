"""Speed-up of a CPU-bound campaign slice on 1 and on N workers, and the threads each worker uses.

Runs the same slice twice through :func:`usnet_opt.campaign.run_campaign`, into a fresh
temporary store each time (nothing is reused), with ``--workers 1`` and with ``--workers N``
(default 2), and prints the wall times and their ratio (the target on a 2-core machine is
>= 1.7x). The wall times include starting the workers, as a real campaign pays them. Slices:

* ``synthetic``: trials of pure-Python integer work (``usnet_opt.campaign.examples:cpu_burn``),
  which hold one core each and touch no BLAS: the executor's parallelism alone;
* ``fig11``: a systematic sample (spread over methods and destroyed counts) of the paper
  profile's Fig. 11 trials, the campaign's bulk (20,900 of its trials).

It then runs ``thread_report`` trials on the N workers and prints what each worker process
allows (the thread variables, torch's intra-op threads, solver helper processes): with N workers
on N cores every one must say 1, or the workers oversubscribe the cores. The load average is
printed before and after: on a shared machine other jobs lower the speed-up.

Examples
--------
    .venv/bin/python benchmarks/bench_campaign_speedup.py
    .venv/bin/python benchmarks/bench_campaign_speedup.py --slice fig11 --trials 40 --json
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

TARGET = 1.7


def _slice(name: str, count: int, iterations: int) -> tuple[list[Any], Any]:
    from usnet_opt.campaign import Trial

    if name == "synthetic":
        trials = [Trial("burn", {"x": x, "iterations": iterations}, seed=x) for x in range(count)]
        return trials, "usnet_opt.campaign.examples:cpu_burn"
    from usnet_opt.campaign.estimate import sample_trials
    from validation.experiments import campaign_trials, trial_registry

    return sample_trials(campaign_trials("paper", only=[name]), count, seed=0), trial_registry()


def _timed_run(trials: list[Any], function: Any, executor: str, workers: int) -> dict[str, Any]:
    from usnet_opt.campaign import run_campaign

    with tempfile.TemporaryDirectory(prefix="usnet-speedup-") as folder:
        start = time.perf_counter()
        result = run_campaign(trials, function, Path(folder) / "r.sqlite", executor=executor, workers=workers,
                              progress=False)
        wall = time.perf_counter() - start
    if result.n_failed:
        raise SystemExit(f"{result.n_failed} trial(s) of the slice failed; the timing would be meaningless")
    return {"workers": workers, "wall_s": wall, "n_trials": result.n_ok}


def _threads(executor: str, workers: int) -> list[dict[str, Any]]:
    from usnet_opt.campaign import ResultStore, Trial, run_campaign

    trials = [Trial("threads", {"torch": True}, seed=seed) for seed in range(2 * workers)]
    with tempfile.TemporaryDirectory(prefix="usnet-threads-") as folder:
        path = Path(folder) / "r.sqlite"
        run_campaign(trials, "usnet_opt.campaign.examples:thread_report", path, executor=executor, workers=workers,
                     progress=False)
        with ResultStore(path) as store:
            reports = [record["metrics"] for record in store.records()]
    by_pid = {}
    for report in reports:
        by_pid[report["pid"]] = {"torch_threads": report["torch_threads"], "solver_processes": report["solver_processes"],
                                 **report["env"]}
    return [{"pid": pid, **values} for pid, values in sorted(by_pid.items())]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog="target: >= 1.7x with 2 workers on 2 cores")
    parser.add_argument("--slice", choices=("synthetic", "fig11"), default="synthetic",
                        help="what to run (default: %(default)s)")
    parser.add_argument("--trials", type=int, default=40, help="trials in the slice (default: %(default)s)")
    parser.add_argument("--iterations", type=int, default=2_500_000,
                        help="synthetic slice: integer steps per trial, about 0.5 s (default: %(default)s)")
    parser.add_argument("--workers", type=int, default=2, help="the parallel run's workers (default: %(default)s)")
    parser.add_argument("--executor", default="local", help="'local' (default) or 'dask-local'")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if args.trials < 1 or args.workers < 2 or args.iterations < 1:
        parser.error("--trials and --iterations must be >= 1 and --workers >= 2")
    if args.executor not in ("local", "dask-local"):
        parser.error(f"--executor must be 'local' or 'dask-local', got {args.executor!r}")

    trials, function = _slice(args.slice, args.trials, args.iterations)
    load_before = os.getloadavg()
    serial = _timed_run(trials, function, args.executor, 1)
    parallel = _timed_run(trials, function, args.executor, args.workers)
    load_after = os.getloadavg()
    threads = _threads(args.executor, args.workers)
    speedup = serial["wall_s"] / parallel["wall_s"]
    oversubscribed = [t for t in threads if t["torch_threads"] != 1 or t["OMP_NUM_THREADS"] != "1"]
    payload = {
        "slice": args.slice, "n_trials": len(trials), "executor": args.executor, "cpus": len(os.sched_getaffinity(0)),
        "runs": [serial, parallel], "speedup": speedup, "target": TARGET, "meets_target": speedup >= TARGET,
        "load_average_before": load_before, "load_average_after": load_after,
        "threads_per_worker": threads, "oversubscribed_workers": len(oversubscribed),
    }
    if args.json:
        json.dump(payload, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(f"slice {args.slice}: {len(trials)} trials, executor {args.executor}, {payload['cpus']} CPUs")
        for run in (serial, parallel):
            print(f"  {run['workers']} worker(s): {run['wall_s']:7.2f} s")
        print(f"  speed-up: {speedup:.2f}x (target >= {TARGET}x: {'met' if payload['meets_target'] else 'NOT met'})")
        print(f"  load average (1, 5, 15 min) before {tuple(round(v, 2) for v in load_before)}, "
              f"after {tuple(round(v, 2) for v in load_after)}")
        for entry in threads:
            print(f"  worker pid {entry['pid']}: torch threads {entry['torch_threads']}, OMP_NUM_THREADS "
                  f"{entry['OMP_NUM_THREADS']}, OPENBLAS_NUM_THREADS {entry['OPENBLAS_NUM_THREADS']}, MKL_NUM_THREADS "
                  f"{entry['MKL_NUM_THREADS']}, solver processes {entry['solver_processes']}")
        print(f"  oversubscribed workers: {len(oversubscribed)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
