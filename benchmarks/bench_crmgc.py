"""Benchmarks of CR-MGC (issues 3 and 16). Prints medians; quote the printed output, do not time tests.

Sections (``--section``, repeatable; default: presets):

default     ``CRMGC()`` as a user gets it: mean J_s on the 30 seeded cases and the time per plan at
            n = 190, 110, 50 and 10, for whatever checkout ``usnet_opt`` is imported from (run it
            again with ``PYTHONPATH=OTHER_CHECKOUT`` for the before/after pair).
presets     every GCN preset (fair, the default, from the shipped meta initialisation and from a
            random start; paper without and with it; reference-code) on the same seeded cases:
            mean J_s on 30 one-off UEDs (10..190 destroyed) against the reference-code preset, the
            share of degenerate plans, and the median and worst time per plan at n = 190, 110 and 50.
profile     where one on-line episode's time goes (VRG once; forward, loss and cluster count,
            backward, optimiser step per episode, CPU time) at n = 190, 110, 50 and 10: the autograd
            loop beside the fused trainer (float32, and the preset's precision where it differs).
threads     one plan alone, then two plans at once in two processes: the slowdown, under the
            default thread policy and with two torch threads forced.

online      on-line CR-MGC at n = 200 remaining UAVs, width 500, M = 50: wall time, time per episode
            and its split (graph work versus network), median of ``--repeats`` runs.
widths      speed/quality of widths 32..500 (the fair preset otherwise) on seeded one-off UEDs.
meta-time   meta-training one n = 200 at width 500, U0 = 400; per-episode time at several n and
            the estimated time of the full n = 2..200 run.
oneoff      30 seeded one-off UEDs of a 200-UAV swarm (10..190 destroyed): mean J_s of crmgc with
            and without meta parameters, gco and cen; share of connected GCN outputs.
surrogate   the loss options (faithful, mst, algebraic) x outputs (box, displacement): J_s and
            the share of connected GCN outputs (fallback off).
options     non-default options (sparser VRG, displacement output, mst surrogate) with the fallback on.
sharing     per-n versus shared versus bucketed meta initialisation: on-line loss curves, J_s,
            storage size.
authors     side by side with the authors' published CR-MGC (``--authors-code PATH``, a checkout of
            their repository, run in a subprocess and never imported here): per seeded case at
            n = 190, 110, 50 and 10 remaining UAVs, both times (wall and CPU), episodes, J_s and
            connectivity, and the speed-up per n.

Example::

    .venv/bin/python benchmarks/bench_crmgc.py --section presets --section threads --json results.json
    git --git-dir /work/.mirror/OWNER+REPO/repo archive HEAD -- Main_algorithm_GCN Utils.py Configurations.py \
        | tar -x -C /tmp/authors
    .venv/bin/python benchmarks/bench_crmgc.py --section authors --authors-code /tmp/authors --timing-cases 3
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch


def _instances(count: int = 30, seed: int = 0):
    """30 seeded one-off UEDs of a 200-UAV swarm, destroyed counts spread over 10..190."""
    from usnet_opt.hyperparameters import one_off_instances

    counts = np.linspace(10, 190, count).round().astype(int).tolist()
    out = []
    for i, k in enumerate(counts):
        out.extend(one_off_instances([k], 1, seed=seed + 7 * i))
    return out


def section_online(args) -> dict:
    from usnet_opt.gcn.meta import random_disconnected_topology
    from usnet_opt.gcn.presets import gcn_settings
    from usnet_opt.methods.crmgc import CRMGC

    rng = np.random.default_rng(0)
    positions = random_disconnected_topology(200, rng)
    planner = CRMGC(width=500, episodes=50)
    planner.plan(positions, seed=0)  # warm-up (allocations, first-call overhead)
    walls, graph, network, per_episode, cpu = [], [], [], [], []
    for r in range(args.repeats):
        x = random_disconnected_topology(200, rng)
        c0 = time.process_time()
        plan = planner.plan(x, seed=r)
        cpu.append(time.process_time() - c0)
        walls.append(plan.wall_time_s)
        graph.append(plan.info["graph_time_s"])
        network.append(plan.info["network_time_s"])
        per_episode.append(plan.wall_time_s / 50)
    out = {
        "n": 200, "width": 500, "episodes": 50, "repeats": args.repeats, "threads": torch.get_num_threads(),
        "median_wall_s": statistics.median(walls), "median_per_episode_s": statistics.median(per_episode),
        "median_graph_s": statistics.median(graph), "median_network_s": statistics.median(network),
        "walls": walls, "median_cpu_s": statistics.median(cpu),
    }
    print(f"[online] n=200 width=500 M=50: median {out['median_wall_s']:.3f} s per plan "
          f"({out['median_per_episode_s'] * 1e3:.1f} ms/episode; graph {out['median_graph_s']:.3f} s, "
          f"network {out['median_network_s']:.3f} s) over {args.repeats} runs, {out['threads']} threads; "
          f"median CPU time {out['median_cpu_s']:.3f} s")
    return out


def section_widths(args) -> dict:
    from usnet_opt.methods.crmgc import CRMGC

    instances = _instances(args.instances)
    rows = {}
    for width in args.widths:
        planner = CRMGC(width=width, fallback=None)
        planner.plan(instances[0].positions, seed=0)
        times, js, conn, cpu = [], [], [], []
        for i, inst in enumerate(instances):
            c0 = time.process_time()
            plan = planner.plan(inst.positions, seed=i)
            cpu.append(time.process_time() - c0)
            times.append(plan.wall_time_s)
            js.append(plan.info["gcn_max_displacement_m"])
            conn.append(plan.info["gcn_connected"])
        rows[width] = {"median_wall_s": statistics.median(times), "median_cpu_s": statistics.median(cpu), "mean_J_s_m": float(np.mean(js)),
                       "median_J_s_m": float(np.median(js)), "connected_share": float(np.mean(conn))}
        print(f"[widths] width {width:4d}: median wall {rows[width]['median_wall_s']:.3f} s, "
              f"median CPU {rows[width]['median_cpu_s']:.3f} s, mean J_s "
              f"{rows[width]['mean_J_s_m']:.1f} m, median J_s {rows[width]['median_J_s_m']:.1f} m, "
              f"connected {rows[width]['connected_share']:.2f} ({len(instances)} instances, random init)")
    return rows


def section_meta_time(args) -> dict:
    from usnet_opt.gcn.meta import meta_train
    from usnet_opt.gcn.presets import gcn_settings

    out = {}
    for width in args.meta_widths:
        settings = gcn_settings(width=width)
        t = time.perf_counter()
        result = meta_train(200, settings=settings, seed=0, episodes=args.u0)
        full = time.perf_counter() - t
        per_n = {}
        for n in (2, 50, 100, 150, 200):
            t = time.perf_counter()
            meta_train(n, settings=settings, seed=0, episodes=20)
            per_n[n] = (time.perf_counter() - t) / 20
        ns = np.array(sorted(per_n))
        coeff = np.polyfit(ns, [per_n[n] for n in ns], 2)
        estimate = float(sum(np.polyval(coeff, n) for n in range(2, 201)) * args.u0)
        out[width] = {"n200_U0_s": full, "U0": args.u0, "per_episode_s": per_n, "estimated_full_run_s": estimate}
        print(f"[meta-time] width {width}: n=200, U0={args.u0}: {full:.1f} s; per episode "
              + ", ".join(f"n={n}: {v * 1e3:.0f} ms" for n, v in per_n.items())
              + f"; estimated n=2..200: {estimate / 60:.0f} min")
    return out


def _cen_displacement(positions, link_model):
    """CEN flown by the lead's simulator (horizon 450 steps, as in the paper)."""
    from usnet_opt.methods.cen import CEN
    from usnet_opt.sim.planning import plan_with

    plan = plan_with(CEN(), positions, link_model=link_model, seed=0)
    return plan.J_s_m, plan.connected


