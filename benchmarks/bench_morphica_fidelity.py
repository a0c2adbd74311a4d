"""Fidelity of the toolkit's CEN and HERO to MORPHICA's published N = 1,000 table (issue 28).

Flies CEN and HERO on cases of the instance set ``morphica-n1000``
(:func:`usnet_opt.sim.instance_sets.instance_set`) with the simulator at the benchmark's horizon
(1,800 steps) and link model, maps each run's ``steps_to_connect`` to the step MORPHICA's logs
record (:func:`usnet_opt.sim.morphica_instances.benchmark_step`: minus one, censored at 1,799)
and compares, per destroyed count D, with the published row
(:func:`usnet_opt.sim.morphica_instances.morphica_published_table`).

Methods (``--methods``), each a registered method with constructor options:

* ``cen``: the toolkit's CEN (fly to the centroid of the remaining UAVs);
* ``cen-morphica``: ``CEN(variant="morphica")``, the rule MORPHICA's benchmark runs (the point
  (c, c, c) of its flattened-array "centre");
* ``hero``: the toolkit's HERO (``variant="published"``, CEN term to the centroid);
* ``hero-morphica``: ``HERO(centering="morphica")``, the benchmark's blend;
* ``sidr``, ``sidr-mdsg-point``, ``sidr-area-centre``: the toolkit's SIDR (``variant="published"``)
  with its default rally point (500, 500, 50), the point the MDSG repository's ``SIDR.py`` hard-codes
  in 3-D, (500, 500, 0), and the benchmark area's centre (1125, 1125, 50). MORPHICA's own
  ``SIDR.py`` is not among its repository's stored files, so which point its runs used is
  measured here, not read.

The estimator is the published table's: the restricted mean of the logged steps up to 1,799
with runs logged at 1,799 counted as failures (``tools/build_manuscript_supplement.py`` of
MORPHICA; with every censoring at the cutoff it is the plain mean, which
:func:`reports.statistics.restricted_mean` equals), a percentile-bootstrap 95% interval of
2,000 resamples (:func:`reports.statistics.censored_summary`), and the median and quartiles of
the logged steps with failures at 1,799 (``numpy.percentile``, as theirs; the Kaplan-Meier
median of ``censored_summary`` would say "> T" instead). "inside" says whether the toolkit's
RMST falls in the published 95% interval.

Every run is appended as one JSON line to ``--results`` as soon as it ends; a rerun with the same
file (or with it among ``--also``, files that are read but never written) skips the (method, D,
case) it holds, so a long run can be stopped and resumed, and raising
``--cases`` adds only the new cases. Cases are visited case number first, D second, so a run cut
short still covers every D.

Examples
--------
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_morphica_fidelity.py --methods cen-morphica cen \\
        --cases 10 --results benchmarks/results/morphica_fidelity.jsonl
    .venv/bin/python benchmarks/bench_morphica_fidelity.py --summary-only --methods cen-morphica \\
        --results benchmarks/results/morphica_fidelity.jsonl
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from reports.statistics import censored_summary  # noqa: E402
from usnet_opt.methods.registry import get_method  # noqa: E402
from usnet_opt.sim.instance_sets import InstanceSet, instance_set  # noqa: E402
from usnet_opt.sim.morphica_instances import (  # noqa: E402
    PublishedRow,
    benchmark_healed,
    benchmark_step,
    morphica_published_table,
)
from usnet_opt.sim.simulator import simulate  # noqa: E402

#: Label -> (registered method, constructor options, name in the published table).
METHODS: dict[str, tuple[str, dict[str, Any], str]] = {
    "cen": ("cen", {}, "CEN"),
    "cen-morphica": ("cen", {"variant": "morphica"}, "CEN"),
    "hero": ("hero", {}, "HERO"),
    "hero-morphica": ("hero", {"centering": "morphica"}, "HERO"),
    "sidr": ("sidr", {}, "SIDR"),
    "sidr-mdsg-point": ("sidr", {"rally_point": [500.0, 500.0, 0.0]}, "SIDR"),
    "sidr-area-centre": ("sidr", {"rally_point": [1125.0, 1125.0, 50.0]}, "SIDR"),
}
INSTANCE_SET = "morphica-n1000"
DEFAULT_RESULTS = ROOT / "benchmarks" / "results" / "morphica_fidelity.jsonl"
BOOTSTRAP_SEED = 20261009  # MORPHICA's bootstrap seed; their generator is shared across cells, ours is per cell


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _done(paths: list[Path]) -> dict[tuple[str, int, int], dict[str, Any]]:
    """The records of every file in ``paths`` by (label, D, case); a run held twice must agree."""
    done: dict[tuple[str, int, int], dict[str, Any]] = {}
    for path in paths:
        if not path.is_file():
            continue
        for line_number, line in enumerate(path.read_text().splitlines(), start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
                key = (record["label"], int(record["destroyed"]), int(record["case"]))
            except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
                raise SystemExit(f"{path}, line {line_number}: not a result record ({exc!r}).") from exc
            if key in done and done[key]["steps_to_connect"] != record["steps_to_connect"]:
                raise SystemExit(f"{path}, line {line_number}: {key} disagrees with an earlier record of it.")
            done[key] = record
    return done


def fly(benchmark: InstanceSet, label: str, destroyed_count: int, case_number: int, commit: str) -> dict[str, Any]:
    """One run of ``label`` on one case, as a JSON-ready record."""
    method_name, options, _ = METHODS[label]
    case = benchmark.case(destroyed_count, case_number)
    method = benchmark.prepare(get_method(method_name, **options))
    cpu_start, wall_start = time.process_time(), time.perf_counter()
    result = simulate(benchmark.swarm(), method, destroyed=list(case.destroyed), horizon=benchmark.horizon,
                      link_model=benchmark.link_model(), seed=case.seed_index)
    return {
        "label": label, "method": method_name, "options": options, "instance_set": benchmark.name,
        "destroyed": destroyed_count, "case": case_number, "seed_index": case.seed_index,
        "destroyed_sha256": case.destroyed_sha256, "steps_to_connect": result.steps_to_connect,
        "benchmark_step": benchmark_step(result.steps_to_connect, benchmark),
        "benchmark_healed": benchmark_healed(result.steps_to_connect, benchmark),
        "cpu_s": round(time.process_time() - cpu_start, 3), "wall_s": round(time.perf_counter() - wall_start, 3),
        "commit": commit, "load_1min": round(os.getloadavg()[0], 2),
    }


def run(labels: list[str], counts: list[int], cases: int, results: Path, also: list[Path]) -> None:
    benchmark = instance_set(INSTANCE_SET)
    done = _done([results, *also])
    commit = _commit()
    results.parent.mkdir(parents=True, exist_ok=True)
    todo = [(label, count, number) for number in range(cases) for count in counts for label in labels
            if (label, count, number) not in done]
    print(f"{len(todo)} runs to do ({len(done)} already in {results}); load {os.getloadavg()[0]:.2f}", flush=True)
    with results.open("a") as handle:
        for index, (label, count, number) in enumerate(todo, start=1):
            record = fly(benchmark, label, count, number, commit)
            handle.write(json.dumps(record) + "\n")
            handle.flush()
            print(f"[{index}/{len(todo)}] {label} D={count} case {number} (seed index {record['seed_index']}): "
                  f"step {record['benchmark_step']} cpu {record['cpu_s']:.1f}s wall {record['wall_s']:.1f}s",
                  flush=True)


def _published() -> dict[tuple[str, int], PublishedRow]:
    return {(row.method, row.destroyed): row for row in morphica_published_table()}


def summary_rows(labels: list[str], counts: list[int], results: list[Path]) -> list[dict[str, Any]]:
    """Per label and D: the toolkit's statistics in the published table's convention beside the published row."""
    benchmark = instance_set(INSTANCE_SET)
    censor = benchmark.censor_step
    done = _done(results)
    published = _published()
    rows = []
    for label in labels:
        table_name = METHODS[label][2]
        for count in counts:
            records = sorted((r for (lab, d, _), r in done.items() if lab == label and d == count), key=lambda r: r["case"])
            if not records:
                continue
            steps = np.array([r["benchmark_step"] for r in records], dtype=float)
            healed = [bool(r["benchmark_healed"]) for r in records]
            stats = censored_summary(steps, healed, censor, seed=BOOTSTRAP_SEED)
            ref = published[(table_name, count)]
            low, high = stats.restricted_mean_interval
            q1, median, q3 = np.percentile(steps, [25, 50, 75])
            rows.append({
                "label": label, "D": count, "n": stats.n, "rmst": stats.restricted_mean, "ci_low": low, "ci_high": high,
                "median": float(median), "q1": float(q1), "q3": float(q3), "failures": stats.failures,
                "published_rmst": ref.rmst_steps, "published_ci": (ref.rmst_ci_low, ref.rmst_ci_high),
                "published_median": ref.median_steps, "published_quartiles": (ref.q1_steps, ref.q3_steps),
                "published_failures": ref.failures, "published_cases": ref.cases,
                "inside": ref.rmst_ci_low <= stats.restricted_mean <= ref.rmst_ci_high,
                "cpu_s_mean": float(np.mean([r["cpu_s"] for r in records])),
            })
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    """The summary as Markdown tables, one per label."""
    out = []
    for label in dict.fromkeys(row["label"] for row in rows):
        mine = [row for row in rows if row["label"] == label]
        inside = sum(row["inside"] for row in mine)
        out.append(f"**{label}** ({METHODS[label][0]}, options {METHODS[label][1]}): RMST inside the published 95% CI "
                   f"at {inside} of {len(mine)} D\n")
        out.append("| D | n | RMST [95% CI] | median [Q1, Q3] | failures | published RMST [95% CI] | published median "
                   "[Q1, Q3] | published failures | inside | CPU s/run |")
        out.append("|---|---|---|---|---|---|---|---|---|---|")
        for row in mine:
            out.append(
                f"| {row['D']} | {row['n']} | {row['rmst']:.1f} [{row['ci_low']:.1f}, {row['ci_high']:.1f}] "
                f"| {row['median']:.1f} [{row['q1']:.1f}, {row['q3']:.1f}] | {row['failures']}/{row['n']} "
                f"| {row['published_rmst']:.1f} [{row['published_ci'][0]:.1f}, {row['published_ci'][1]:.1f}] "
                f"| {row['published_median']:.1f} [{row['published_quartiles'][0]:.1f}, {row['published_quartiles'][1]:.1f}] "
                f"| {row['published_failures']}/{row['published_cases']} | {'yes' if row['inside'] else 'no'} "
                f"| {row['cpu_s_mean']:.1f} |")
        out.append("")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--methods", nargs="+", choices=sorted(METHODS), default=["cen-morphica", "hero-morphica"])
    parser.add_argument("--counts", nargs="+", type=int, default=list(range(50, 1000, 50)),
                        help="destroyed counts D (default: the 19 of the benchmark)")
    parser.add_argument("--cases", type=int, default=10, help="cases 0..CASES-1 of each D (at most 50)")
    parser.add_argument("--results", type=Path, default=DEFAULT_RESULTS, help="JSON lines, appended and resumed")
    parser.add_argument("--also", type=Path, nargs="*", default=[],
                        help="further result files, read (runs they hold are skipped and summarised), never written")
    parser.add_argument("--summary-only", action="store_true", help="only print the summary of --results")
    parser.add_argument("--json", type=Path, help="also write the summary rows as JSON")
    args = parser.parse_args(argv)
    benchmark = instance_set(INSTANCE_SET)
    bad = [count for count in args.counts if count not in benchmark.destroyed_counts]
    if bad:
        parser.error(f"--counts must be among {list(benchmark.destroyed_counts)}; got {bad}")
    if not 1 <= args.cases <= 50:
        parser.error(f"--cases must be in [1, 50]; got {args.cases}")
    if not args.summary_only:
        run(args.methods, args.counts, args.cases, args.results, args.also)
    rows = summary_rows(args.methods, args.counts, [args.results, *args.also])
    print(f"\n{INSTANCE_SET}, commit {_commit()}, {platform.node()}, load {os.getloadavg()[0]:.2f}\n")
    print(markdown(rows))
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
