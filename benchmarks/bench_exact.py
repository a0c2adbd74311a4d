"""Benchmark of the exact MISOCP (issue 12): proofs on seeded instances, against SCIP alone and the cut formulation.

Instances: seeded one-off UEDs of seeded 200-UAV swarms, as in ``bench_solvers.py``: for seed s
the swarm is ``generate_connected_swarm(200, seed=s)`` and ``200 - n`` UAVs chosen by
``numpy.random.default_rng(s).choice(200, 200 - n, replace=False)`` are removed; only
destructions that disconnect the swarm are kept (seeds scanned upwards from ``--first-seed``).
With ``--open-only`` only instances where the a-priori bound of ``solvers.bounds`` does not
already prove the improved tree-SOCP plan optimal are kept (the instances where a proof needs
a search: issue 12's "where the bound and the improved plan differ").

Variants (``--variants``):

* ``full``: ``solve_misocp`` with its defaults (tree search beside SCIP's rounds);
* ``scip-alone``: ``tree_search=0`` (SCIP's rounds only);
* ``cut-formulation``: ``connectivity="cuts"``, ``tree_search=0`` (SCIP on the cut formulation).

Every solve is appended as one JSON line to ``--results`` as soon as it ends, and a rerun with
the same file skips the (variant, n, seed, time limit) it already holds: a long benchmark can be
stopped and resumed without losing a solve. Every plan is re-checked for connectivity by the
core graph code (``finalize`` does it; a plan that fails is an error here).

Output, per variant and n: the count proven optimal (gap <= 1e-4), the median and worst time,
the worst gap, and a Dolan-More performance profile of the time to a proof (an unproven solve
never reaches tau) drawn to ``--plot``.

Examples
--------
    .venv/bin/python benchmarks/bench_exact.py --sizes 20 30 50 --instances 100 --time-limit 60 \
        --results exact.jsonl --plot exact.png
    .venv/bin/python benchmarks/bench_exact.py --sizes 70 110 --instances 20 --time-limit 600 --open-only \
        --variants full --results exact-large.jsonl
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

from bench_solvers import N_UAVS, destructions

#: Options of each variant on top of the time limit.
VARIANTS: dict[str, dict[str, Any]] = {
    "full": {},
    "scip-alone": {"tree_search": 0.0},
    "cut-formulation": {"connectivity": "cuts", "tree_search": 0.0},
}
#: The gap at which a solve counts as a proof (solvers.result.OPTIMALITY_GAP).
PROVEN_GAP = 1e-4


def open_instances(n: int, count: int, first_seed: int, open_only: bool) -> Iterator[tuple[int, np.ndarray]]:
    """``count`` seeded instances with n remaining UAVs (only those whose a-priori bound leaves a gap, if asked)."""
    from solvers.bounds import best_lower_bound
    from solvers.misocp.solve import starting_plan
    from solvers.result import relative_gap
    from usnet_opt.links import DEFAULT_LINK_MODEL

    found = 0
    for seed, positions in destructions(N_UAVS - n, 10**6, first_seed):
        if found >= count:
            return
        if open_only:
            bound, _ = best_lower_bound(positions)
            # The heuristic of solve_misocp's first step, so that "open" means open for the solver.
            plan = starting_plan(positions, link_model=DEFAULT_LINK_MODEL, lower_bound=bound, time_limit=15.0)
            if relative_gap(plan.J_s_m, bound) <= PROVEN_GAP:
                continue
        found += 1
        yield seed, positions


def read_rows(path: Path | None, key: Callable[[dict[str, Any]], tuple]) -> dict[tuple, dict[str, Any]]:
    """The result rows of a JSON-lines file by ``key`` (empty when there is no file); a broken line stops the run."""
    if path is None or not path.is_file():
        return {}
    rows = {}
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
            rows[key(row)] = row
        except (json.JSONDecodeError, KeyError) as error:
            raise SystemExit(f"{Path(sys.argv[0]).stem}: line {number} of {path} is not a result row ({error}); "
                             "move the file away or repair it") from None
    return rows


def _done(path: Path | None) -> dict[tuple, dict[str, Any]]:
    return read_rows(path, lambda row: (row["variant"], row["n"], row["seed"], row["time_limit"]))


def solve_row(variant: str, n: int, seed: int, positions: np.ndarray, time_limit: float) -> dict[str, Any]:
    from solvers.misocp import MisocpOptions, solve_misocp
    from usnet_opt.graph import is_connected

    options = MisocpOptions(time_limit=time_limit, **VARIANTS[variant])
    start = time.perf_counter()
    result = solve_misocp(positions, options=options)
    elapsed = time.perf_counter() - start
    if result.targets is None or not is_connected(result.targets):
        raise RuntimeError(f"{variant} n={n} seed={seed}: the plan failed the connectivity re-check")
    return {
        "variant": variant, "n": n, "seed": seed, "time_limit": time_limit,
        "status": result.status.value, "gap": float(result.gap), "objective": float(result.J_s_m),
        "lower_bound": float(result.lower_bound_m), "a_priori_bound": result.details.a_priori_bound_m,
        "heuristic": result.details.heuristic_J_s_m, "time_s": elapsed,
        "lower_bound_name": result.lower_bound_name, "plan_source": result.details.plan_source,
        "tree_search_nodes": (result.details.tree_search or {}).get("nodes"),
        "scip_nodes": result.details.scip_nodes, "processes": result.details.processes,
    }


def summary_lines(rows: list[dict[str, Any]]) -> list[str]:
    lines = [f"{'variant':<17}{'n':>4}{'solves':>8}{'proven':>8}{'median s':>10}{'worst s':>9}{'worst gap':>11}"
             f"{'proven by tree search':>23}"]
    keys = sorted({(r["variant"], r["n"], r["time_limit"]) for r in rows}, key=lambda k: (k[1], list(VARIANTS).index(k[0])))
    for variant, n, limit in keys:
        group = [r for r in rows if (r["variant"], r["n"], r["time_limit"]) == (variant, n, limit)]
        times = [r["time_s"] for r in group]
        proven = [r for r in group if r["gap"] <= PROVEN_GAP]
        lines.append(
            f"{variant:<17}{n:>4}{len(group):>8}{len(proven):>8}{statistics.median(times):>10.2f}{max(times):>9.1f}"
            f"{max(r['gap'] for r in group):>11.2%}{sum(r['lower_bound_name'] == 'tree-search' for r in proven):>23}"
        )
    return lines


def proof_times(rows: list[dict[str, Any]], n: int, limit: float) -> tuple[list[int], dict[str, list[float | None]]]:
    """Seeds every variant solved at (n, limit), and each variant's time to a proof (None: no proof)."""
    by = {(r["variant"], r["seed"]): r for r in rows if r["n"] == n and r["time_limit"] == limit}
    variants = [v for v in VARIANTS if any(key[0] == v for key in by)]
    seeds = sorted({seed for _, seed in by if all((v, seed) in by for v in variants)})
    return seeds, {v: [by[(v, s)]["time_s"] if by[(v, s)]["gap"] <= PROVEN_GAP else None for s in seeds] for v in variants}