def _cen_uncapped(positions, link_model, *, speed=1.0, max_steps=5000):
    """CEN without a horizon: every UAV steps 1 m towards the current centroid until connected."""
    from usnet_opt.graph import is_connected
    from usnet_opt.methods.base import unit_directions

    x = positions.copy()
    for step in range(max_steps + 1):
        if is_connected(x, link_model):
            return float(np.linalg.norm(x - positions, axis=1).max()), step
        offset = x.mean(axis=0) - x
        dist = np.linalg.norm(offset, axis=1, keepdims=True)
        x = x + np.where(dist > speed, unit_directions(offset) * speed, offset)
    return float(np.linalg.norm(x - positions, axis=1).max()), None


def section_oneoff(args) -> dict:
    from usnet_opt.gcn.meta import meta_train
    from usnet_opt.gcn.store import MetaStore
    from usnet_opt.links import DEFAULT_LINK_MODEL
    from usnet_opt.methods.crmgc import CRMGC
    from usnet_opt.methods.gco import GCOPlanner

    instances = _instances(30)
    width = args.oneoff_width
    base = CRMGC(width=width, episodes=50)
    directory = Path(tempfile.mkdtemp(prefix="meta_"))
    store = MetaStore.create(directory, settings=base.settings, seed=0)
    t = time.perf_counter()
    for n in sorted({len(i.positions) for i in instances}):
        store.save(n, meta_train(n, settings=base.settings, seed=0, episodes=args.u0).state)
    meta_time = time.perf_counter() - t
    planners = {
        "crmgc-random": CRMGC(width=width, episodes=50),
        "crmgc-meta": CRMGC(width=width, episodes=50, meta_store=directory),
        "gco": GCOPlanner(),
        # The authors' loop (up to 1000 episodes, early stop, eta 0.75, epsilon 0.99) at this width.
        "crmgc-reference": CRMGC(preset="reference-code", width=width),
    }
    res = {name: {"J_s": [], "connected": [], "gcn_connected": [], "fallback": [], "wall": []} for name in planners}
    res["cen"] = {"J_s": [], "connected": []}
    res["cen-uncapped"] = {"J_s": [], "connected": []}
    for i, inst in enumerate(instances):
        for name, planner in planners.items():
            plan = planner.plan(inst.positions, seed=i)
            r = res[name]
            r["J_s"].append(plan.J_s_m)
            r["connected"].append(plan.connected)
            r["wall"].append(plan.wall_time_s)
            if name.startswith("crmgc"):
                r["gcn_connected"].append(plan.info["gcn_connected"])
                r["fallback"].append(plan.info["fallback_used"])
                r.setdefault("gcn_J_s", []).append(plan.info["gcn_max_displacement_m"])
        d, c = _cen_displacement(inst.positions, DEFAULT_LINK_MODEL)
        res["cen"]["J_s"].append(d)
        res["cen"]["connected"].append(c)
        d, steps = _cen_uncapped(inst.positions, DEFAULT_LINK_MODEL)
        res["cen-uncapped"]["J_s"].append(d)
        res["cen-uncapped"]["connected"].append(steps is not None)
    summary = {"width": width, "U0": args.u0, "meta_training_s": meta_time, "store_bytes": store.size_bytes}
    for name, r in res.items():
        s = {"mean_J_s_m": float(np.mean(r["J_s"])), "connected_share": float(np.mean(r["connected"])),
             "J_s_m": [float(v) for v in r["J_s"]]}
        if "gcn_connected" in r and r["gcn_connected"]:
            s["gcn_connected_share"] = float(np.mean(r["gcn_connected"]))
            s["fallback_share"] = float(np.mean(r["fallback"]))
            s["mean_gcn_J_s_m"] = float(np.mean(r["gcn_J_s"]))
            s["median_wall_s"] = statistics.median(r["wall"])
        summary[name] = s
        print(f"[oneoff] {name:13s} mean J_s {s['mean_J_s_m']:7.1f} m, connected {s['connected_share']:.2f}"
              + (f", GCN output connected {s['gcn_connected_share']:.2f}, fallback {s['fallback_share']:.2f}, "
                 f"mean GCN J_s {s['mean_gcn_J_s_m']:.1f} m, median wall {s['median_wall_s']:.2f} s"
                 if "gcn_connected_share" in s else ""))
    summary["destroyed"] = [i.destroyed for i in instances]
    print(f"[oneoff] width {width}, U0 {args.u0}: meta-training of {len({len(i.positions) for i in instances})} n took "
          f"{meta_time:.0f} s, store {store.size_bytes / 1e6:.1f} MB")
    return summary


