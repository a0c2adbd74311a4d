"""Benchmark of the certified limits (issue 29): proofs and gaps where the remaining UAVs are sparse.

Instances:

* ``morphica-n1000``: the N = 1,000 benchmark's cases (:func:`usnet_opt.sim.instance_sets.instance_set`),
  ``--destroyed`` counts D (default 50, 100, ..., 950) and the first ``--cases`` cases of each
  (default all 50): 950 instances, 50 to 950 UAVs left in a 2,250 m box;
* ``scale-n<N>``: the toolkit's own swarms of ``--scale-sizes`` N UAVs at the paper's density with
  ``--scale-fraction`` of them destroyed (:func:`validation.experiments.scale.scale_instance`,
  seeds 0 .. ``--scale-seeds`` - 1; default 2,000 and 10,000, 90% destroyed, 3 seeds).

Every solve is :func:`solvers.limits.certified_limit` with ``--time-limit`` seconds and
``--workers`` processes, run in a fresh Python process of the code at ``--code`` (default: this
checkout; another checkout, e.g. ``git archive <commit> | tar -x -C DIR``, gives the baseline
of the profile), labelled ``--label``. Its instance is built here and handed over as a ``.npy``
file, so both codes solve the same positions. Each solve is appended as one JSON line to
``--results`` as soon as it ends (the bracket, the wall-clock time, the load average before
and after), and a rerun with the same file skips the (label, instance, time limit, workers) it
holds: a long run can be stopped and resumed without losing a solve. The plan of every solve is
re-checked for connectivity here, with the core graph code, before its row is written.

Every row also holds the a-priori bounds of :func:`solvers.bounds.lower_bounds` of the code at
``--code``, computed in the same process before the solve and timed apart (CPU and wall seconds):
``--bounds`` prints them beside the final bound, the plan and the gap of every solve.

Output, per label, instance set and D: the solves, those proven (gap <= 1e-4), within 1% and
within 5%, the median and worst time, the worst gap, and which bound and which plan closed
them; then, with two labels, Dolan-More performance profiles of the time to a proof (an
unproven solve never reaches tau) and of the final ratio plan / bound, drawn to ``--plot``.

Examples
--------
The lead's full run (a quiet machine, about 16 h for the 950 cases per label)::

    .venv/bin/python benchmarks/bench_limits.py --time-limit 60 --workers 2 --label limits \\
        --results benchmarks/results/bench_limits-full.jsonl
    git archive 8401851 | (mkdir -p /tmp/main-8401851 && tar -x -C /tmp/main-8401851)
    .venv/bin/python benchmarks/bench_limits.py --time-limit 60 --workers 2 --label main-8401851 \\
        --code /tmp/main-8401851 --results benchmarks/results/bench_limits-full.jsonl --plot limits.png

The bounds of issue 29 against main (the first 10 cases at 800, 900 and 950 destroyed)::

    .venv/bin/python benchmarks/bench_limits.py --destroyed 800 900 950 --cases 10 --scale-seeds 0 \\
        --time-limit 20 --label relays --results limits-bounds.jsonl
    .venv/bin/python benchmarks/bench_limits.py --destroyed 800 900 950 --cases 10 --scale-seeds 0 \\
        --time-limit 20 --label main --code /tmp/main --results limits-bounds.jsonl --bounds

A sample (the first 3 cases of the hard counts, and the scale set)::

    .venv/bin/python benchmarks/bench_limits.py --destroyed 800 850 900 950 --cases 3 --scale-seeds 1 \\
        --results limits-sample.jsonl
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from bench_exact import PROVEN_GAP, read_rows, save_profiles

ROOT = Path(__file__).resolve().parents[1]
#: A solve still running after KILL_FACTOR times its limit (and at least KILL_GRACE_S seconds
#: past it) is ended and recorded as ``killed``.
KILL_FACTOR = 3.0
KILL_GRACE_S = 120.0
#: The bands of the summary: a solve counts in a band when its gap is at most the band's value.
BANDS = {"proven": PROVEN_GAP, "1%": 0.01, "5%": 0.05}

_CHILD = """
import json, sys, time
sys.path.insert(0, sys.argv[1])
import numpy as np
import solvers.limits
from solvers.bounds import lower_bounds
from solvers.limits import certified_limit
from usnet_opt.links import DistanceThreshold

