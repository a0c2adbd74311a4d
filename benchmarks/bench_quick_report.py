"""The README's main job, timed: ``usnet-opt report --profile quick --out report`` in a fresh folder.

The current checkout is cloned (``git clone``, its committed HEAD) into a new temporary folder,
so that nothing of this working tree (a store, a report, caches) is reused, and the job runs
there with ``--json``, whose summary gives the campaign's and the rendering's wall and CPU
seconds (CPU: the command's process and its local worker processes). With ``--install`` the
README's install command first makes a fresh virtual environment in the clone
(``python3 -m venv .venv && .venv/bin/pip install -c constraints.txt -e ".[test,dask]"``), timed
(wall and CPU of pip and its children), and the job runs with that environment's ``usnet-opt``;
without it the job runs with this interpreter (``python -m usnet_opt.cli``) from the clone.
``--rerun`` runs the job a second time on the same store (every trial reused: rendering only).

``--per-trial`` instead runs every trial of the quick campaign one after the other in this
process (no store, no report) and prints the CPU seconds (``time.process_time()``) per experiment
and label: what the campaign's CPU time is made of. The trials share this process's imports and
caches, so the first trial of each kind carries them; ``--only`` restricts it to some experiments.

Load averages are printed before and after each run and go into the table: wall times on a
shared machine are only as good as its load; CPU seconds are the better measure there. The
column "quiet estimate s" is what the CPU seconds imply on idle cores: the campaign's CPU
seconds spread over its workers, plus the rendering's (one process), plus the command's start;
it is an estimate, not a measurement (a campaign's last trials may leave a worker idle, and a
time-limited solver uses more CPU seconds on an idle machine than on a busy one). The quick
profile's target: campaign and rendering in at most 2 minutes of wall time on 2 quiet cores.

Usage: python benchmarks/bench_quick_report.py [--install] [--rerun] [--workers N] [--keep]
       [--json PATH]
       python benchmarks/bench_quick_report.py --per-trial [--only NAME ...] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from usnet_opt.campaign.executors import default_workers

ROOT = Path(__file__).resolve().parents[1]
#: The README's install command (run in the clone).
INSTALL = 'python3 -m venv .venv && .venv/bin/pip install -c constraints.txt -e ".[test,dask]"'


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _load() -> str:
    return " ".join(f"{value:.1f}" for value in os.getloadavg())


def timed(command: list[str] | str, cwd: Path, *, shell: bool = False) -> tuple[subprocess.CompletedProcess, float, float]:
    """Run ``command`` to its end: (completed process, wall s, CPU s of it and its children)."""
    environment = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    environment.pop("PYTHONPATH", None)  # the clone's code, not this checkout's
    cpu, start = _children_cpu_s(), time.perf_counter()
    done = subprocess.run(command, cwd=cwd, shell=shell, capture_output=True, text=True, env=environment, check=False)
    return done, time.perf_counter() - start, _children_cpu_s() - cpu


def fail(what: str, done: subprocess.CompletedProcess) -> None:
    print(f"{what} failed (exit {done.returncode}):\n{done.stdout[-2000:]}\n{done.stderr[-4000:]}", file=sys.stderr)
    sys.exit(1)


def job_row(label: str, summary: dict, wall: float, cpu: float, workers: int) -> dict:
    """One table row of a report run from its ``--json`` summary and the process's own timing."""
    campaign = summary.get("campaign") or {}
    start = max(0.0, cpu - summary["campaign_cpu_s"] - summary["render_cpu_s"])  # interpreter start, imports
    return {
        "run": label,
        "trials run": campaign.get("n_run", 0),
        "skipped": campaign.get("n_skipped", 0),
        "failed": campaign.get("n_failed", 0),
        "campaign wall s": round(summary["campaign_time_s"], 1),
        "campaign CPU s": round(summary["campaign_cpu_s"], 1),
        "rendering wall s": round(summary["render_time_s"], 1),
        "rendering CPU s": round(summary["render_cpu_s"], 1),
        "command wall s": round(wall, 1),
        "command CPU s": round(cpu, 1),
        "quiet estimate s": round(summary["campaign_cpu_s"] / workers + summary["render_cpu_s"] + start, 1),
        "load (1 min) after": round(os.getloadavg()[0], 1),
    }