def section_surrogate(args) -> dict:
    from usnet_opt.methods.crmgc import CRMGC

    instances = _instances(args.instances)
    out = {}
    combos = [("box", None), ("box", "mst"), ("displacement", None), ("displacement", "mst"), ("displacement", "algebraic")]
    for eta in args.surrogate_etas:
        for output, surrogate in combos:
            for lr in args.surrogate_lrs:
                planner = CRMGC(width=args.oneoff_width, episodes=50, fallback=None, output=output,
                                surrogate=surrogate, learning_rate=lr, eta=eta)
                js, conn, walls, spread = [], [], [], []
                for i, inst in enumerate(instances):
                    plan = planner.plan(inst.positions, seed=i)
                    js.append(plan.info["gcn_max_displacement_m"])
                    conn.append(plan.info["gcn_connected"])
                    walls.append(plan.wall_time_s)
                    spread.append(float(np.ptp(plan.targets, axis=0).max()))
                key = f"eta={eta:g}/{output}/{surrogate or 'faithful'}/lr={lr:g}"
                conn_js = [j for j, c in zip(js, conn) if c]
                out[key] = {"mean_J_s_m": float(np.mean(js)), "connected_share": float(np.mean(conn)),
                            "mean_J_s_connected_m": float(np.mean(conn_js)) if conn_js else None,
                            "median_wall_s": statistics.median(walls), "median_target_spread_m": float(np.median(spread)),
                            "J_s_m": js, "connected": conn}
                s = out[key]
                shown = "n/a" if s["mean_J_s_connected_m"] is None else f"{s['mean_J_s_connected_m']:.1f} m"
                print(f"[surrogate] {key:40s} mean J_s {s['mean_J_s_m']:7.1f} m, connected {s['connected_share']:.2f}, "
                      f"mean J_s of connected {shown}, median spread of targets {s['median_target_spread_m']:.1f} m, "
                      f"median wall {s['median_wall_s']:.2f} s")
    return out


