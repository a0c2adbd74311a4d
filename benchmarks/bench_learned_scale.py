"""Scale benchmark of the learned methods (issues 13, 28 point 4 and 30 points 3 and 4).

Sections (``--section``, repeatable; default: scale):

scale       For every N of ``--sizes`` and every method of ``--methods``: ``--cases`` seeded one-off
            UEDs that destroy half of a connected N-UAV swarm at the paper's density
            (``generate_connected_swarm(N, seed=0, box=paper_density_box(N))``, ``destroy_breaking``
            with seed = case), each plan in a fresh subprocess on one thread
            (``OMP_NUM_THREADS=1``; the methods' own thread policy inside). Prints method, N, n
            (the remaining UAVs), the median and worst wall and CPU time per plan, the peak RSS
            (``getrusage`` of the subprocess, imports and torch's allocator included), the mean
            J_s, connected plans k/cases and the median pairwise distance of the targets against
            the remaining swarm's (a collapsed plan puts every target within metres of one point).
            The field's controllers (MDSG-GC, DEMD) plan once from the remaining UAVs and the
            destroyed UAVs' last positions (``plan_after``), as in a simulated run; CEN is flown
            until connected (``plan_with``).
quality     Mean J_s and the median time per plan of ``--methods`` on the same seeded 200-UAV cases
            as the one-off sweep (Fig. 11's swarm, seed 0; destroyed counts of ``--counts``,
            trial seeds ``--first-seed`` onwards, ``--seeds`` of them), in this process. ``--json`` stores the run,
            ``--baseline FILE`` prints each method's change against a stored run (same cases).
propagation MDSG-GC's propagation of one k-hop damage-differential graph (one UED destroying half
            of the swarm at each N of ``--sizes``, k = 1..10, width 128 and 512), forward and
            backward: the dense (N', N') product, the two dense blocks and the sparse CSR product of
            :class:`usnet_opt.methods.mdsg_gc.DamageDifferentialPropagation`, with the share of
            remaining-destroyed pairs each graph links (what ``SPARSE_BLOCK_SHARE`` is chosen from).
monitoring  CR-MGCM with the monitoring mechanism for the 450 steps of a shipped general-UED
            scenario at ``--monitoring-size`` UAVs, destruction counts scaled by N / 200.

Examples::

    .venv/bin/python benchmarks/bench_learned_scale.py --sizes 200,1000,2000 --cases 3
    .venv/bin/python benchmarks/bench_learned_scale.py --section quality --methods mdsg-gc,demd --json after.json \\
        --baseline before.json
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

#: label -> (registered method, constructor options)
METHODS = {
    "crmgc": ("crmgc", {}),
    "crmgc-reference-code": ("crmgc", {"preset": "reference-code"}),
    "gcn2017": ("gcn2017", {}),
    "mdsg-gc": ("mdsg-gc", {}),
    "mdsg-gc-published": ("mdsg-gc", {"width": 512, "learning_rate": 1e-4}),
    "demd": ("demd", {}),
    "gco": ("gco", {}),
    "cen": ("cen", {}),
}
DEFAULT_SCALE_METHODS = ("crmgc", "gcn2017", "mdsg-gc", "demd", "gco", "cen")


def _swarm(n: int):
    from usnet_opt.swarm import generate_connected_swarm, paper_density_box

    return generate_connected_swarm(n, seed=0, box=paper_density_box(n))


def _method(label: str, extra: dict[str, Any] | None = None):
    from usnet_opt.methods.registry import get_method

    name, options = METHODS[label]
    return get_method(name, **{**options, **(extra or {})})


def plan_once(method, swarm, destroyed, seed: int):
    """(plan, CPU seconds) of one plan of ``method`` after ``destroyed`` (indices into ``swarm``)."""
    import warnings

    import numpy as np

    from usnet_opt.links import DEFAULT_LINK_MODEL
    from usnet_opt.sim.planning import plan_with

    alive = np.ones(len(swarm), bool)
    alive[np.asarray(destroyed, dtype=int)] = False
    remaining, lost = swarm[alive], swarm[~alive]
    start = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if hasattr(method, "plan_after"):
            method.reset(swarm, link_model=DEFAULT_LINK_MODEL, seed=seed)
            plan = method.plan_after(remaining, lost, link_model=DEFAULT_LINK_MODEL, seed=seed)
        else:
            plan = plan_with(method, remaining, seed=seed, destroyed_positions=lost)
    return plan, time.process_time() - start


def _spread(points) -> float:
    """Median pairwise distance of ``points`` (a random 2,000 of them beyond that many)."""
    import numpy as np
    from scipy.spatial.distance import pdist

    if len(points) > 2000:
        points = points[np.random.default_rng(0).choice(len(points), 2000, replace=False)]
    return float(np.median(pdist(points)))


def _child_plan(spec: dict[str, Any]) -> dict[str, Any]:
    import numpy as np

    from usnet_opt.sim.ued import destroy_breaking

    swarm = _swarm(spec["n"])
    destroyed = destroy_breaking(swarm, spec["n"] // 2, seed=spec["case"])
    method = _method(spec["label"])
    wall = time.perf_counter()
    plan, cpu = plan_once(method, swarm, destroyed, spec["case"])
    wall = time.perf_counter() - wall
    remaining = np.delete(swarm, destroyed, axis=0)
    return {"connected": bool(plan.connected), "J_s_m": float(plan.J_s_m), "wall_s": wall, "cpu_s": cpu,
            "remaining": int(len(remaining)), "spread_m": _spread(plan.targets), "swarm_spread_m": _spread(remaining),
            "details": {k: plan.info.get(k) for k in ("episodes", "fallback_used", "method_connected", "gcn_connected",
                                                      "hops", "steps_to_connect") if k in plan.info}}


def _child_monitoring(spec: dict[str, Any]) -> dict[str, Any]:
    import warnings

    from usnet_opt.methods.registry import get_method
    from usnet_opt.sim.simulator import simulate
    from usnet_opt.sim.ued import DestructionEvent, Scenario, scenario_by_name

    n = spec["n"]
    swarm = _swarm(n)
    scenario = scenario_by_name(spec["scenario"])
    if spec["scale"]:
        factor = n / 200.0
        scenario = Scenario(scenario.name, tuple(DestructionEvent(e.step, count=int(round(e.count * factor)))
                                                 for e in scenario.events), scenario.horizon)
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = simulate(swarm, get_method(spec["method"]), scenario=scenario, seed=0, information="monitoring",
                          horizon=spec["horizon"])
    wall = time.perf_counter() - start
    info = result.method_info
    return {"wall_s": wall, "J_c": float(result.J_c), "horizon": int(result.horizon),
            "details": {"planner_runs": info.get("planner_runs"), "replans": info.get("replans"),
                        "planner_wall_time_s": info.get("planner_wall_time_s"),
                        "destroyed": sum(len(i) for _, i in result.events)}}


def _child(spec: dict[str, Any]) -> None:
    import resource

    out = _child_plan(spec) if spec["kind"] == "plan" else _child_monitoring(spec)
    out["max_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps(out))


def _run(spec: dict[str, Any], timeout: float) -> dict[str, Any]:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    try:
        done = subprocess.run([sys.executable, __file__, "--child", json.dumps(spec)], capture_output=True, text=True,
                              timeout=timeout, env=env, check=False)
    except subprocess.TimeoutExpired:
        return {"error": f"timed out after {timeout:.0f} s"}
    if done.returncode != 0:
        return {"error": done.stderr.strip().splitlines()[-1] if done.stderr.strip() else f"exit {done.returncode}"}
    return json.loads(done.stdout.strip().splitlines()[-1])


def section_scale(args) -> list[dict[str, Any]]:
    rows = []
    print(f"{'method':22s} {'N':>5s} {'n':>5s} {'median s':>9s} {'worst s':>8s} {'med CPU s':>9s} {'peak RSS MB':>11s} "
          f"{'mean J_s m':>10s} {'connected':>9s} {'spread m':>9s} {'swarm m':>8s}  load")
    for n in args.sizes:
        for label in args.methods:
            runs = [_run({"kind": "plan", "label": label, "n": n, "case": case}, args.timeout)
                    for case in range(args.first_case, args.first_case + args.cases)]
            good = [r for r in runs if "error" not in r]
            row: dict[str, Any] = {"method": label, "N": n, "runs": runs, "load": os.getloadavg()[0]}
            if not good:
                print(f"{label:22s} {n:5d} error: {runs[0]['error']}", flush=True)
                rows.append(row)
                continue
            row.update({
                "remaining": good[0]["remaining"],
                "median_wall_s": statistics.median(r["wall_s"] for r in good),
                "worst_wall_s": max(r["wall_s"] for r in good),
                "median_cpu_s": statistics.median(r["cpu_s"] for r in good),
                "peak_rss_mb": max(r["max_rss_mb"] for r in good),
                "mean_J_s_m": statistics.fmean(r["J_s_m"] for r in good),
                "connected": sum(r["connected"] for r in good),
                "median_spread_m": statistics.median(r["spread_m"] for r in good),
                "swarm_spread_m": statistics.median(r["swarm_spread_m"] for r in good),
                "errors": len(runs) - len(good),
            })
            rows.append(row)
            print(f"{label:22s} {n:5d} {row['remaining']:5d} {row['median_wall_s']:9.2f} {row['worst_wall_s']:8.2f} "
                  f"{row['median_cpu_s']:9.2f} {row['peak_rss_mb']:11.0f} {row['mean_J_s_m']:10.1f} "
                  f"{row['connected']:>4d}/{len(runs):<4d} {row['median_spread_m']:9.1f} {row['swarm_spread_m']:8.1f}"
                  f"  {row['load']:.1f}", flush=True)
    return rows


def quality_cases(counts: list[int], seeds: int, first_seed: int = 0):
    """(destroyed count, trial seed, swarm, destroyed indices) of the one-off sweep's instances."""
    from validation.experiments.profiles import one_off_instance, swarm_parameters

    out = []
    for count in counts:
        for seed in range(first_seed, first_seed + seeds):
            swarm, destroyed, _ = one_off_instance({**swarm_parameters(), "destroyed": count}, seed)
            out.append((count, seed, swarm, destroyed))
    return out


