"""Benchmark of the P1 formulations (issue 5 targets); its printed output is what gets quoted.

Instances: seeded one-off UEDs of a 200-UAV swarm in 1000 x 1000 x 100 m with a 120 m link
range. For seed s the swarm is ``generate_connected_swarm(200, seed=s)`` and k UAVs chosen by
``numpy.random.default_rng(s).choice(200, k, replace=False)`` are removed; only destructions that
disconnect the swarm are kept (seeds are scanned upwards from ``--first-seed``).

Sections (each sized by an option; the defaults are small so that a plain run takes about a minute):

* ``socp``: wall time of ``mst_socp`` at n = 190 remaining (target: under 0.1 s), after one
  warm-up call (imports, cvxpy's first compile);
* ``ratios``: per destruction count 10, 30, ..., 190, the median (and worst) ratio of the
  mst-socp objective and of the improved heuristic's objective to the best certified lower bound
  of ``solvers.bounds``; with ``--ratio-exact-max-n N``, also to the bound the MISOCP proves
  (``--ratio-exact-time-limit``) where at most N UAVs remain, so the ratio measures the
  heuristic rather than the weakness of the closed-form bounds;
* ``misocp``: for each n in ``--misocp-n``, status, gap and time of ``solve_misocp`` with
  ``--time-limit`` (targets: gap <= 1e-4 for n <= 20 and <= 5% for n = 50 within 60 s), and
  which part certified the bound (tree search, SCIP's rounds or a closed-form bound).
  ``--tree-search 0`` gives the SCIP-only solve for comparison.

Examples
--------
    .venv/bin/python benchmarks/bench_solvers.py                      # small defaults
    .venv/bin/python benchmarks/bench_solvers.py --socp-instances 50 --ratio-instances 20 \
        --misocp-n 10 20 50 --misocp-instances 5 --time-limit 60 --json out.json
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from functools import lru_cache
from typing import Iterator

import numpy as np

from usnet_opt.graph import is_connected
from usnet_opt.swarm import generate_connected_swarm

N_UAVS = 200


@lru_cache(maxsize=None)
def _swarm(seed: int) -> np.ndarray:
    return generate_connected_swarm(N_UAVS, seed=seed)


def destructions(k: int, count: int, first_seed: int = 0, max_seeds: int = 5000) -> Iterator[tuple[int, np.ndarray]]:
    """Yield ``count`` (seed, remaining positions) pairs whose destruction of k UAVs disconnects."""
    found = 0
    for seed in range(first_seed, first_seed + max_seeds):
        if found >= count:
            return
        removed = np.random.default_rng(seed).choice(N_UAVS, k, replace=False)
        keep = np.ones(N_UAVS, dtype=bool)
        keep[removed] = False
        remaining = _swarm(seed)[keep]
        if not is_connected(remaining):
            found += 1
            yield seed, remaining


def _summary(values: list[float]) -> str:
    if not values:
        return "n/a"
    return f"median {statistics.median(values):.4g}, worst {max(values):.4g} (of {len(values)})"


def bench_socp(instances: int, first_seed: int) -> dict:
    from solvers.planners import MSTSOCPPlanner
    from solvers.tree_socp import mst_socp

    cases = list(destructions(10, instances, first_seed))
    mst_socp(cases[0][1])  # warm-up: imports and cvxpy's first compile
    times, plan_times, statuses = [], [], []
    planner = MSTSOCPPlanner()
    for _, positions in cases:
        start = time.perf_counter()
        result = mst_socp(positions)
        times.append(time.perf_counter() - start)
        statuses.append(result.status.value)
        assert result.connected, "an mst-socp plan failed the connectivity re-check"
        plan_times.append(planner.plan(positions).wall_time_s)
    print(f"[socp] mst_socp, n = 190 remaining, {len(cases)} destructions: time {_summary(times)} s")
    print(f"[socp] MSTSOCPPlanner.plan (incl. validation and re-check): {_summary(plan_times)} s")
    print(f"[socp] statuses: { {s: statuses.count(s) for s in sorted(set(statuses))} }")
    return {"n": 190, "seeds": [s for s, _ in cases], "times_s": times, "plan_times_s": plan_times, "statuses": statuses}


def bench_ratios(instances: int, first_seed: int, counts: list[int], exact_max_n: int = 0, exact_time_limit: float = 20.0) -> dict:
    """Ratios to the best closed-form certified bound and, for n <= exact_max_n, to the MISOCP's proven bound."""
    from solvers.bounds import best_lower_bound
    from solvers.misocp import solve_misocp
    from solvers.tree_socp import improved_tree_socp, mst_socp

    out = {}
    exact_header = " | with the MISOCP's bound: mst-socp | improved | MISOCP status" if exact_max_n else ""
    print("[ratios] k destroyed | n left | mst-socp / bound | improved / bound | improved time (s) | bound used" + exact_header)
    for k in counts:
        rows = []
        for seed, positions in destructions(k, instances, first_seed):
            bound, name = best_lower_bound(positions)
            base = mst_socp(positions, lower_bound=bound)
            better = improved_tree_socp(positions, lower_bound=bound)
            row = {"seed": seed, "mst_socp_ratio": base.J_s_m / bound, "improved_ratio": better.J_s_m / bound,
                   "improved_time_s": better.wall_time_s, "bound_name": name}
            if N_UAVS - k <= exact_max_n:
                exact = solve_misocp(positions, time_limit=exact_time_limit)
                proven = max(bound, exact.lower_bound_m)
                row.update({"misocp_status": exact.status.value, "misocp_lower_bound": proven,
                            "mst_socp_exact_ratio": base.J_s_m / proven, "improved_exact_ratio": better.J_s_m / proven})
            rows.append(row)
        names = [r["bound_name"] for r in rows]
        line = (
            f"[ratios] {k:3d} | {N_UAVS - k:3d} | {_summary([r['mst_socp_ratio'] for r in rows])} | "
            f"{_summary([r['improved_ratio'] for r in rows])} | {_summary([r['improved_time_s'] for r in rows])} | "
            f"{ {n: names.count(n) for n in sorted(set(names))} }"
        )
        if exact_max_n and N_UAVS - k <= exact_max_n:
            statuses = [r["misocp_status"] for r in rows]
            line += (
                f" | {_summary([r['mst_socp_exact_ratio'] for r in rows])} | {_summary([r['improved_exact_ratio'] for r in rows])}"
                f" | { {v: statuses.count(v) for v in sorted(set(statuses))} }"
            )
        print(line)
        out[k] = {key: [r.get(key) for r in rows] for key in rows[0]} if rows else {}
    return out