def section_sharing(args) -> dict:
    from usnet_opt.gcn.meta import meta_train, online_curves, pretrain
    from usnet_opt.gcn.presets import gcn_settings
    from usnet_opt.gcn.store import MetaStore

    settings = gcn_settings(width=args.oneoff_width)
    instances = _instances(args.instances)
    ns = sorted({len(i.positions) for i in instances})
    t = time.perf_counter()
    per_n = {n: meta_train(n, settings=settings, seed=0, episodes=args.u0).state for n in ns}
    per_n_time = time.perf_counter() - t
    t = time.perf_counter()
    shared = meta_train(list(range(2, 201)), settings=settings, seed=0, episodes=args.u0 * 2).state
    shared_time = time.perf_counter() - t
    buckets = [(2, 50), (51, 100), (101, 150), (151, 200)]
    t = time.perf_counter()
    bucket_states = {b: meta_train(list(range(b[0], b[1] + 1)), settings=settings, seed=0, episodes=args.u0).state
                     for b in buckets}
    bucket_time = time.perf_counter() - t
    pre = {n: pretrain(n, settings=settings, seed=0, episodes=args.u0).state for n in ns}
    one = sum(t.numel() * t.element_size() for t in shared.values())
    curves = {"per-n": [], "shared": [], "buckets": [], "pretrained": [], "random": []}
    for i, inst in enumerate(instances):
        n = len(inst.positions)
        bucket = next(b for b in buckets if b[0] <= n <= b[1])
        c = online_curves(inst.positions, meta_state=per_n[n], pretrained_state=pre[n], settings=settings, seed=i)
        curves["per-n"].append(c["meta"])
        curves["pretrained"].append(c["pretrained"])
        curves["random"].append(c["random"])
        curves["shared"].append(online_curves(inst.positions, meta_state=shared, pretrained_state=None,
                                              settings=settings, seed=i)["meta"])
        curves["buckets"].append(online_curves(inst.positions, meta_state=bucket_states[bucket], pretrained_state=None,
                                               settings=settings, seed=i)["meta"])
    out = {"width": settings.width, "U0": args.u0, "bytes_per_network": one,
           "storage_bytes": {"per-n (n=2..200)": one * 199, "shared": one, "buckets": one * len(buckets)},
           "training_s": {"per-n (only the instances' n)": per_n_time, "shared": shared_time, "buckets": bucket_time}}
    for name, rows in curves.items():
        arr = np.array(rows)
        best = np.minimum.accumulate(arr, axis=1)
        out[name] = {"mean_loss_by_episode": arr.mean(axis=0).tolist(), "mean_best_final": float(best[:, -1].mean()),
                     "mean_initial": float(arr[:, 0].mean()),
                     "connected_share": float(np.mean(best[:, -1] < settings.tau))}
        print(f"[sharing] {name:11s} initial loss {out[name]['mean_initial']:8.1f}, best after M=50 "
              f"{out[name]['mean_best_final']:8.1f}, share of instances whose best loss is below tau "
              f"{out[name]['connected_share']:.2f}")
    print(f"[sharing] storage at width {settings.width}: per network {one / 1e6:.2f} MB; per-n 199 networks "
          f"{one * 199 / 1e6:.0f} MB, shared {one / 1e6:.2f} MB, 4 buckets {one * 4 / 1e6:.2f} MB")
    return out


def section_options(args) -> dict:
    """Non-default CR-MGC options with the GCO fallback on, on the 30 one-off UEDs (plan level)."""
    from usnet_opt.methods.crmgc import CRMGC

    instances = _instances(args.instances)
    configs = {
        "paper default": {},
        "eta=0.75 displacement+mst lr=1e-3": dict(eta=0.75, output="displacement", surrogate="mst", learning_rate=1e-3),
        "eta=1 displacement+mst lr=1e-3": dict(eta=1.0, output="displacement", surrogate="mst", learning_rate=1e-3),
    }
    out = {}
    for label, options in configs.items():
        planner = CRMGC(width=args.oneoff_width, episodes=50, **options)
        js, conn, fb, walls = [], [], [], []
        for i, inst in enumerate(instances):
            plan = planner.plan(inst.positions, seed=i)
            js.append(plan.J_s_m)
            conn.append(plan.connected)
            fb.append(plan.info["fallback_used"])
            walls.append(plan.wall_time_s)
        out[label] = {"mean_J_s_m": float(np.mean(js)), "connected_share": float(np.mean(conn)),
                      "fallback_share": float(np.mean(fb)), "median_wall_s": statistics.median(walls)}
        r = out[label]
        print(f"[options] {label:36s} mean J_s {r['mean_J_s_m']:6.1f} m, plan connected {r['connected_share']:.2f}, "
              f"fallback used {r['fallback_share']:.2f}, median wall {r['median_wall_s']:.2f} s")
    return out



# Presets compared by ``--section presets``: label -> CRMGC options. The reference is first.
PRESETS = {
    "reference-code": {"preset": "reference-code"},
    "fair (default)": {},
    "fair, random start": {"meta_store": None},
    "paper": {"preset": "paper", "meta_store": None},
    "paper + shipped meta": {"preset": "paper", "meta_store": "shipped"},
}


#: Remaining UAVs of the timed cases (of 200-UAV swarms).
TIMING_NS = (190, 110, 50)


def _timing_cases(count: int, ns: tuple[int, ...] = TIMING_NS) -> dict[int, list]:
    """``count`` seeded one-off UEDs of 200-UAV swarms per n remaining UAVs (200 - n destroyed)."""
    from usnet_opt.hyperparameters import one_off_instances

    return {n: one_off_instances([200 - n], count, seed=500) for n in ns}


def _degenerate(plan) -> bool:
    """All targets within 10 m of their centroid: the collapse of the printed eta reading."""
    centre = plan.targets.mean(axis=0)
    return bool(np.linalg.norm(plan.targets - centre, axis=1).max() < 10.0)