def section_quality(args) -> dict[str, Any]:
    cases = quality_cases(args.counts, args.seeds, args.first_seed)
    baseline = {}
    if args.baseline:
        with open(args.baseline) as handle:
            baseline = json.load(handle).get("quality", {})
    out: dict[str, Any] = {}
    print(f"{'method':22s} {'cases':>5s} {'mean J_s m':>10s} {'connected':>9s} {'median CPU s':>12s} "
          f"{'median wall s':>13s}  against the baseline")
    for label in args.methods:
        method = _method(label, args.options)
        rows = []
        for count, seed, swarm, destroyed in cases:
            wall = time.perf_counter()
            plan, cpu = plan_once(method, swarm, destroyed, seed)
            rows.append({"destroyed": count, "seed": seed, "J_s_m": float(plan.J_s_m),
                         "connected": bool(plan.connected), "cpu_s": cpu, "wall_s": time.perf_counter() - wall})
        mean = statistics.fmean(r["J_s_m"] for r in rows)
        summary = {"cases": rows, "mean_J_s_m": mean, "connected": sum(r["connected"] for r in rows),
                   "median_cpu_s": statistics.median(r["cpu_s"] for r in rows),
                   "median_wall_s": statistics.median(r["wall_s"] for r in rows), "load": os.getloadavg()[0]}
        out[label] = summary
        against = ""
        if label in baseline:
            before = baseline[label]
            same = [(a["J_s_m"], b["J_s_m"]) for a, b in zip(rows, before["cases"])
                    if (a["destroyed"], a["seed"]) == (b["destroyed"], b["seed"])]
            if len(same) == len(rows):
                change = sum(a for a, _ in same) / sum(b for _, b in same) - 1.0
                against = (f"mean J_s {before['mean_J_s_m']:.1f} m -> {mean:.1f} m ({100 * change:+.1f}%), CPU "
                           f"{before['median_cpu_s']:.2f} -> {summary['median_cpu_s']:.2f} s")
            else:
                against = "the baseline holds other cases"
        print(f"{label:22s} {len(rows):5d} {mean:10.1f} {summary['connected']:>4d}/{len(rows):<4d} "
              f"{summary['median_cpu_s']:12.2f} {summary['median_wall_s']:13.2f}  {against}", flush=True)
    return out


