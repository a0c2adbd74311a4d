"""Fig. 10 again: meta (the shipped store) against pre-trained and random initialisation (issue 16).

On seeded one-off UEDs of a 200-UAV swarm (``--sets bench held-out``: the 30 cases of
``benchmarks/bench_crmgc.py`` at seed 0, and 30 more at seed 10000), each initialisation is trained
on-line with the ``fair`` settings (Adam 1e-3, width 128, Q = 8) and measured three ways:

(a) episodes to the early-stop quality: the first on-line episode whose best loss so far is within
    5 % of the best loss the random-init run reaches in its 200 episodes on that case (median over
    the cases that reach it, and how many never do within 200);
(b) the plan's J_s (largest displacement, metres; the GCO fallback's when the GCN output is
    disconnected) and the share of connected GCN outputs at M = 50 (``CRMGC(preset="paper")``)
    and M = 200 (``CRMGC()``, the ``fair`` default), through the planner itself;
(c) the mean initial loss (M = 0) and the share of connected initial outputs;
and whether the shipped store slows a plan: the store's load time, and ``CRMGC()`` against
``CRMGC(meta_store="shipped")`` at M = 200, interleaved on 10 bench cases (``--timing-repeats``).

Plan J_s counts the GCO fallback's J_s where the GCN output is disconnected, so a start whose
outputs often fall apart can show a low plan J_s that is the GCO's, not the GCN's; the tables
therefore also give the GCN's own mean faithful loss (tau = 1000 per extra cluster) and its J_s
over the cases where it is connected.

Initialisations: ``random`` (the planner's default), ``pretrained`` (:func:`usnet_opt.gcn.meta.pretrain`
on the same topologies, seed and number of episodes as the store's meta-training: two plain Adam
steps per episode), ``pretrained+guard`` (the same with the store's connectivity guard, a control:
does the gain come from the support/query split or from the guard?) and ``meta`` (the shipped
store, ``CRMGC(meta_store="shipped")``).

Example (quote the printed output; about 10-15 min on a busy 2-core machine)::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_meta.py --json /tmp/bench_meta.json
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

#: Early-stop quality: within this factor of the random-init run's best loss after 200 episodes.
QUALITY = 1.05
#: Reference-code preset (width 500, up to 1000 episodes), mean plan J_s from benchmarks/bench_crmgc.py
#: on the same cases (quoted, not rerun here unless --reference).
REFERENCE_CODE_MEAN_J_S = {"bench": 357.2, "held-out": 402.8}
SET_SEEDS = {"bench": 0, "held-out": 10000}


def instances(count: int = 30, seed: int = 0):
    """The seeded one-off UEDs of benchmarks/bench_crmgc.py (the same cases, from there)."""
    from bench_crmgc import _instances  # the script's own folder is on sys.path

    return _instances(count, seed=seed)


def _settings_of(store):
    from usnet_opt.gcn.presets import GCNSettings

    data = dict(store.manifest["settings"])
    data["box"] = tuple(data["box"])
    data["meta_lr_schedule"] = tuple(tuple(item) for item in data["meta_lr_schedule"])
    return GCNSettings(**data)


def _store_of_state(state, settings, directory: Path, n_range) -> Path:
    """A one-entry shared store holding ``state``, so the planner itself loads it (sha256 and all)."""
    from usnet_opt.gcn.store import MetaStore

    store = MetaStore.create(directory, settings=settings, seed=0, mode="shared")
    store.save(n_range[0], state, key="shared", n_range=list(n_range))
    return directory


def episodes_to_quality(curve, threshold) -> int | None:
    """First episode e whose best loss over episodes 0..e is <= threshold (None: never)."""
    best = np.minimum.accumulate(np.asarray(curve, dtype=float))
    hits = np.nonzero(best <= threshold)[0]
    return int(hits[0]) if len(hits) else None


def run_set(name: str, count: int, starts: dict, episodes: int) -> dict:
    from usnet_opt.gcn.online import train_online
    from usnet_opt.gcn.presets import gcn_settings
    from usnet_opt.methods.crmgc import CRMGC

    cases = instances(count, seed=SET_SEEDS[name])
    fair = gcn_settings("fair")
    rows: dict[str, list[dict]] = {label: [] for label in starts}
    for label, (state_of, store) in starts.items():
        options = {} if store is None else {"meta_store": store}
        planners = {50: CRMGC(preset="paper", **options), episodes: CRMGC(preset="fair", episodes=episodes, **options)}
        for i, case in enumerate(cases):
            x = case.positions
            curve = train_online(x, settings=fair, initial_state=state_of(len(x)), seed=i, episodes=episodes).losses
            row = {"n": len(x), "curve": [float(v) for v in curve]}
            for m, planner in planners.items():
                plan = planner.plan(x, seed=i)
                assert plan.info["initialisation"] == ("random" if store is None else "meta"), plan.info
                row[f"M{m}"] = {"J_s": float(plan.J_s_m), "gcn_connected": bool(plan.info["gcn_connected"]),
                                "fallback": bool(plan.info["fallback_used"]), "wall_s": float(plan.wall_time_s),
                                "gcn_loss": float(plan.info["gcn_loss"])}
            rows[label].append(row)
    thresholds = [QUALITY * min(r["curve"]) for r in rows["random"]]
    summary: dict = {"cases": len(cases), "thresholds": thresholds}
    for label, rs in rows.items():
        need = [episodes_to_quality(r["curve"], t) for r, t in zip(rs, thresholds)]
        reached = [e for e in need if e is not None]
        # "Never" counts as more than every finite value; the median over all cases is then
        # infinite (printed ">200", stored as None) when it falls on or next to a "never".
        median_all = float(np.median([np.inf if e is None else e for e in need])) if need else None
        s = {
            "episodes_to_quality": need,
            "median_episodes_to_quality_reached": statistics.median(reached) if reached else None,
            "median_episodes_to_quality_all": median_all if median_all is not None and np.isfinite(median_all) else None,
            "median_episodes_to_quality_all_is_never": bool(median_all is not None and not np.isfinite(median_all)),
            "never_reached": len(need) - len(reached),
            "mean_initial_loss": float(np.mean([r["curve"][0] for r in rs])),
            "initial_connected_share": float(np.mean([r["curve"][0] < fair.tau for r in rs])),
        }
        for m in (50, episodes):
            plans = [r[f"M{m}"] for r in rs]
            connected_js = [p["J_s"] for p in plans if p["gcn_connected"]]
            s[f"M{m}"] = {
                "mean_J_s_m": float(np.mean([p["J_s"] for p in plans])),
                "median_J_s_m": float(np.median([p["J_s"] for p in plans])),
                "gcn_connected_share": float(np.mean([p["gcn_connected"] for p in plans])),
                "fallback_share": float(np.mean([p["fallback"] for p in plans])),
                # The GCN's own result: faithful loss (tau per extra cluster) and J_s where connected.
                "mean_gcn_loss": float(np.mean([p["gcn_loss"] for p in plans])),
                "mean_J_s_gcn_connected_m": float(np.mean(connected_js)) if connected_js else None,
                "median_wall_s": statistics.median(p["wall_s"] for p in plans),
                "J_s_m": [p["J_s"] for p in plans],
                "gcn_connected": [p["gcn_connected"] for p in plans],
                "gcn_loss": [p["gcn_loss"] for p in plans],
                "fallback": [p["fallback"] for p in plans],
            }
        s["curves"] = [r["curve"] for r in rs]
        summary[label] = s
    return summary


def paired_timing(store_option: str, count: int, repeats: int, episodes: int) -> dict:
    """Plan wall time of CRMGC() against CRMGC(meta_store=...), interleaved case by case (same load)."""
    from usnet_opt.methods.crmgc import CRMGC

    cases = instances(30, seed=SET_SEEDS["bench"])[:: max(1, 30 // count)][:count]
    planners = {"random": CRMGC(episodes=episodes), "meta": CRMGC(episodes=episodes, meta_store=store_option)}
    for planner in planners.values():
        planner.plan(cases[0].positions, seed=0)  # first-call overheads, and the store's one load
    walls: dict[str, list[float]] = {label: [] for label in planners}
    for r in range(repeats):
        for i, case in enumerate(cases):
            order = list(planners) if (r + i) % 2 == 0 else list(planners)[::-1]
            for label in order:
                walls[label].append(planners[label].plan(case.positions, seed=i).wall_time_s)
    ratios = [m / x for m, x in zip(walls["meta"], walls["random"])]
    out = {"cases": len(cases), "repeats": repeats, "episodes": episodes,
           "median_wall_s": {k: statistics.median(v) for k, v in walls.items()},
           "median_ratio_meta_over_random": statistics.median(ratios), "walls": walls}
    print(f"\n[timing] M = {episodes}, {len(cases)} bench cases x {repeats} repeats, interleaved: median plan wall "
          f"random {out['median_wall_s']['random']:.3f} s, meta {out['median_wall_s']['meta']:.3f} s; "
          f"median per-plan ratio meta/random {out['median_ratio_meta_over_random']:.3f}")
    return out


def _fmt(value, spec: str = ".1f") -> str:
    return "-" if value is None else format(value, spec)


def print_tables(name: str, summary: dict, episodes: int, labels) -> None:
    print(f"\n[{name}] {summary['cases']} cases; early-stop quality = within 5% of the random-init best loss "
          f"after {episodes} episodes")
    print("  (c) initial output, (a) on-line episodes to the early-stop quality")
    print(f"    {'start':17s} {'mean M=0 loss':>13s} {'connected':>9s} | {'median (reached)':>16s} "
          f"{'median (all)':>12s} {'never':>5s}")
    for label in labels:
        s = summary[label]
        median_all = ">" + str(episodes) if s["median_episodes_to_quality_all_is_never"] else _fmt(
            s["median_episodes_to_quality_all"], "g")
        print(f"    {label:17s} {s['mean_initial_loss']:13.1f} {s['initial_connected_share']:9.2f} | "
              f"{_fmt(s['median_episodes_to_quality_reached'], 'g'):>16s} {median_all:>12s} {s['never_reached']:5d}")
    for m in (50, episodes):
        print(f"  (b) M = {m}: plan J_s (GCO fallback where the GCN output is disconnected), GCN's own result")
        print(f"    {'start':17s} {'mean J_s':>8s} {'median':>7s} {'GCN conn.':>9s} {'fallback':>8s} | "
              f"{'mean GCN loss':>13s} {'J_s where GCN conn.':>19s} | {'median wall':>11s}")
        for label in labels:
            r = summary[label][f"M{m}"]
            print(f"    {label:17s} {r['mean_J_s_m']:8.1f} {r['median_J_s_m']:7.1f} {r['gcn_connected_share']:9.2f} "
                  f"{r['fallback_share']:8.2f} | {r['mean_gcn_loss']:13.1f} {_fmt(r['mean_J_s_gcn_connected_m']):>19s} | "
                  f"{r['median_wall_s']:10.2f}s")
    # The quoted reference means are of the 30-case sets only.
    ref = REFERENCE_CODE_MEAN_J_S.get(name) if summary["cases"] == 30 else None
    if ref is not None and "meta" in summary:
        m50 = summary["meta"]["M50"]["mean_J_s_m"]
        print(f"  paper preset (M=50) + shipped meta: mean J_s {m50:.1f} m; reference-code preset {ref:.1f} m "
              f"(benchmarks/bench_crmgc.py, quoted): ratio {m50 / ref:.3f}, within 5%: {m50 <= 1.05 * ref}")
    if "meta" in summary and "random" in summary:
        a, b = summary["meta"][f"M{episodes}"], summary["random"][f"M{episodes}"]
        both = [(x, y) for x, y, cx, cy in zip(a["J_s_m"], b["J_s_m"], a["gcn_connected"], b["gcn_connected"]) if cx and cy]
        wins = sum(x < y for x, y in both)
        print(f"  M = {episodes}, meta against random on the {len(both)} cases where both GCN outputs are connected: "
              f"mean J_s {np.mean([x for x, _ in both]):.1f} against {np.mean([y for _, y in both]):.1f} m, "
              f"meta lower on {wins}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sets", nargs="+", default=["bench", "held-out"], choices=sorted(SET_SEEDS))
    parser.add_argument("--instances", type=int, default=30)
    parser.add_argument("--episodes", type=int, default=200, help="the long on-line budget (default 200, fair's M)")
    parser.add_argument("--store", default="shipped", help="meta store: 'shipped' or a directory")
    parser.add_argument("--starts", nargs="+", default=["random", "pretrained", "pretrained+guard", "meta"],
                        choices=["random", "pretrained", "pretrained+guard", "meta"])
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--timing-repeats", type=int, default=3,
                        help="repeats of the interleaved plan-time comparison on 10 bench cases (0: skip)")
    parser.add_argument("--json", default=None, help="also write the results here")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)

    from usnet_opt.gcn.meta import pretrain
    from usnet_opt.gcn.store import SHIPPED, MetaStore, shipped_store_path

    load_before = os.getloadavg()
    path = shipped_store_path() if args.store == SHIPPED else Path(args.store)
    store = MetaStore.open(path)
    settings = _settings_of(store)
    if "random" not in args.starts:
        args.starts = ["random", *args.starts]  # the quality threshold needs it
    if store.manifest["mode"] != "shared":
        raise SystemExit("bench_meta.py compares one shared initialisation; this store's mode is "
                         f"{store.manifest['mode']!r}")
    entry = store.manifest["entries"]["shared"]
    n_range = entry["n_range"]
    guard = store.manifest.get("training", {}).get("guard")
    u0 = int(entry["meta_episodes"])
    seed = int(store.manifest["seed"])
    results: dict = {"store": str(path), "command": store.manifest.get("command"), "n_range": n_range, "U0": u0,
                     "seed": seed, "guard": guard, "meta_update": settings.meta_update,
                     "sha256": entry["sha256"], "threads": torch.get_num_threads()}
    meta_state = store.load(n_range[0], settings=settings)
    # What loading costs a plan: once per planner (open the manifest, sha256, safetensors read).
    from usnet_opt.methods.crmgc import CRMGC

    loads = []
    for _ in range(5):
        t = time.perf_counter()
        CRMGC(meta_store=args.store if args.store == SHIPPED else str(path)).initial_state(100)
        loads.append(time.perf_counter() - t)
    results["store_load_s"] = statistics.median(loads)
    starts: dict = {}
    tmp = Path(tempfile.mkdtemp(prefix="bench_meta_"))
    for label in args.starts:
        if label == "random":
            starts[label] = (lambda n: None, None)
        elif label == "meta":
            starts[label] = (lambda n, s=meta_state: s, SHIPPED if args.store == SHIPPED else str(path))
        else:
            t = time.perf_counter()
            pre = pretrain(list(range(n_range[0], n_range[1] + 1)), settings=settings, seed=seed, episodes=u0,
                           guard=guard if label == "pretrained+guard" else None)
            results[f"{label}_training_s"] = time.perf_counter() - t
            results[f"{label}_accepted"] = int(sum(pre.accepted))
            directory = _store_of_state(pre.state, settings, tmp / label.replace("+", "_"), n_range)
            starts[label] = (lambda n, s=pre.state: s, str(directory))
    print(f"[bench_meta] store {path} ({store.manifest.get('command')}); shared n = {n_range[0]}..{n_range[1]}, "
          f"U0 = {u0}, seed {seed}, guard {guard}, {settings.meta_update}; torch threads {torch.get_num_threads()}")
    print(f"[bench_meta] loading the store into a planner (manifest, sha256, safetensors): median "
          f"{results['store_load_s'] * 1e3:.1f} ms, once per planner (a shared store is read once)")
    for label in args.starts:
        if f"{label}_training_s" in results:
            print(f"[bench_meta] {label}: trained in {results[label + '_training_s']:.1f} s on the same topologies "
                  f"({results[label + '_accepted']} of {u0} episodes applied)")
    for name in args.sets:
        t = time.perf_counter()
        summary = run_set(name, args.instances, starts, args.episodes)
        summary["time_s"] = time.perf_counter() - t
        results[name] = summary
        print_tables(name, summary, args.episodes, args.starts)
    if args.timing_repeats > 0 and "meta" in starts:
        results["timing"] = paired_timing(starts["meta"][1], 10, args.timing_repeats, args.episodes)
    load_after = os.getloadavg()
    results["load_average"] = {"before": list(load_before), "after": list(load_after)}
    print(f"\n[bench_meta] machine load average (1, 5, 15 min) before: {', '.join(f'{v:.2f}' for v in load_before)}; "
          f"after: {', '.join(f'{v:.2f}' for v in load_after)}; {os.cpu_count()} CPUs")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1, default=str))


if __name__ == "__main__":
    main()