def section_default(args) -> dict:
    """CR-MGC as a user gets it (``CRMGC()``): mean J_s on the 30 seeded cases and time per plan.

    Runs against whatever ``usnet_opt`` is imported, so the same command under another checkout
    (``PYTHONPATH=/path/to/checkout``) gives that code's row, on the same cases.
    """
    import usnet_opt
    from usnet_opt.methods.crmgc import CRMGC

    planner = CRMGC()
    instances = _instances(args.instances, seed=args.case_seed)
    timing = _timing_cases(args.timing_cases, AUTHORS_NS)
    planner.plan(instances[0].positions, seed=0)  # warm-up: first-call allocations, store loading
    js, connected, degenerate, fallback, episodes, cpu_all = [], [], [], [], [], 0.0
    for i, instance in enumerate(instances):
        tick = time.process_time()
        plan = planner.plan(instance.positions, seed=i)
        cpu_all += time.process_time() - tick
        js.append(float(plan.J_s_m))
        connected.append(bool(plan.connected))
        degenerate.append(_degenerate(plan))
        fallback.append(bool(plan.info.get("fallback_used")))
        episodes.append(int(plan.info.get("episodes") or 0))
    times = {}
    for n, cases in timing.items():
        walls, cpus = [], []
        for r, instance in enumerate(cases):
            wall, cpu, _ = _toolkit_times(planner, instance.positions, r, args.repeats)
            walls.append(wall)
            cpus.append(cpu)
        times[n] = {"median_wall_s": statistics.median(walls), "worst_wall_s": max(walls),
                    "median_cpu_s": statistics.median(cpus), "per_case_wall_s": walls, "per_case_cpu_s": cpus}
    out = {"code": str(Path(usnet_opt.__file__).parent.parent), "mean_J_s_m": float(np.mean(js)), "J_s_m": js,
           "connected": int(sum(connected)), "degenerate": int(sum(degenerate)), "fallback": int(sum(fallback)),
           "mean_episodes": float(np.mean(episodes)), "cpu_s_30_cases": cpu_all, "time_per_plan": times}
    print(f"[default] CRMGC() from {out['code']}: mean J_s {out['mean_J_s_m']:.1f} m on {len(instances)} seeded cases "
          f"({out['connected']} connected, {out['degenerate']} degenerate, {out['fallback']} GCO fallbacks), "
          f"mean episodes {out['mean_episodes']:.1f}, CPU {cpu_all:.2f} s for the {len(instances)} plans")
    for n, row in times.items():
        print(f"[default]   n = {n:3d}: median {row['median_wall_s']:.3f} s per plan (worst {row['worst_wall_s']:.3f} s), "
              f"median CPU {row['median_cpu_s']:.3f} s ({args.timing_cases} cases x {args.repeats} plans)")
    return out


def section_presets(args) -> dict:
    from usnet_opt.methods.crmgc import CRMGC

    presets = PRESETS
    instances = _instances(args.instances)
    timing = _timing_cases(args.timing_cases)
    out: dict = {"instances": len(instances), "timing_cases_per_n": args.timing_cases, "repeats": args.repeats}
    for label, options in presets.items():
        planner = CRMGC(**options)
        planner.plan(instances[0].positions, seed=0)  # warm-up: first-call allocations, store loading
        js, degenerate, fallback, connected = [], [], [], []
        for i, inst in enumerate(instances):
            plan = planner.plan(inst.positions, seed=i)
            js.append(plan.J_s_m)
            degenerate.append(_degenerate(plan))
            fallback.append(bool(plan.info.get("fallback_used")))
            connected.append(plan.connected)
        times: dict[int, dict] = {}
        for n, cases in timing.items():
            per_case = []
            for r, inst in enumerate(cases):
                runs = [planner.plan(inst.positions, seed=r).wall_time_s for _ in range(args.repeats)]
                per_case.append(statistics.median(runs))
            times[n] = {"median_s": statistics.median(per_case), "worst_s": max(per_case), "per_case_s": per_case}
        out[label] = {"options": options, "mean_J_s_m": float(np.mean(js)), "J_s_m": [float(v) for v in js],
                      "degenerate": int(sum(degenerate)), "fallback": int(sum(fallback)),
                      "connected": int(sum(connected)), "time_per_plan": times}
    reference = out["reference-code"]["mean_J_s_m"]
    print(f"[presets] {len(instances)} seeded one-off UEDs (10..190 destroyed) for J_s; {args.timing_cases} cases x "
          f"{args.repeats} repeats (median per case) at each n for time; torch threads: CR-MGC's policy")
    print(f"[presets] {'preset':22s} {'mean J_s':>9s} {'vs ref':>7s} {'degen.':>6s} {'fallb.':>6s} "
          + " ".join(f"{'n=' + str(n) + ' med/worst':>18s}" for n in timing))
    for label in presets:
        r = out[label]
        cells = " ".join(f"{r['time_per_plan'][n]['median_s']:8.2f} /{r['time_per_plan'][n]['worst_s']:6.2f} s" for n in timing)
        print(f"[presets] {label:22s} {r['mean_J_s_m']:7.1f} m {r['mean_J_s_m'] / reference - 1:+7.1%} "
              f"{r['degenerate']:6d} {r['fallback']:6d} {cells}")
    return out


#: Remaining UAVs profiled by ``--section profile`` (issue 30's sizes).
PROFILE_NS = (190, 110, 50, 10)