def _cpu_ms(work, repeats: int = 3) -> float:
    work()
    start = time.process_time()
    for _ in range(repeats):
        work()
    return (time.process_time() - start) / repeats * 1e3


def section_propagation(args) -> list[dict[str, Any]]:
    import numpy as np
    import torch

    from usnet_opt.area import swarm_area
    from usnet_opt.links import DEFAULT_LINK_MODEL
    from usnet_opt.methods._mdsg_common import hop_counts
    from usnet_opt.methods.mdsg_gc import DamageDifferentialPropagation
    from usnet_opt.sim.ued import destroy_breaking

    rows = []
    print(f"{'N':>5s} {'k':>3s} {'width':>5s} {'linked share':>12s} {'dense ms':>9s} {'blocks ms':>9s} {'sparse ms':>9s}")
    for n_total in args.sizes:
        swarm = _swarm(n_total)
        destroyed = destroy_breaking(swarm, n_total // 2, seed=0)
        alive = np.ones(n_total, bool)
        alive[destroyed] = False
        nodes = np.vstack([swarm[alive], swarm[~alive], np.asarray(swarm_area(swarm).centre)[None, :]])
        n = int(alive.sum())
        reach = hop_counts(nodes, DEFAULT_LINK_MODEL)[:n, n:-1]
        for k in range(1, 11):
            blocks = DamageDifferentialPropagation(reach, (k,), sparse_share=0.0, dtype=torch.float32)
            sparse = DamageDifferentialPropagation(reach, (k,), sparse_share=1.0, dtype=torch.float32)
            dense = torch.as_tensor(blocks.dense_matrices(), dtype=torch.float32)
            for width in (128, 512):
                y = torch.randn(1, len(nodes), width, requires_grad=True)
                times = {name: _cpu_ms(lambda apply=apply: apply(y).sum().backward())
                         for name, apply in (("dense", lambda v: dense @ v), ("blocks", blocks), ("sparse", sparse))}
                share = float((reach <= k).mean())
                rows.append({"N": n_total, "k": k, "width": width, "share": share, **times})
                print(f"{n_total:5d} {k:3d} {width:5d} {share:12.3f} {times['dense']:9.2f} {times['blocks']:9.2f} "
                      f"{times['sparse']:9.2f}", flush=True)
    return rows


def section_monitoring(args) -> list[dict[str, Any]]:
    rows = []
    for n in args.monitoring_sizes:
        spec = {"kind": "monitoring", "n": n, "scenario": args.scenario, "scale": True,
                "horizon": args.monitoring_horizon, "method": "crmgcm"}
        result = _run(spec, args.timeout)
        rows.append({"method": "crmgcm-monitoring", "N": n, **result})
        if "error" in result:
            print(f"crmgcm-monitoring {n:6d} error: {result['error']}")
        else:
            print(f"crmgcm-monitoring {n:6d} {result['wall_s']:9.2f} s {result['max_rss_mb']:7.0f} MB "
                  f"J_c={result['J_c']:.3f} steps={result['horizon']} {result['details']}  load {os.getloadavg()[0]:.1f}",
                  flush=True)
    return rows


def _ints(text: str) -> list[int]:
    return [int(part) for part in text.split(",") if part.strip()]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--section", action="append", choices=("scale", "quality", "propagation", "monitoring"),
                        help="what to run (repeatable; default: scale)")
    parser.add_argument("--sizes", default="200,1000,2000", help="swarm sizes N before the UED (comma separated)")
    parser.add_argument("--cases", type=int, default=3, help="seeded UEDs per N and method (scale)")
    parser.add_argument("--first-case", type=int, default=0, help="seed of the first UED (scale)")
    parser.add_argument("--methods", default=None, help=f"labels, from {','.join(METHODS)}")
    parser.add_argument("--counts", default="10,50,100,150,190", help="destroyed counts of the quality cases")
    parser.add_argument("--seeds", type=int, default=4, help="trial seeds per destroyed count (quality)")
    parser.add_argument("--first-seed", type=int, default=0, help="first trial seed of the quality cases")
    parser.add_argument("--baseline", default=None, help="a --json file of an earlier quality run to compare with")
    parser.add_argument("--options", type=json.loads, default={},
                        help="constructor options (JSON) added to every method of the quality section")
    parser.add_argument("--monitoring-sizes", default="1000,2000", help="N of the CR-MGCM runs (monitoring)")
    parser.add_argument("--monitoring-horizon", type=int, default=None, help="steps of the CR-MGCM run (scenario's: 450)")
    parser.add_argument("--scenario", default="general-01", help="shipped general-UED scenario of the CR-MGCM run")
    parser.add_argument("--timeout", type=float, default=3600.0, help="seconds allowed per subprocess")
    parser.add_argument("--json", default=None, help="also write the results to this file")
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child is not None:
        _child(json.loads(args.child))
        return 0
    sections = args.section or ["scale"]
    if args.cases < 1 or args.seeds < 1:
        parser.error(f"--cases and --seeds must be at least 1. Got {args.cases} and {args.seeds} instead.")
    args.sizes, args.counts, args.monitoring_sizes = _ints(args.sizes), _ints(args.counts), _ints(args.monitoring_sizes)
    args.methods = ([m.strip() for m in args.methods.split(",") if m.strip()] if args.methods
                    else list(DEFAULT_SCALE_METHODS))
    if args.baseline is not None and not os.path.isfile(args.baseline):
        parser.error(f"--baseline must be a JSON file of an earlier quality run. Got {args.baseline!r} instead.")
    unknown = sorted(set(args.methods) - set(METHODS))
    if unknown:
        parser.error(f"--methods must be among {','.join(METHODS)}. Got {','.join(unknown)} instead.")
    import torch

    torch.set_num_threads(1)
    results: dict[str, Any] = {"load_before": os.getloadavg()[0], "argv": sys.argv[1:]}
    for section in sections:
        results[section] = {"scale": section_scale, "quality": section_quality, "propagation": section_propagation,
                            "monitoring": section_monitoring}[section](args)
    results["load_after"] = os.getloadavg()[0]
    print(f"machine load average (1 min) before/after: {results['load_before']:.2f} / {results['load_after']:.2f} "
          f"on {os.cpu_count()} CPUs")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(results, handle, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
