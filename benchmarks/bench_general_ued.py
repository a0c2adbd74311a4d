"""General-UED benchmark: J_c with the monitoring mechanism and J_c^G with global information for
every method on the shipped scenarios, and the wall time of one 450-step run of each.

For each method and scenario (200 UAVs, seeded swarm, seed 0 for the events):

* baselines (cen, hero, sidr, csds): the same controller with ``information="monitoring"``
  (J_c) and ``information="global"`` (J_c^G);
* crmgcm: CR-MGCM under monitoring (J_c) and CR-MGCM_glob (J_c^G);
* gcn2017: the GCN-2017 planner run through the same Algorithm-3 machinery (on each distinct
  view under monitoring, on the true positions for J_c^G), persistent network as in the
  comparison's general-UED runs.

``--variant paper`` (default): CR-MGCM as Algorithm 3 and the paper's monitoring model (no ghost
relays); ``--variant published``: the comparison code's CR-MGCM and its ghost relays. Baselines
run their default (published) behaviour unless ``--baseline-variant fixed``.

Timing targets (medians of ``--repeats`` runs of general-01 under monitoring): crmgcm < 60 s,
each baseline < 10 s.

Usage::

    .venv/bin/python benchmarks/bench_general_ued.py --methods cen,hero --scenarios general-01 --repeats 3
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from typing import Any

import numpy as np

BASELINES = ("cen", "hero", "sidr", "csds")
ALL_METHODS = ("cen", "hero", "sidr", "csds", "gcn2017", "crmgcm")


def build(method: str, information: str, args: argparse.Namespace):
    """The controller used for ``method`` under ``information`` and its monitoring options."""
    from usnet_opt.methods.registry import get_method

    ghost = args.variant == "published"
    monitoring_options = {"ghost_relays": ghost}
    planner_options = json.loads(args.planner_options) if args.planner_options else {}
    if method in BASELINES:
        options = {} if method == "cen" else {"variant": args.baseline_variant}
        return get_method(method, **options), monitoring_options
    if method in ("crmgcm", "gcn2017"):
        name = "crmgcm" if information == "monitoring" else "crmgcm-glob"
        options: dict[str, Any] = {"variant": args.variant, "inertia": args.inertia, **planner_options}
        if method == "gcn2017":
            options.update(planner_name="gcn2017", persistent=True)
        return get_method(name, **options), monitoring_options
    raise SystemExit(f"unknown method {method!r}; choose from {', '.join(ALL_METHODS)}")


def run_one(positions: np.ndarray, method: str, scenario, information: str, args) -> dict[str, Any]:
    from usnet_opt.sim.simulator import simulate

    controller, monitoring_options = build(method, information, args)
    start = time.perf_counter()
    result = simulate(
        positions, controller, scenario=scenario, seed=args.seed, information=information,
        monitoring_options=monitoring_options if information == "monitoring" else None,
    )
    wall = time.perf_counter() - start
    info = result.method_info
    return {
        "method": method,
        "scenario": scenario.name,
        "information": information,
        "J_c": result.J_c,
        "steps_connected": result.steps_connected,
        "longest_disconnected_stretch": result.longest_disconnected_stretch,
        "wall_time_s": wall,
        "planner_runs": info.get("planner_runs"),
        "replans": info.get("replans"),
    }


def monitoring_update_cost(positions: np.ndarray, repeats: int = 200) -> float:
    """Median milliseconds of one MonitoringState.update at this swarm size (split swarm)."""
    from usnet_opt.sim.monitoring import MonitoringState

    state = MonitoringState(positions)
    alive = np.ones(positions.shape[0], dtype=bool)
    dead = np.arange(0, positions.shape[0], 4)
    alive[dead] = False
    state.update(positions, alive, dead)
    times = []
    rng = np.random.default_rng(0)
    for _ in range(repeats):
        moved = positions + rng.normal(scale=1.0, size=positions.shape)
        start = time.perf_counter()
        state.update(moved, alive, np.zeros(0, dtype=int))
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--methods", default=",".join(ALL_METHODS), help="comma-separated (default: all six)")
    parser.add_argument("--scenarios", default="all", help="comma-separated names or 'all' (default)")
    parser.add_argument("--seed", type=int, default=0, help="events and methods seed (default 0)")
    parser.add_argument("--swarm-seed", type=int, default=0, help="seed of the 200-UAV swarm (default 0)")
    parser.add_argument("--variant", choices=("paper", "published"), default="paper")
    parser.add_argument("--baseline-variant", choices=("published", "fixed"), default="published")
    parser.add_argument("--inertia", type=int, default=100, help="CR-MGCM kappa (default 100)")
    parser.add_argument("--planner-options", default=None, help="JSON options of the CR-MGC / GCN-2017 planner")
    parser.add_argument("--repeats", type=int, default=1, help="timing runs of general-01 per method (median)")
    parser.add_argument("--no-sweep", action="store_true", help="timing only, skip the J_c table")
    parser.add_argument("--json", default=None, help="write all records to this JSON file")
    args = parser.parse_args(argv)

    from usnet_opt.sim.ued import load_scenarios, scenario_by_name
    from usnet_opt.swarm import generate_connected_swarm

    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    scenarios = load_scenarios() if args.scenarios == "all" else [scenario_by_name(s.strip()) for s in args.scenarios.split(",")]
    positions = generate_connected_swarm(200, seed=args.swarm_seed)
    print(f"swarm: 200 UAVs, seed {args.swarm_seed}; events seed {args.seed}; variant {args.variant} "
          f"(ghost relays {'on' if args.variant == 'published' else 'off'}); baselines {args.baseline_variant}")
    print(f"monitoring update at N=200: {monitoring_update_cost(positions):.2f} ms (median)")
    records: list[dict[str, Any]] = []

    print("\ntiming: general-01, monitoring, 450 steps")
    general01 = scenario_by_name("general-01")
    timings: dict[str, float] = {}
    for method in methods:
        walls = []
        for _ in range(args.repeats):
            record = run_one(positions, method, general01, "monitoring", args)
            walls.append(record["wall_time_s"])
            records.append({**record, "timing_run": True})
        timings[method] = statistics.median(walls)
        target = 60.0 if method in ("crmgcm", "gcn2017") else 10.0
        print(f"  {method:10s} median {timings[method]:8.2f} s over {len(walls)} run(s)  (target < {target:.0f} s: "
              f"{'met' if timings[method] < target else 'NOT met'})", flush=True)

    if not args.no_sweep:
        print("\nJ_c (monitoring) / J_c^G (global)")
        header = "  scenario    " + "".join(f"{m:>18s}" for m in methods)
        print(header)
        table: dict[str, dict[str, tuple[float, float]]] = {m: {} for m in methods}
        for scenario in scenarios:
            cells = []
            for method in methods:
                monitored = run_one(positions, method, scenario, "monitoring", args)
                glob = run_one(positions, method, scenario, "global", args)
                records.extend([monitored, glob])
                table[method][scenario.name] = (monitored["J_c"], glob["J_c"])
                cells.append(f"{monitored['J_c']:.3f} / {glob['J_c']:.3f}")
            print(f"  {scenario.name:12s}" + "".join(f"{c:>18s}" for c in cells), flush=True)
        print("  mean        " + "".join(
            f"{np.mean([v[0] for v in table[m].values()]):.3f} / {np.mean([v[1] for v in table[m].values()]):.3f}".rjust(18)
            for m in methods))
        if "crmgcm" in methods:
            jc = float(np.mean([v[0] for v in table["crmgcm"].values()]))
            jg = float(np.mean([v[1] for v in table["crmgcm"].values()]))
            ratio = jc / jg if jg > 0 else float("nan")
            print(f"\nCR-MGCM: mean J_c = {jc:.3f}, mean J_c^G (CR-MGCM_glob) = {jg:.3f}, ratio = {100 * ratio:.2f}% "
                  f"(paper: 0.311 / 0.317 = 98.11%)")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump({"args": vars(args), "timings_s": timings, "records": records}, handle, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