def _profile_autograd(settings, matrix, x, episodes: int) -> dict[str, float]:
    """Median CPU seconds per part of an episode of the autograd loop (the toolkit before issue 30)."""
    from usnet_opt.gcn.loss import restoration_loss
    from usnet_opt.gcn.model import build_model
    from usnet_opt.gcn.online import make_optimizer

    model = build_model(settings, seed=0)
    optimizer = make_optimizer(model.parameters(), settings, settings.learning_rate)
    parts: dict[str, list[float]] = {"forward": [], "loss, cluster count": [], "backward": [], "optimiser step": []}
    for _ in range(episodes):
        t0 = time.process_time()
        out = model(x, matrix)
        t1 = time.process_time()
        terms = restoration_loss(out, x, tau=settings.tau)
        t2 = time.process_time()
        optimizer.zero_grad(set_to_none=True)
        terms.total.backward()
        t3 = time.process_time()
        optimizer.step()
        t4 = time.process_time()
        for key, value in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
            parts[key].append(value)
    return {key: statistics.median(v) for key, v in parts.items()}


def _profile_fused(settings, matrix, x, episodes: int, precision: str) -> dict[str, float]:
    """Median CPU seconds per part of an episode of the fused trainer (the cluster count is timed
    on every episode here; on-line planning counts only the iterates that may be kept)."""
    from usnet_opt.gcn.fused import FusedTrainer
    from usnet_opt.gcn.loss import count_clusters, max_displacement_gradient
    from usnet_opt.gcn.model import build_model

    trainer = FusedTrainer(build_model(settings, seed=0), matrix, x, learning_rate=settings.learning_rate,
                           precision=precision)
    parts: dict[str, list[float]] = {"forward": [], "loss, cluster count": [], "backward": [], "optimiser step": []}
    for _ in range(episodes):
        t0 = time.process_time()
        targets = trainer.forward()
        t1 = time.process_time()
        _, grad = max_displacement_gradient(targets, x)
        count_clusters(targets.double().numpy())
        t2 = time.process_time()
        (last,) = torch.autograd.grad(trainer._targets, trainer._last, grad)
        trainer._last = None
        with torch.no_grad():
            trainer._backward(last)
        t3 = time.process_time()
        trainer._update()
        t4 = time.process_time()
        for key, value in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
            parts[key].append(value)
    return {key: statistics.median(v) for key, v in parts.items()}


def section_profile(args) -> dict:
    """Where an episode's time goes at n = 190, 110, 50, 10: the autograd loop against the fused trainer."""
    from usnet_opt.gcn.fused import resolve_precision
    from usnet_opt.gcn.online import prepare_propagation
    from usnet_opt.gcn.presets import gcn_settings

    settings = gcn_settings(args.profile_preset)
    torch.set_num_threads(1)
    out: dict = {"preset": settings.name, "episodes": args.profile_episodes, "per_n": {}}
    for n, (instance, *_) in _timing_cases(1, PROFILE_NS).items():
        positions = instance.positions
        x = torch.from_numpy(positions).float()
        tick = time.process_time()
        matrix, _ = prepare_propagation(positions, eta=settings.eta, epsilon=settings.epsilon,
                                        eta_reading=settings.eta_reading)
        vrg_s = time.process_time() - tick
        precision = resolve_precision(settings.precision, n)
        engines = {"autograd": _profile_autograd(settings, matrix, x, args.profile_episodes),
                   "fused float32": _profile_fused(settings, matrix, x, args.profile_episodes, "float32")}
        if precision != "float32":
            engines[f"fused {precision}"] = _profile_fused(settings, matrix, x, args.profile_episodes, precision)
        out["per_n"][n] = {"vrg_s": vrg_s, "engines": engines}
        print(f"[profile] n = {n}, preset {settings.name}, width {settings.width}, 1 thread: VRG and propagation matrix "
              f"once {vrg_s * 1e3:.1f} ms CPU; per episode, median CPU ms of {args.profile_episodes}:")
        for engine, parts in engines.items():
            total = sum(parts.values())
            cells = ", ".join(f"{key} {value * 1e3:.3f} ({value / total:.0%})" for key, value in parts.items())
            print(f"[profile]   {engine:15s} {total * 1e3:6.3f} ms: {cells}")
    return out


def _plan_worker(options, positions, threads, seed, queue):  # runs in a spawned process
    import torch as _torch

    from usnet_opt.methods.crmgc import CRMGC

    if threads is not None:
        _torch.set_num_threads(threads)
    planner = CRMGC(**options)
    planner.plan(positions, seed=seed)  # warm-up, as in the single run
    queue.put(planner.plan(positions, seed=seed).wall_time_s)


def _timed_in_processes(options, positions, threads, copies: int) -> list[float]:
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    processes = [context.Process(target=_plan_worker, args=(options, positions, threads, 0, queue)) for _ in range(copies)]
    for process in processes:
        process.start()
    times = [queue.get() for _ in processes]
    for process in processes:
        process.join()
    return times