def per_trial_cpu(only: list[str] | None) -> list[dict]:
    """Every quick trial (of ``only``) run in this process: one row per (experiment, label) with its
    trials, CPU and wall seconds, and failed trials; the largest CPU first."""
    from collections import defaultdict

    from usnet_opt.campaign.executors import execute_trial, limit_threads
    from validation.experiments import campaign_trials, trial_registry

    limit_threads()
    registry = trial_registry()
    totals: dict[tuple[str, str], list[float]] = defaultdict(lambda: [0, 0.0, 0.0, 0])
    for trial in campaign_trials("quick", only=only):
        cpu, start = time.process_time(), time.perf_counter()
        outcome = execute_trial(registry[trial.experiment], {"key": trial.key, "parameters": trial.parameters, "seed": trial.seed})
        parameters = trial.parameters
        total = totals[(trial.experiment, str(parameters.get("label", parameters.get("id", "-"))))]
        total[0] += 1
        total[1] += time.process_time() - cpu
        total[2] += time.perf_counter() - start
        total[3] += outcome["status"] != "ok"
    rows = [{"experiment": experiment, "label": label, "trials": int(n), "CPU s": round(cpu, 2), "wall s": round(wall, 1),
             "failed": int(failed)} for (experiment, label), (n, cpu, wall, failed) in totals.items()]
    return sorted(rows, key=lambda row: -row["CPU s"])


def print_table(rows: list[dict]) -> None:
    columns = list(rows[0])
    print("\n| " + " | ".join(columns) + " |\n|" + "---|" * len(columns))
    for row in rows:
        print("| " + " | ".join(str(row[c]) for c in columns) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--install", action="store_true", help="time the README's install in a fresh venv first")
    parser.add_argument("--rerun", action="store_true", help="run the job again on the same store")
    parser.add_argument("--workers", type=int, default=None, help="--workers of the job (default: the CPUs)")
    parser.add_argument("--keep", action="store_true", help="keep the temporary folder (its path is printed)")
    parser.add_argument("--json", default=None, help="write the rows and conditions here")
    parser.add_argument("--per-trial", action="store_true", help="CPU seconds per experiment and label, in-process")
    parser.add_argument("--only", action="append", default=None, help="with --per-trial: only this experiment")
    args = parser.parse_args()
    if args.per_trial:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
        print(f"commit {commit}, {platform.machine()}, {os.cpu_count()} CPUs, load before: {_load()}")
        rows = per_trial_cpu(args.only)
        by_experiment: dict[str, float] = {}
        for row in rows:
            by_experiment[row["experiment"]] = by_experiment.get(row["experiment"], 0.0) + row["CPU s"]
        print_table(rows)
        print_table([{"experiment": name, "CPU s": round(cpu, 1)} for name, cpu in
                     sorted(by_experiment.items(), key=lambda item: -item[1])])
        print(f"\n{sum(row['trials'] for row in rows)} trials, {sum(by_experiment.values()):.1f} CPU s in all; "
              f"load after: {_load()}")
        if args.json:
            Path(args.json).write_text(json.dumps({"commit": commit, "per_trial": rows, "load_after": _load()}, indent=2))
        return

    folder = Path(tempfile.mkdtemp(prefix="bench-quick-report-"))
    clone = folder / "usnet-opt"
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    print(f"commit {commit}, {platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
          f"load before: {_load()}; folder {folder}")
    done = subprocess.run(["git", "clone", "--quiet", str(ROOT), str(clone)], capture_output=True, text=True)
    if done.returncode != 0:
        fail("git clone", done)
    rows: list[dict] = []
    install = None
    if args.install:
        done, wall, cpu = timed(INSTALL, clone, shell=True)
        if done.returncode != 0:
            fail("the install", done)
        install = {"install wall s": round(wall, 1), "install CPU s": round(cpu, 1)}
        print(f"install: {wall:.1f} s wall, {cpu:.1f} s CPU (load {_load()})")
        cli = [str(clone / ".venv" / "bin" / "usnet-opt")]
    else:
        cli = [sys.executable, "-m", "usnet_opt.cli"]
    command = [*cli, "report", "--profile", "quick", "--out", "report", "--json", "--no-progress"]
    if args.workers:
        command += ["--workers", str(args.workers)]
    workers = args.workers or default_workers()  # what the report's --workers defaults to
    for label in ("fresh store", "same store")[: 2 if args.rerun else 1]:
        done, wall, cpu = timed(command, clone)
        if done.returncode != 0:
            fail(f"the report ({label})", done)
        rows.append(job_row(label, json.loads(done.stdout.strip().splitlines()[-1]), wall, cpu, workers))
        print(f"{label}: {rows[-1]} (load {_load()})")
    print_table(rows)
    print(f"\nload after: {_load()}")
    if args.json:
        Path(args.json).write_text(json.dumps({"commit": commit, "install": install, "rows": rows,
                                               "load_after": _load()}, indent=2))
    if args.keep:
        print(f"kept {folder}")
    else:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