def bench_misocp(
    instances: int,
    first_seed: int,
    sizes: list[int],
    time_limit: float,
    connectivity: str | None = None,
    cuts: list[str] | None = None,
    tree_search: float | None = None,
) -> dict:
    from solvers.misocp import MisocpOptions, solve_misocp

    fields: dict = {"time_limit": time_limit}
    if connectivity is not None:
        fields["connectivity"] = connectivity
    if cuts is not None:
        fields["cuts"] = tuple(c for c in cuts if c != "none")
    if tree_search is not None:
        fields["tree_search"] = tree_search
    options = MisocpOptions(**fields)
    out: dict = {"options": options.to_dict()}
    for n in sizes:
        rows = []
        for seed, positions in destructions(N_UAVS - n, instances, first_seed):
            result = solve_misocp(positions, options=options)
            rows.append(
                {
                    "seed": seed,
                    "status": result.status.value,
                    "gap": result.gap,
                    "objective": result.J_s_m,
                    "lower_bound": result.lower_bound_m,
                    "a_priori_bound": result.details.a_priori_bound_m,
                    "heuristic": result.details.heuristic_J_s_m,
                    "time_s": result.wall_time_s,
                    "nodes": result.details.scip_nodes,
                    "lower_bound_name": result.lower_bound_name,
                    "tree_search_nodes": (result.details.tree_search or {}).get("nodes"),
                }
            )
            print(
                f"[misocp]   n={n} seed={seed}: {result.status.value} J_s={result.J_s_m:.3f} "
                f"bound={result.lower_bound_m:.3f} gap={result.gap:.3g} heuristic={rows[-1]['heuristic']:.3f} "
                f"time={result.wall_time_s:.1f}s scip-nodes={rows[-1]['nodes']} tree-nodes={rows[-1]['tree_search_nodes']} "
                f"bound-by={rows[-1]['lower_bound_name']}",
                flush=True,
            )
        gaps = [r["gap"] for r in rows]
        statuses = [r["status"] for r in rows]
        print(
            f"[misocp] n = {n}, time limit {time_limit} s, connectivity {connectivity or 'default'}, "
            f"cuts {cuts if cuts is not None else 'default'}, tree search {tree_search if tree_search is not None else 'default'}: "
            f"gap {_summary(gaps)}; time {_summary([r['time_s'] for r in rows])} s; "
            f"gap <= 1e-4 in {sum(g <= 1e-4 for g in gaps)}/{len(gaps)}, <= 5% in {sum(g <= 0.05 for g in gaps)}/{len(gaps)}; "
            f"statuses { {s: statuses.count(s) for s in sorted(set(statuses))} }"
        )
        out[n] = rows
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--socp-instances", type=int, default=20, help="destructions for the timing section (0: skip)")
    parser.add_argument("--ratio-instances", type=int, default=3, help="destructions per count (0: skip)")
    parser.add_argument(
        "--ratio-exact-max-n", type=int, default=0,
        help="also give the ratios to the MISOCP's proven bound where at most this many UAVs remain (0: skip)",
    )
    parser.add_argument("--ratio-exact-time-limit", type=float, default=20.0, help="MISOCP time limit of those ratios (s)")
    parser.add_argument("--counts", type=int, nargs="*", default=list(range(10, 200, 20)), help="destruction counts")
    parser.add_argument("--misocp-n", type=int, nargs="*", default=[10], help="remaining-UAV counts for the MISOCP")
    parser.add_argument("--misocp-instances", type=int, default=2, help="destructions per MISOCP size (0: skip)")
    parser.add_argument("--time-limit", type=float, default=20.0, help="MISOCP time limit (s)")
    parser.add_argument(
        "--connectivity",
        default=None,
        choices=["cuts", "single-flow", "multi-flow"],
        help="connectivity formulation of the MISOCP (default: solve_misocp's default)",
    )
    parser.add_argument(
        "--cuts",
        nargs="*",
        default=None,
        choices=["two-hop", "coupled-cones", "none"],
        help="valid inequalities of the MISOCP ('none': no cuts; default: solve_misocp's default)",
    )
    parser.add_argument(
        "--tree-search",
        type=float,
        default=None,
        help="share of the MISOCP time limit for the tree search first (0: SCIP only; default: solve_misocp's default)",
    )
    parser.add_argument("--json", default=None, help="also write the raw numbers to this JSON file")
    args = parser.parse_args(argv)
    results: dict = {"args": vars(args)}
    if args.socp_instances > 0:
        results["socp"] = bench_socp(args.socp_instances, args.first_seed)
    if args.ratio_instances > 0:
        results["ratios"] = bench_ratios(
            args.ratio_instances, args.first_seed, args.counts, args.ratio_exact_max_n, args.ratio_exact_time_limit
        )
    if args.misocp_instances > 0 and args.misocp_n:
        results["misocp"] = bench_misocp(
            args.misocp_instances, args.first_seed, args.misocp_n, args.time_limit, args.connectivity, args.cuts, args.tree_search
        )
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(results, handle, indent=1, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