def section_threads(args) -> dict:
    positions = _timing_cases(1)[190][0].positions
    out = {}
    policies = {"policy (threads='auto')": ({}, 2), "2 torch threads forced": ({"threads": 2}, 2)}
    for label, (options, process_threads) in policies.items():
        alone, pair = [], []
        for _ in range(args.repeats):
            alone.extend(_timed_in_processes(options, positions, process_threads, 1))
            pair.extend(_timed_in_processes(options, positions, process_threads, 2))
        a, p = statistics.median(alone), statistics.median(pair)
        out[label] = {"alone_s": alone, "two_at_once_s": pair, "slowdown": p / a}
        print(f"[threads] fair preset, n = 190, {label:24s}: alone {a:.2f} s, two processes at once {p:.2f} s "
              f"each (median of {len(pair)}): slowdown {p / a:.2f}x")
    return out


#: Remaining UAVs of the side-by-side cases (``--section authors``).
AUTHORS_NS = (190, 110, 50, 10)
#: The authors' on-line CR-MGC inside their checkout.
AUTHORS_MODULE = Path("Main_algorithm_GCN") / "CR_MGC.py"


def _authors_child(path: str, threads: int) -> None:
    """Runs in a subprocess: the authors' CR-MGC (random start, as published) on cases read as
    JSON lines on stdin, one JSON line of results per case on stdout.

    Their ``Configurations.py`` reads the initial swarm from a spreadsheet that the repository
    does not publish, at import time; the on-line CR-MGC never uses it, so ``pandas.read_excel``
    is handed a frame of zeros for it. Nothing else of theirs is touched, and their printing goes
    to a buffer (counted: one "episode" line per training step).
    """
    import contextlib
    import io
    import os
    import sys

    import pandas

    os.chdir(path)
    sys.path.insert(0, path)
    torch.set_num_threads(threads)
    pandas.read_excel = lambda *args, **kwargs: pandas.DataFrame(np.zeros((200, 4)))
    with contextlib.redirect_stdout(io.StringIO()):
        from Main_algorithm_GCN.CR_MGC import CR_MGC
    reply = sys.stdout
    for line in sys.stdin:
        case = json.loads(line)
        positions = np.asarray(case["positions"], dtype=float)
        torch.manual_seed(int(case["seed"]))
        planner = CR_MGC(use_meta=False)
        printed = io.StringIO()
        wall, cpu = time.perf_counter(), time.process_time()
        with contextlib.redirect_stdout(printed):
            _, _, targets = planner.cr_gcm(positions, list(range(len(positions))))
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        reply.write(json.dumps({"wall_s": wall, "cpu_s": cpu, "targets": np.asarray(targets, dtype=float).tolist(),
                                "episodes": printed.getvalue().count("episode ")}) + "\n")
        reply.flush()


def _toolkit_times(planner, positions, seed: int, repeats: int):
    """(median wall, median CPU, last plan) of ``repeats`` plans of one case."""
    walls, cpus, plan = [], [], None
    for _ in range(repeats):
        cpu = time.process_time()
        plan = planner.plan(positions, seed=seed)
        cpus.append(time.process_time() - cpu)
        walls.append(plan.wall_time_s)
    return statistics.median(walls), statistics.median(cpus), plan


