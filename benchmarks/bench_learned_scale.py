"""Scale benchmark of the learned and graph-convolution methods (issue 13, "Ten thousand UAVs").

For a seeded connected swarm of N UAVs at the paper's density
(``generate_connected_swarm(N, seed=..., box=paper_density_box(N))``) and a one-off UED that
destroys half of it (``destroy_breaking``, Appendix A), each measurement runs in a fresh
subprocess and reports its wall time and its peak resident memory (``getrusage`` max RSS of
that subprocess, so imports and torch's own allocator count too):

* one plan each of CR-MGC (preset ``fair``, the default, and ``reference-code``, the authors'
  code's settings), GCN-2017, GCO and CEN (flown until connected or the horizon), at every N of
  ``--sizes``;
* CR-MGCM with the monitoring mechanism for the 450 steps of a shipped general-UED scenario at
  ``--monitoring-size`` UAVs (``--monitoring-size 0`` skips it). The scenario's destruction counts
  were written for 200 UAVs; they are scaled by N / 200 so that the same share of the swarm is
  destroyed (``--no-scale-events`` keeps them).

Targets of the issue: CR-MGC at N = 2,000 under 30 s per plan and 2 GB.

Usage::

    .venv/bin/python benchmarks/bench_learned_scale.py --sizes 200,1000,2000 --repeats 3
    .venv/bin/python benchmarks/bench_learned_scale.py --sizes 200 --repeats 1 --monitoring-size 0 --json out.json
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from typing import Any

PLANNERS = {
    "crmgc": ("crmgc", {}),
    "crmgc-reference-code": ("crmgc", {"preset": "reference-code"}),
    "gcn2017": ("gcn2017", {}),
    "gco": ("gco", {}),
    "cen": ("cen", {}),
}


def _swarm(n: int, seed: int):
    import numpy as np

    from usnet_opt.sim.ued import destroy_breaking
    from usnet_opt.swarm import generate_connected_swarm, paper_density_box

    swarm = generate_connected_swarm(n, seed=seed, box=paper_density_box(n))
    return swarm, np.delete(swarm, destroy_breaking(swarm, n // 2, seed=seed), axis=0)


def _measure_plan(label: str, n: int, seed: int) -> dict[str, Any]:
    import warnings

    from usnet_opt.methods.registry import get_method
    from usnet_opt.sim.planning import plan_with

    name, options = PLANNERS[label]
    _, remaining = _swarm(n, seed)
    method = get_method(name, **options)
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plan = plan_with(method, remaining, seed=seed)
    wall = time.perf_counter() - start
    info = plan.info
    return {"connected": bool(plan.connected), "J_s_m": float(plan.max_displacement), "wall_s": wall,
            "remaining": int(remaining.shape[0]),
            "details": {k: info.get(k) for k in ("episodes", "graph_time_s", "network_time_s", "fallback_used",
                                                 "k_star", "steps_to_connect") if k in info}}


def _measure_monitoring(n: int, seed: int, scenario_name: str, scale: bool, horizon: int | None,
                        method: str = "crmgcm") -> dict[str, Any]:
    import warnings

    from usnet_opt.methods.registry import get_method
    from usnet_opt.sim.simulator import simulate
    from usnet_opt.sim.ued import DestructionEvent, Scenario, scenario_by_name

    swarm, _ = _swarm(n, seed)
    scenario = scenario_by_name(scenario_name)
    if scale:
        factor = n / 200.0
        scenario = Scenario(scenario.name, tuple(DestructionEvent(e.step, count=int(round(e.count * factor)))
                                                 for e in scenario.events), scenario.horizon)
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = simulate(swarm, get_method(method), scenario=scenario, seed=seed, information="monitoring",
                          horizon=horizon)
    wall = time.perf_counter() - start
    info = result.method_info
    return {"wall_s": wall, "J_c": float(result.J_c), "horizon": int(result.horizon),
            "details": {"planner_runs": info.get("planner_runs"), "replans": info.get("replans"),
                        "planner_wall_time_s": info.get("planner_wall_time_s"),
                        "monitoring_and_control_s": wall - float(info.get("planner_wall_time_s") or 0.0),
                        "destroyed": sum(len(i) for _, i in result.events)}}


def _child(spec: dict[str, Any]) -> None:
    import resource

    if spec["kind"] == "plan":
        out = _measure_plan(spec["label"], spec["n"], spec["seed"])
    else:
        out = _measure_monitoring(spec["n"], spec["seed"], spec["scenario"], spec["scale"], spec["horizon"],
                                  spec.get("method", "crmgcm"))
    out["max_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps(out))


def _run(spec: dict[str, Any], timeout: float) -> dict[str, Any]:
    env = {**os.environ, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "1"),
           "MKL_NUM_THREADS": os.environ.get("MKL_NUM_THREADS", "1")}
    try:
        done = subprocess.run([sys.executable, __file__, "--child", json.dumps(spec)], capture_output=True, text=True,
                              timeout=timeout, env=env, check=False)
    except subprocess.TimeoutExpired:
        return {"error": f"timed out after {timeout:.0f} s"}
    if done.returncode != 0:
        return {"error": done.stderr.strip().splitlines()[-1] if done.stderr.strip() else f"exit {done.returncode}"}
    return json.loads(done.stdout.strip().splitlines()[-1])


def _summarise(label: str, n: int, runs: list[dict[str, Any]]) -> dict[str, Any]:
    good = [r for r in runs if "error" not in r]
    row: dict[str, Any] = {"method": label, "N": n, "runs": runs}
    if good:
        row["median_wall_s"] = statistics.median(r["wall_s"] for r in good)
        row["median_max_rss_mb"] = statistics.median(r["max_rss_mb"] for r in good)
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", default="200,1000,2000", help="swarm sizes N before the UED (comma separated)")
    parser.add_argument("--repeats", type=int, default=3, help="fresh subprocesses per measurement (median)")
    parser.add_argument("--methods", default=",".join(PLANNERS), help=f"planners, from {','.join(PLANNERS)}")
    parser.add_argument("--seed", type=int, default=0, help="seed of the swarm, the UED and the methods")
    parser.add_argument("--monitoring-size", type=int, default=2000, help="N of the CR-MGCM run (0 skips it)")
    parser.add_argument("--monitoring-repeats", type=int, default=1, help="repeats of the CR-MGCM run")
    parser.add_argument("--monitoring-horizon", type=int, default=None, help="steps of the CR-MGCM run (scenario's: 450)")
    parser.add_argument("--scenario", default="general-01", help="shipped general-UED scenario of the CR-MGCM run")
    parser.add_argument("--monitoring-method", default="crmgcm",
                        help="method flown on the monitoring databases (crmgcm; cen times the mechanism itself)")
    parser.add_argument("--no-scale-events", action="store_true", help="keep the scenario's 200-UAV destruction counts")
    parser.add_argument("--timeout", type=float, default=3600.0, help="seconds allowed per subprocess")
    parser.add_argument("--json", default=None, help="also write the results to this file")
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child is not None:
        _child(json.loads(args.child))
        return 0
    if args.repeats < 1:
        parser.error(f"--repeats must be at least 1. Got {args.repeats} instead.")
    sizes = [int(s) for s in args.sizes.split(",") if s.strip()]
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    unknown = sorted(set(methods) - set(PLANNERS))
    if unknown:
        parser.error(f"--methods must be among {','.join(PLANNERS)}. Got {','.join(unknown)} instead.")
    rows = []
    print(f"{'method':22s} {'N':>6s} {'n':>6s} {'median s':>9s} {'max RSS MB':>11s}  connected  details")
    for n in sizes:
        for label in methods:
            runs = [_run({"kind": "plan", "label": label, "n": n, "seed": args.seed}, args.timeout)
                    for _ in range(args.repeats)]
            row = _summarise(label, n, runs)
            rows.append(row)
            first = next((r for r in runs if "error" not in r), runs[0])
            if "error" in first:
                print(f"{label:22s} {n:6d} {'':>6s} error: {first['error']}")
            else:
                print(f"{label:22s} {n:6d} {first['remaining']:6d} {row['median_wall_s']:9.2f} "
                      f"{row['median_max_rss_mb']:11.0f}  {str(first['connected']):9s}  {first['details']}", flush=True)
    if args.monitoring_size > 0:
        spec = {"kind": "monitoring", "n": args.monitoring_size, "seed": args.seed, "scenario": args.scenario,
                "scale": not args.no_scale_events, "horizon": args.monitoring_horizon, "method": args.monitoring_method}
        runs = [_run(spec, args.timeout) for _ in range(args.monitoring_repeats)]
        label = f"{args.monitoring_method}-monitoring"
        row = _summarise(label, args.monitoring_size, runs)
        rows.append(row)
        first = next((r for r in runs if "error" not in r), runs[0])
        if "error" in first:
            print(f"{label:22s} {args.monitoring_size:6d} error: {first['error']}")
        else:
            print(f"{label:22s} {args.monitoring_size:6d} {'':>6s} {row['median_wall_s']:9.2f} "
                  f"{row['median_max_rss_mb']:11.0f}  J_c={first['J_c']:.3f} steps={first['horizon']} {first['details']}")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump({"seed": args.seed, "rows": rows}, handle, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