if __name__ == "__main__":
    positions = np.load(sys.argv[2])
    link_range, time_limit, workers, seed = float(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6])
    # The a-priori bounds alone, timed apart (certified_limit computes them again, inside its limit).
    cpu, wall = time.process_time(), time.perf_counter()
    report = lower_bounds(positions, link_model=DistanceThreshold(link_range), seed=seed)
    a_priori = {"a_priori_bound_m": report.value, "a_priori_bound_name": report.name, "a_priori_bounds": report.bounds,
                "a_priori_cpu_s": time.process_time() - cpu, "a_priori_wall_s": time.perf_counter() - wall}
    cpu = time.process_time()
    bracket = certified_limit(positions, link_model=DistanceThreshold(link_range), time_limit=time_limit, seed=seed,
                              workers=workers)
    row = bracket.to_dict()
    row["cpu_s_main_process"] = time.process_time() - cpu
    row.update(a_priori)
    row["module"] = solvers.limits.__file__
    np.save(sys.argv[7], bracket.targets)
    print("ROW " + json.dumps(row))
"""


def instances(args: argparse.Namespace) -> Iterator[tuple[dict[str, Any], np.ndarray, float]]:
    """(key fields, remaining positions, link range) of every instance the arguments ask for."""
    from usnet_opt.sim.instance_sets import instance_set

    if args.cases > 0:
        benchmark = instance_set("morphica-n1000")
        link_range = float(benchmark.link_model().range)
        for destroyed in args.destroyed:
            for case in benchmark.cases(destroyed)[: args.cases]:
                yield ({"set": "morphica-n1000", "destroyed": destroyed, "case": case.case},
                       benchmark.remaining(case), link_range)
    if args.scale_seeds > 0:
        from usnet_opt.links import DEFAULT_LINK_MODEL
        from validation.experiments.scale import scale_instance

        for size in args.scale_sizes:
            for seed in range(args.scale_seeds):
                _, lost, remaining = scale_instance(size, args.scale_fraction, seed)
                yield ({"set": f"scale-n{size}", "destroyed": int(lost.size), "case": seed}, remaining,
                       float(DEFAULT_LINK_MODEL.range))


def row_key(row: dict[str, Any]) -> tuple:
    return (row["label"], row["set"], row["destroyed"], row["case"], row["time_limit"], row["workers"])


def solve_row(fields: dict[str, Any], positions: np.ndarray, link_range: float, args: argparse.Namespace) -> dict[str, Any]:
    """One solve in a fresh process of ``args.code``; its row, the plan re-checked here."""
    from usnet_opt.graph import is_connected
    from usnet_opt.links import DistanceThreshold

    environment = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    with tempfile.TemporaryDirectory() as folder:
        given, plan = Path(folder) / "positions.npy", Path(folder) / "plan.npy"
        np.save(given, positions)
        load_before = os.getloadavg()[0]
        start = time.perf_counter()
        command = [sys.executable, "-c", _CHILD, str(args.code), str(given), str(link_range), str(args.time_limit),
                   str(args.workers), str(args.seed), str(plan)]
        patience = max(KILL_FACTOR * args.time_limit, args.time_limit + KILL_GRACE_S)
        # Its own session, so that a solve ended for overrunning takes its spawned processes with it.
        child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=environment,
                                 cwd=args.code, start_new_session=True)
        try:
            stdout, stderr = child.communicate(timeout=patience)
        except subprocess.TimeoutExpired:
            os.killpg(child.pid, signal.SIGKILL)
            child.communicate()
            # A solve that overruns its limit this far is recorded as such (the baseline's 1,000-UAV
            # solves did), not waited for: its row has no bound and no plan.
            return {"label": args.label, **fields, "n": int(positions.shape[0]), "time_limit": args.time_limit,
                    "workers": args.workers, "seed": args.seed, "status": "killed", "gap": None,
                    "lower_bound_m": None, "lower_bound_name": None, "plan_J_s_m": None, "plan_name": None,
                    "time_s": time.perf_counter() - start, "load_before": load_before, "load_after": os.getloadavg()[0]}
        wall = time.perf_counter() - start
        lines = [line for line in stdout.splitlines() if line.startswith("ROW ")]
        if child.returncode != 0 or not lines:
            raise RuntimeError(f"{fields}: the solve failed (exit {child.returncode}):\n{stderr[-3000:]}")
        targets = np.load(plan)
    row = json.loads(lines[-1][4:])
    if not Path(row.pop("module")).resolve().is_relative_to(Path(args.code)):
        raise RuntimeError(f"{fields}: the solve did not run the code of --code {args.code}")
    if not is_connected(targets, DistanceThreshold(link_range)):
        raise RuntimeError(f"{fields}: the plan failed the connectivity re-check")
    displacement = float(np.linalg.norm(targets - positions, axis=1).max())
    if abs(displacement - row["plan_J_s_m"]) > 1e-6 * (1.0 + displacement):
        raise RuntimeError(f"{fields}: the plan's J_s is {displacement}, the row says {row['plan_J_s_m']}")
    return {"label": args.label, **fields, "n": int(positions.shape[0]), "time_limit": args.time_limit,
            "workers": args.workers, "seed": args.seed, **row, "time_s": wall,
            "load_before": load_before, "load_after": os.getloadavg()[0]}


def _gap(row: dict[str, Any]) -> float:
    return float("inf") if row.get("gap") is None else float(row["gap"])


def summary_lines(rows: list[dict[str, Any]]) -> list[str]:
    lines = [f"{'label':<16}{'set':<16}{'D':>5}{'solves':>7}" + "".join(f"{band:>8}" for band in BANDS)
             + f"{'median s':>10}{'worst s':>9}{'worst gap':>11}  closed by (bound; plan)"]
    for key in sorted({(r["label"], r["set"], r["destroyed"]) for r in rows}):
        group = [r for r in rows if (r["label"], r["set"], r["destroyed"]) == key]
        times = [r["time_s"] for r in group]
        counts = [sum(_gap(r) <= limit for r in group) for limit in BANDS.values()]
        closed = [r for r in group if _gap(r) <= BANDS["1%"]]
        bounds = Counter(r["lower_bound_name"] for r in closed)
        killed = sum(r["status"] == "killed" for r in group)
        plans = Counter(r["plan_name"] for r in closed)
        lines.append(f"{key[0]:<16}{key[1]:<16}{key[2]:>5}{len(group):>7}" + "".join(f"{c:>8}" for c in counts)
                     + f"{statistics.median(times):>10.1f}{max(times):>9.1f}{max(_gap(r) for r in group):>11.2%}  "
                     + ", ".join(f"{name} {count}" for name, count in bounds.most_common()) + "; "
                     + ", ".join(f"{name} {count}" for name, count in plans.most_common())
                     + (f"; {killed} killed" if killed else ""))
    return lines


def bound_lines(rows: list[dict[str, Any]]) -> list[str]:
    """Per instance and label: the a-priori bound (which one, its CPU seconds), the final bound, the plan, the gap."""
    lines = [f"{'label':<16}{'set':<16}{'D':>5}{'case':>5}{'a priori':>10}  {'(by)':<16}{'cpu s':>7}{'bound':>9}"
             f"{'plan':>9}{'gap':>9}{'wall s':>8}{'cpu s':>7}{'load':>6}"]
    for row in sorted(rows, key=lambda r: (r["set"], r["destroyed"], r["case"], r["label"])):
        if row.get("a_priori_bound_m") is None:
            continue
        lines.append(f"{row['label']:<16}{row['set']:<16}{row['destroyed']:>5}{row['case']:>5}"
                     f"{row['a_priori_bound_m']:>10.1f}  {row['a_priori_bound_name']:<16}{row['a_priori_cpu_s']:>7.2f}"
                     f"{row['lower_bound_m']:>9.1f}{row['plan_J_s_m']:>9.1f}{_gap(row):>9.1%}{row['time_s']:>8.1f}"
                     f"{row['cpu_s_main_process']:>7.1f}{row['load_before']:>6.1f}")
    return lines


def totals_lines(rows: list[dict[str, Any]]) -> list[str]:
    """Per label and set: the shares within each band (the issue's targets are read off these)."""
    lines = []
    for label, name in sorted({(r["label"], r["set"]) for r in rows}):
        group = [r for r in rows if (r["label"], r["set"]) == (label, name)]
        shares = ", ".join(f"{band} {sum(_gap(r) <= limit for r in group)}/{len(group)}" for band, limit in BANDS.items())
        loads = [r["load_before"] for r in group]
        lines.append(f"{label} {name}: {shares}; load average {min(loads):.1f}-{max(loads):.1f}")
    return lines


def profile_values(rows: list[dict[str, Any]]) -> dict[str, tuple[list[tuple], dict[str, list[float | None]]]]:
    """The instances every label solved, and per label the time to a proof and the ratio plan / bound."""
    by = {(r["label"], r["set"], r["destroyed"], r["case"]): r for r in rows}
    labels = sorted({r["label"] for r in rows})
    common = sorted({key[1:] for key in by if all((label, *key[1:]) in by for label in labels)})
    proof = {label: [by[(label, *k)]["time_s"] if _gap(by[(label, *k)]) <= PROVEN_GAP else None for k in common]
             for label in labels}
    ratio = {label: [1.0 + _gap(by[(label, *k)]) if np.isfinite(_gap(by[(label, *k)])) else None for k in common]
             for label in labels}
    return {"time to a proof": (common, proof), "plan / bound at the end": (common, ratio)}


def plot_profiles(rows: list[dict[str, Any]], path: Path) -> None:
    save_profiles([(values, f"{title} / best label's", f"{title}, {len(common)} instances") if common else None
                   for title, (common, values) in profile_values(rows).items()], path, "share of instances")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--destroyed", type=int, nargs="+", default=list(range(50, 1000, 50)),
                        help="destroyed counts D of the N = 1,000 benchmark")
    parser.add_argument("--cases", type=int, default=50, help="first cases of each D (0: none)")
    parser.add_argument("--scale-sizes", type=int, nargs="+", default=[2000, 10000], help="swarm sizes N of the scale set")
    parser.add_argument("--scale-fraction", type=float, default=0.9, help="share destroyed in the scale set")
    parser.add_argument("--scale-seeds", type=int, default=3, help="seeds per scale size (0: none)")
    parser.add_argument("--time-limit", type=float, default=60.0, help="seconds per solve")
    parser.add_argument("--workers", type=int, default=2, help="processes per solve")
    parser.add_argument("--seed", type=int, default=0, help="certified_limit's seed")
    parser.add_argument("--code", type=Path, default=ROOT, help="checkout whose solvers.limits is run")
    parser.add_argument("--label", default="limits", help="name of the code in the rows and the profiles")
    parser.add_argument("--results", type=Path, default=None, help="JSON-lines file of every solve (appended; resumes)")
    parser.add_argument("--plot", type=Path, default=None, help="write the performance profiles to this PNG")
    parser.add_argument("--summary-only", action="store_true", help="solve nothing: summarise --results")
    parser.add_argument("--bounds", action="store_true",
                        help="also print every solve's a-priori bound, final bound, plan and gap (rows that have them)")
    args = parser.parse_args(argv)
    if args.time_limit <= 0 or args.workers < 1 or args.cases < 0 or args.scale_seeds < 0:
        parser.error("--time-limit must be > 0, --workers >= 1, --cases and --scale-seeds >= 0")
    if not (args.code / "solvers" / "limits.py").is_file():
        parser.error(f"--code {args.code} holds no solvers/limits.py")
    args.code = args.code.resolve()
    done = read_rows(args.results, row_key)
    rows = list(done.values())
    if not args.summary_only:
        for fields, positions, link_range in instances(args):
            key = (args.label, fields["set"], fields["destroyed"], fields["case"], args.time_limit, args.workers)
            if key in done:
                continue
            row = solve_row(fields, positions, link_range, args)
            rows.append(row)
            done[key] = row
            if args.results is not None:
                with args.results.open("a") as handle:
                    handle.write(json.dumps(row) + "\n")
            print(f"[limits] {args.label} {fields['set']} D={fields['destroyed']} case={fields['case']} n={row['n']}: "
                  f"{row['status']} gap={_gap(row):.3g} L={row['lower_bound_m']} ({row['lower_bound_name']}) "
                  f"U={row['plan_J_s_m']} ({row['plan_name']}) time={row['time_s']:.1f}s load={row['load_before']:.1f}",
                  flush=True)
    if not rows:
        print("no solves to summarise")
        return 0
    if args.bounds:
        print("\n".join(bound_lines(rows)))
    print("\n".join(summary_lines(rows)))
    print("\n".join(totals_lines(rows)))
    if args.plot is not None:
        plot_profiles(rows, args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