def section_authors(args) -> dict:
    """CR-MGC (default options) beside the authors' published CR-MGC, case by case, interleaved."""
    import subprocess
    import sys

    from usnet_opt.graph import is_connected
    from usnet_opt.methods.crmgc import CRMGC

    if args.authors_code is None:
        raise SystemExit("--section authors needs --authors-code PATH (a checkout of the authors' repository).")
    root = Path(args.authors_code).resolve()
    if not (root / AUTHORS_MODULE).is_file():
        raise SystemExit(f"--authors-code must be a checkout holding {AUTHORS_MODULE}. Got {root} instead.")
    child = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "--authors-child", str(root),
                              "--authors-threads", str(args.authors_threads)],
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    planner = CRMGC()
    cases = _timing_cases(args.timing_cases, AUTHORS_NS)
    planner.plan(cases[AUTHORS_NS[-1]][0].positions, seed=0)  # warm-up
    rows = []
    print(f"[authors] {args.timing_cases} seeded one-off UEDs of 200-UAV swarms per n; toolkit: CRMGC() (default), "
          f"median of {args.repeats} plans per case, its thread policy; authors: {root}, random start, "
          f"{args.authors_threads} torch thread(s)")
    print(f"[authors] {'n':>4s} {'case':>4s} {'authors s':>10s} {'(cpu)':>7s} {'ep':>5s} {'J_s m':>7s} {'conn':>5s} | "
          f"{'toolkit s':>10s} {'(cpu)':>7s} {'ep':>5s} {'J_s m':>7s} {'conn':>5s} | {'speed-up':>8s} {'(cpu)':>7s}")
    try:
        for n, instances in cases.items():
            for r, instance in enumerate(instances):
                wall, cpu, plan = _toolkit_times(planner, instance.positions, r, args.repeats)
                child.stdin.write(json.dumps({"positions": instance.positions.tolist(), "seed": r}) + "\n")
                child.stdin.flush()
                theirs = json.loads(child.stdout.readline())
                targets = np.asarray(theirs["targets"])
                row = {"n": n, "case": r, "authors_wall_s": theirs["wall_s"], "authors_cpu_s": theirs["cpu_s"],
                       "authors_episodes": theirs["episodes"],
                       "authors_J_s_m": float(np.linalg.norm(targets - instance.positions, axis=1).max()),
                       "authors_connected": bool(is_connected(targets)),
                       "toolkit_wall_s": wall, "toolkit_cpu_s": cpu, "toolkit_episodes": plan.info.get("episodes"),
                       "toolkit_J_s_m": float(plan.J_s_m), "toolkit_connected": bool(plan.connected)}
                rows.append(row)
                print(f"[authors] {n:4d} {r:4d} {row['authors_wall_s']:10.3f} {row['authors_cpu_s']:7.3f} "
                      f"{row['authors_episodes']:5d} {row['authors_J_s_m']:7.1f} {str(row['authors_connected']):>5s} | "
                      f"{wall:10.3f} {cpu:7.3f} {row['toolkit_episodes']:5d} {row['toolkit_J_s_m']:7.1f} "
                      f"{str(row['toolkit_connected']):>5s} | {theirs['wall_s'] / wall:7.1f}x {theirs['cpu_s'] / cpu:6.1f}x",
                      flush=True)
    finally:
        child.stdin.close()
        child.wait(timeout=60)
    summary = {}
    for n in cases:
        mine = [r for r in rows if r["n"] == n]
        entry = {key: statistics.median(r[key] for r in mine)
                 for key in ("authors_wall_s", "authors_cpu_s", "toolkit_wall_s", "toolkit_cpu_s")}
        entry["speed_up"] = entry["authors_wall_s"] / entry["toolkit_wall_s"]
        entry["speed_up_cpu"] = entry["authors_cpu_s"] / entry["toolkit_cpu_s"]
        summary[n] = entry
        print(f"[authors] n = {n:3d}: median {entry['authors_wall_s']:.3f} s against {entry['toolkit_wall_s']:.3f} s per plan: "
              f"{entry['speed_up']:.1f}x (CPU time {entry['speed_up_cpu']:.1f}x)")
    means = {who: float(np.mean([r[f"{who}_J_s_m"] for r in rows])) for who in ("authors", "toolkit")}
    print(f"[authors] mean J_s over the {len(rows)} cases: authors {means['authors']:.1f} m "
          f"({sum(r['authors_connected'] for r in rows)} connected), toolkit {means['toolkit']:.1f} m "
          f"({sum(r['toolkit_connected'] for r in rows)} connected)")
    return {"rows": rows, "per_n": summary, "mean_J_s_m": means, "authors_code": str(root)}


SECTIONS = {"presets": section_presets, "profile": section_profile, "threads": section_threads,
            "options": section_options, "online": section_online, "widths": section_widths, "meta-time": section_meta_time,
            "oneoff": section_oneoff, "surrogate": section_surrogate, "sharing": section_sharing,
            "authors": section_authors, "default": section_default}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--section", action="append", choices=sorted(SECTIONS))
    parser.add_argument("--repeats", type=int, default=3, help="runs per timed case (their median is kept)")
    parser.add_argument("--timing-cases", type=int, default=5, help="presets: timed cases per n (190, 110, 50)")
    parser.add_argument("--profile-preset", default="fair", help="profile: the preset to profile")
    parser.add_argument("--profile-episodes", type=int, default=200, help="profile: episodes timed")
    parser.add_argument("--instances", type=int, default=30)
    parser.add_argument("--case-seed", type=int, default=0,
                        help="default: seed of the J_s cases (0: the 30 seeded cases; 1000: the held-out ones)")
    parser.add_argument("--widths", type=int, nargs="+", default=[32, 64, 128, 256, 500])
    parser.add_argument("--meta-widths", type=int, nargs="+", default=[500])
    parser.add_argument("--oneoff-width", type=int, default=None, help="width for oneoff/surrogate/sharing (default: paper preset)")
    parser.add_argument("--u0", type=int, default=400)
    parser.add_argument("--surrogate-lrs", type=float, nargs="+", default=[1e-4])
    parser.add_argument("--surrogate-etas", type=float, nargs="+", default=[0.3])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--authors-code", default=None,
                        help="authors: a checkout of the authors' repository (never installed or imported otherwise)")
    parser.add_argument("--authors-threads", type=int, default=1, help="authors: torch threads of the authors' code")
    parser.add_argument("--authors-child", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--json", default=None, help="also write the results here")
    args = parser.parse_args()
    if args.authors_child is not None:
        _authors_child(args.authors_child, args.authors_threads)
        return
    torch.set_num_threads(args.threads)
    if args.oneoff_width is None:
        from usnet_opt.gcn.presets import DEFAULT_WIDTH

        args.oneoff_width = DEFAULT_WIDTH
    import os

    results = {}
    for name in args.section or ["presets"]:
        before = os.getloadavg()[0]
        results[name] = SECTIONS[name](args)
        results[name + ".load_average"] = [before, os.getloadavg()[0]]
        # Timings are wall-clock: other processes on the machine inflate them; say how busy it was.
        print(f"[{name}] machine load average (1 min) before/after: {before:.2f} / {os.getloadavg()[0]:.2f} "
              f"on {os.cpu_count()} cores")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1, default=str))


if __name__ == "__main__":
    main()