def draw_profile(ax: Any, values: dict[str, list[float | None]], xlabel: str, title: str) -> None:
    """One Dolan-More profile panel: ``values`` per variant on the same instances (None: unsolved)."""
    from reports.benchmark_figures import profile_curves
    from reports.statistics import performance_ratios

    ratios = performance_ratios({v: [max(t, 1e-3) if t is not None else None for t in series] for v, series in values.items()})
    taus, curves = profile_curves(ratios)
    for variant, curve in curves.items():
        ax.step(taus, curve, where="post", label=variant)
    ax.set_xscale("log")
    ax.set_ylim(0, 1.02)
    ax.set_xlabel(xlabel)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)


def save_profiles(panels: list[tuple[dict[str, list[float | None]], str, str] | None], path: Path, ylabel: str) -> None:
    """A row of :func:`draw_profile` panels ((values, xlabel, title); None: an empty panel) saved to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, len(panels), figsize=(4.4 * len(panels), 3.6), squeeze=False, layout="constrained")
    for ax, panel in zip(axes[0], panels):
        if panel is None:
            ax.set_visible(False)
            continue
        draw_profile(ax, *panel)
    axes[0][0].set_ylabel(ylabel)
    axes[0][0].legend(fontsize=8, loc="lower right")
    figure.savefig(path, dpi=130)
    print(f"wrote {path}")


def plot_profiles(rows: list[dict[str, Any]], path: Path) -> None:
    panels: list[tuple[dict[str, list[float | None]], str, str] | None] = []
    for n, limit in sorted({(r["n"], r["time_limit"]) for r in rows}):
        seeds, times = proof_times(rows, n, limit)
        panels.append((times, "time to a proof / fastest variant's", f"n = {n}, {len(seeds)} instances, limit {limit:g} s")
                      if times and seeds else None)
    save_profiles(panels, path, "share of instances proven")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[20, 30, 50], help="remaining UAVs n")
    parser.add_argument("--instances", type=int, default=100, help="instances per n")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--time-limit", type=float, default=60.0, help="seconds per solve")
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    parser.add_argument("--open-only", action="store_true",
                        help="keep only instances whose a-priori bound does not prove the heuristic plan optimal")
    parser.add_argument("--results", type=Path, default=None, help="JSON-lines file of every solve (appended; resumes)")
    parser.add_argument("--plot", type=Path, default=None, help="write the performance profiles to this PNG")
    parser.add_argument("--summary-only", action="store_true", help="solve nothing: summarise --results")
    args = parser.parse_args(argv)
    if args.instances < 1 or args.time_limit <= 0 or any(n < 2 or n >= N_UAVS for n in args.sizes):
        parser.error(f"--instances must be >= 1, --time-limit > 0 and every --sizes in [2, {N_UAVS - 1}]")
    done = _done(args.results)
    rows = [row for row in done.values() if row["n"] in args.sizes and row["time_limit"] == args.time_limit
            and row["variant"] in args.variants]
    if not args.summary_only:
        for n in args.sizes:
            for seed, positions in open_instances(n, args.instances, args.first_seed, args.open_only):
                for variant in args.variants:
                    if (variant, n, seed, args.time_limit) in done:
                        continue
                    row = solve_row(variant, n, seed, positions, args.time_limit)
                    rows.append(row)
                    if args.results is not None:
                        with args.results.open("a") as handle:
                            handle.write(json.dumps(row) + "\n")
                    print(f"[exact] {variant:<16} n={n} seed={seed}: {row['status']} gap={row['gap']:.3g} "
                          f"time={row['time_s']:.1f}s J_s={row['objective']:.3f} bound={row['lower_bound']:.3f} "
                          f"by={row['lower_bound_name']}", flush=True)
    if not rows:
        print("no solves to summarise")
        return 0
    print("\n".join(summary_lines(rows)))
    for n in sorted({r["n"] for r in rows}):
        seeds, times = proof_times(rows, n, args.time_limit)
        hardest = sorted((r for r in rows if r["n"] == n and r["variant"] == "full"), key=lambda r: (-r["gap"], -r["time_s"]))[:3]
        if hardest:
            print(f"n = {n}: hardest for 'full': " + "; ".join(
                f"seed {r['seed']} gap {r['gap']:.2%} in {r['time_s']:.1f} s" for r in hardest))
    if args.plot is not None:
        plot_profiles(rows, args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
