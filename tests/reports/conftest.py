"""A small real result store for the report tests.

Records are written through :class:`usnet_opt.campaign.ResultStore` exactly as a campaign
writes them (``Trial`` + an outcome with ``metrics_json``), with metrics of the shapes the trial
functions of :mod:`validation.experiments.trials` return. The numbers are small hand-made
fixtures (the tests check rendering, not results), plus one failed trial and a claims ledger.
Methods run under the labels of ``validation.experiments.specs.METHOD_VARIANTS`` (CR-MGC and
CR-MGCM under several settings); ``test_variants.py`` renders records of the real trial
functions.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from usnet_opt.campaign import ResultStore, Trial
from validation.experiments.specs import METHOD_VARIANTS

PROFILE = "quick"
FAILED_ERROR = "SolverError: fixture failure of csds at 150 destroyed"
_METHODS = ("crmgc", "gcn2017", "hero", "sidr", "csds", "cen", "gco", "mst-socp")
_GENERAL = ("crmgcm", "gcn2017", "hero", "sidr", "csds", "cen")
#: CR-MGC's labels besides the default in the one-off figures, and a speed factor of each.
CRMGC_VARIANTS = {"crmgc-meta": 0.95, "crmgc-paper": 1.7, "crmgc-reference-code": 1.2}
#: The settings of Figs. 9-10 (labels) and of CR-MGCM in Figs. 13-16 (suffixes).
GCN_SETTINGS = {"crmgc-paper": ("paper", "gradient"), "crmgc-reference-code": ("reference-code", "adam-delta")}
CRMGCM_SUFFIXES = {"": 0.0, "-paper": 0.1, "-published": 0.3}


def _options(label: str) -> dict:
    variant = METHOD_VARIANTS.get(label)
    return {} if variant is None else dict(variant.options)


def _outcome(metrics: dict, *, wall: float = 0.5) -> dict:
    return {
        "status": "ok",
        "metrics_json": json.dumps(metrics, sort_keys=True),
        "wall_time_s": wall,
        "hostname": "fixture-host",
        "started_at": "2026-12-12T06:00:00+00:00",
        "finished_at": "2026-12-12T06:00:01+00:00",
        "package_version": "0.1.0",
        "git_commit": "0123456789abcdef0123456789abcdef01234567",
    }


def _base() -> dict:
    return {"n_uavs": 200, "swarm_seed": 0, "profile": PROFILE}


def build_fixture_store(path: Path) -> Path:
    """Write the fixture records into a new store at ``path``; return the path."""
    rng = np.random.default_rng(7)
    with ResultStore(path) as store:
        def put(experiment: str, parameters: dict, seed: int, metrics: dict, function: str) -> None:
            store.write(Trial(experiment, parameters, seed=seed, version="1"), _outcome(metrics),
                        function=f"validation.experiments.trials:{function}")

        c_values = [round(0.1 * i, 2) for i in range(16)]
        for k in (10, 50, 100, 150):
            for rep in range(2):
                clusters = [2 + int(round((k / 10) * (1 - c) ** 2)) if c < 1 else 1 for c in c_values]
                put("fig6", {**_base(), "destroyed": k, "c_values": c_values}, rep,
                    {"c_values": c_values, "clusters": clusters, "d_min_m": 150.0 + k, "n_remaining": 200 - k},
                    "virtual_clusters_trial")
        etas = [round(0.1 * i, 2) for i in range(11)]
        epsilons = [0.1, 0.25, 0.5, 0.75, 0.9, 1.0, 1.1, 1.25, 1.5, 1.75, 2.0, 2.5]
        for k in (10, 50, 100, 150):
            for rep in range(2):
                k_star = [int(300 / (1 + 5 * e)) + rep for e in etas]
                k_star[0] = None if rep == 0 else k_star[0]  # eta = 0: not converged
                l_max = [None if s is None else 60 + 40 * abs(e - 0.3) + k / 5 for s, e in zip(k_star, etas)]
                reasons = ["max_iterations" if s is None else "connected" for s in k_star]
                put("fig7", {**_base(), "destroyed": k, "eta_values": etas, "epsilon": 1.0}, rep,
                    {"eta_values": etas, "k_star": k_star, "L_max_m": l_max, "reason": reasons, "n_remaining": 200 - k},
                    "gco_eta_trial")
                k_eps = [None if e > 1.5 else int(200 / e) for e in epsilons]
                l_eps = [None if s is None else 50 + 20 * e for s, e in zip(k_eps, epsilons)]
                r_eps = ["diverged" if s is None else "connected" for s in k_eps]
                put("fig8", {**_base(), "destroyed": k, "epsilon_values": epsilons, "eta": 0.3}, rep,
                    {"epsilon_values": epsilons, "k_star": k_eps, "L_max_m": l_eps, "reason": r_eps, "n_remaining": 200 - k},
                    "gco_epsilon_trial")
        for label, (preset, update) in GCN_SETTINGS.items():
            for n in (20, 100):
                episodes = np.arange(30)
                put("fig9", {"label": label, "preset": preset, "gcn": {"meta_update": update}, "n": n, "episodes": 30,
                             "profile": PROFILE}, 0,
                    {"label": label, "preset": preset, "meta_update": update, "n": n,
                     "support_loss": (1000 * np.exp(-episodes / 40) + n).tolist(),
                     "query_loss": (1000 * np.exp(-episodes / 45) + n + 5).tolist(), "time_s": 3.2},
                    "meta_training_trial")
            for rep in range(2):
                e = np.arange(51 if preset == "paper" else 80)
                put("fig10", {**_base(), "label": label, "destroyed": 100, "preset": preset, "meta_episodes": 30,
                              "online_episodes": 50}, rep,
                    {"label": label, "preset": preset, "meta_source": "store shipped" if preset == "paper" else
                     "meta-trained in the trial (30 episodes)", "pretrain_episodes": 30, "n_remaining": 100,
                     "meta": (570 * np.exp(-e / 60) + rep).tolist(),
                     "pretrained": (700 * np.exp(-e / 70)).tolist(), "random": (900 * np.exp(-e / 90)).tolist(),
                     "episode": e.tolist()},
                    "online_curves_trial")
        speed = {"crmgc": 1.0, "gcn2017": 2.5, "hero": 1.6, "sidr": 1.4, "csds": 1.8, "cen": 2.0, "gco": 1.3, "mst-socp": 0.9,
                 **CRMGC_VARIANTS}
        cost = {"crmgc": 2e-3, "gcn2017": 0.4, "hero": 1e-3, "sidr": 2e-3, "csds": 0.08, "cen": 1e-4, "gco": 5e-4, "mst-socp": 0.2,
                **{label: 2e-3 for label in CRMGC_VARIANTS}}
        for label in (*_METHODS, *CRMGC_VARIANTS):
            method = METHOD_VARIANTS[label].method if label in METHOD_VARIANTS else label
            for k in (10, 50, 100, 150, 190):
                for rep in range(2):
                    if method == "csds" and k == 150 and rep == 1:
                        continue  # the failed trial below
                    healed = not (method == "cen" and k == 190 and rep == 0)
                    steps = int(speed[label] * (20 + k / 2) + rep) if healed else None
                    options = _options(label)
                    put("fig11", {**_base(), "method": method, "label": label, "options": options, "destroyed": k}, rep,
                        {"method": method, "label": label, "preset": options.get("preset", "fair") if method == "crmgc" else None,
                         "initialisation": ("meta" if "meta_store" in options else "random") if method == "crmgc" else None,
                         "destroyed": k, "healed": healed, "steps_to_connect": steps,
                         "J_s_script": 450 if steps is None else steps - 1,
                         "max_displacement_m": None if steps is None else float(steps),
                         "plan_connected": True, "plan_max_displacement_m": float(steps or 450),
                         "fallback_used": False, "gcn_connected": True, "plan_time_s": cost[label] * 10,
                         "online_time_per_step_s": cost[label] * (1 + 0.1 * rep), "first_decision_time_s": cost[label],
                         "wall_time_s": 1.0, "clusters_at_start": 3 + k // 20},
                        "one_off_trial")
        failed = Trial("fig11", {**_base(), "method": "csds", "label": "csds", "options": {}, "destroyed": 150}, seed=1, version="1")
        store.write(failed, {"status": "failed", "error": FAILED_ERROR,
                             "traceback": "Traceback (most recent call last):\n  File \"trials.py\", line 1\n" + FAILED_ERROR,
                             "wall_time_s": 0.1, "hostname": "fixture-host", "package_version": "0.1.0",
                             "git_commit": "0123456789abcdef0123456789abcdef01234567"},
                    function="validation.experiments.trials:one_off_trial")
        remaining = rng.uniform([0, 0, 0], [1000, 1000, 100], size=(100, 3))
        labels = (remaining[:, 0] // 300).astype(int) * 4 + (remaining[:, 1] // 300).astype(int)
        centre = remaining.mean(axis=0)
        frames = [0, 3, 6, 9, 12]
        gco_positions = [(centre + (remaining - centre) * (1 - f / 15)).round(3).tolist() for f in frames]
        targets = (centre + (remaining - centre) * 0.6).round(3)
        traces = {}
        shown = (*_METHODS[:-1], *CRMGC_VARIANTS)
        for label in shown:
            start = int(labels.max()) + 1
            length = int(40 * speed[label])
            clusters = [max(1, start - int(start * t / length)) for t in range(451)]
            traces[label] = {"method": METHOD_VARIANTS[label].method if label in METHOD_VARIANTS else label, "clusters": clusters,
                             "steps_to_connect": length, "max_displacement_m": 170.0 * speed[label],
                             "initialisation": "meta" if "meta_store" in _options(label) else "random"}
        put("fig12", {**_base(), "destroyed": 100, "methods": {m: _options(m) for m in shown},
                      "method_names": {m: "crmgc" for m in CRMGC_VARIANTS}, "trajectory_method": "crmgc"}, 0,
            {"remaining": remaining.round(3).tolist(), "labels": labels.tolist(), "clusters_at_start": int(len(set(labels.tolist()))),
             "gco_frames": frames, "gco_positions": gco_positions, "gco_k_star": 12, "trajectory_method": "crmgc",
             "targets": targets.tolist(), "traces": traces},
            "single_destruction_trial")
        for scenario in ("general-01", "general-02", "general-03"):
            for information in ("global", "monitoring"):
                for method in _GENERAL:
                    name = "crmgcm-glob" if (method == "crmgcm" and information == "global") else method
                    for suffix, extra in (CRMGCM_SUFFIXES.items() if method == "crmgcm" else [("", 0.0)]):
                        label = name + suffix
                        share = {"crmgcm": 0.31, "crmgcm-glob": 0.317}.get(name, 0.15) + extra + rng.uniform(-0.02, 0.02)
                        clusters = [1 if (t % 100) > 100 * (1 - share) else 2 + (t % 7) for t in range(451)]
                        options = _options(label)
                        put("fig15_16", {**_base(), "method": name, "label": label, "options": options, "scenario": scenario,
                                         "information": information}, 0,
                            {"method": name, "label": label, "variant": options.get("variant", "paper"),
                             "preset": options.get("preset", "fair") if method == "crmgcm" else None,
                             "scenario": scenario, "information": information,
                             "J_c": float(share),
                             "steps_connected": int(share * 450), "longest_disconnected_stretch": 70, "clusters": clusters,
                             "online_time_per_step_s": cost.get(method, 2e-3), "wall_time_s": 2.0,
                             "method_info": {"replans": 5}},
                            "general_ued_trial")
        for k in (180, 190):
            rows = []
            for planner, js in (("cen", 320.0), ("gco", 250.0), ("crmgc", 180.0), ("crmgc-reference-code", 200.0), ("gcn2017", None),
                                ("mst-socp", 150.0), ("misocp", 140.0)):
                rows.append({"planner": planner, "J_s_m": js, "connected": js is not None, "wall_time_s": 0.5,
                             "status": "optimal" if planner == "misocp" else None, "solver_lower_bound": 120.0 if planner == "misocp" else None,
                             "fallback_used": None, "lower_bound": 120.0, "lower_bound_name": "misocp (solver dual bound)",
                             "best_known_m": 140.0, "best_known_by": "misocp",
                             "ratio_to_bound": None if js is None else js / 120.0,
                             "gap_to_best": None if js is None else (js - 140.0) / 140.0})
            put("gaps", {**_base(), "destroyed": k, "planners": {}, "method_names": {"crmgc-reference-code": "crmgc"}}, 0,
                {"n_remaining": 200 - k, "destroyed": k, "rows": rows, "time_s": 12.0}, "optimality_gap_trial")
        claims = [
            ("C1", "Sec. V-A, Fig. 6", "The VRG forms a CCN exactly at c = 1.", "property check on 100 swarms", "holds",
             {"swarms": 100, "violations": 0}, None, None),
            ("C2", "Sec. II-A, eq. (3)", "The CLEC gives a link range of about 120 m.", "evaluate the printed CLEC", "holds with correction",
             {"printed_range_m": 0.861, "rician_range_m": 114.74}, "The standard Rician form gives 114.7 m.", None),
            ("C3", "Sec. V-D, Fig. 11", "CR-MGC has the lowest J_s at every destroyed count.", "Fig. 11 campaign", "fails",
             "CEN is lower at 10 destroyed", None, "quick profile: 2 runs per count"),
            ("C4", "Sec. V-C, Fig. 9", "The meta loss starts near 1000.", "Fig. 9 campaign", "not reproducible", {"first_loss": 410.0}, None, None),
            ("C5", "Sec. IV, Prop. 3", "The monitoring error is bounded by b1 + b2.", "n/a", "not checkable", "no constants given", None, None),
        ]
        for cid, source, statement, check, verdict, evidence, corrected, size_note in claims:
            record = {"id": cid, "source": source, "statement": statement, "check": check, "verdict": verdict, "evidence": evidence}
            if corrected:
                record["corrected_statement"] = corrected
            if size_note:
                record["size_note"] = size_note
            put("claims", {"claim": cid, "profile": PROFILE}, 0, record, "claims_trial")
    return path


@pytest.fixture(scope="session")
def fixture_store(tmp_path_factory) -> Path:
    return build_fixture_store(tmp_path_factory.mktemp("store") / "results.sqlite")


@pytest.fixture(scope="session")
def built_report(fixture_store, tmp_path_factory):
    """The report (HTML and PDF) of the fixture store, built once for all report tests."""
    from reports import build_report

    return build_report(fixture_store, tmp_path_factory.mktemp("report"), profile=PROFILE, pdf=True)


@pytest.fixture(scope="session")
def fixture_records(fixture_store) -> list[dict]:
    with ResultStore(fixture_store) as store:
        return store.records(status=None)
