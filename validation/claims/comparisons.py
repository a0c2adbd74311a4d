"""Checks of the comparisons with the other algorithms on one-off UEDs: the self-healing time
J_s (Sec. V-D, Fig. 11) and the on-line time per step (Sec. V-F, Fig. 17)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from usnet_opt.params import DEFAULT_HORIZON_STEPS
from validation.claims.ledger import ClaimOutcome, register_claim
from validation.claims.settings import CAMPAIGN_SETTINGS, crmgc_options, settings_outcome
from validation.claims.shared import CACHE

__all__: list[str] = []


def _one_off_campaign(seed: int, counts: list[int], reps: int, methods: dict[str, dict]) -> list[dict[str, Any]]:
    from validation.experiments.one_off import one_off_trial

    rows = []
    for method, options in methods.items():
        for k in counts:
            for rep in range(reps):
                rows.append(one_off_trial({"n_uavs": 200, "swarm_seed": 0, "method": method, "options": options, "destroyed": k}, seed * 1000 + rep))
    return rows


_BASELINES = {"gcn2017": {"episodes": 50}, "hero": {}, "sidr": {}, "csds": {}, "cen": {}}
_SMALL_COUNTS = [10, 100, 190]
_SMALL_REPS = 2
_CAMPAIGN_SIZE = (
    f"Destroyed {', '.join(map(str, _SMALL_COUNTS))} x {_SMALL_REPS} seeds on the seed-0 swarm (the paper: 10..190 x "
    "100); CR-MGC under each setting (reference-code: width 500, up to 1000 on-line episodes with the code's early "
    "stop, a few seconds per plan at 190 remaining UAVs here), GCN-2017 with 50 on-line steps (the comparison code: "
    f"1000); not-healed runs count as {DEFAULT_HORIZON_STEPS} steps."
)


def _mean_js(rows: list[dict[str, Any]]) -> dict[str, dict[int, float]]:
    table: dict[str, dict[int, list[float]]] = {}
    for row in rows:
        steps = row["steps_to_connect"] if row["steps_to_connect"] is not None else DEFAULT_HORIZON_STEPS
        table.setdefault(row["method"], {}).setdefault(row["destroyed"], []).append(steps)
    return {m: {k: float(np.mean(v)) for k, v in by_k.items()} for m, by_k in table.items()}


def _small_one_off(seed: int) -> dict[str, list[dict[str, Any]]]:
    """The small one-off campaign: rows of the baselines and of CR-MGC under each setting, cached."""
    key = f"one-off-{seed}"
    if key not in CACHE:
        campaign = {"baselines": _one_off_campaign(seed, _SMALL_COUNTS, _SMALL_REPS, _BASELINES)}
        for setting in CAMPAIGN_SETTINGS:
            options, _ = crmgc_options(setting)
            campaign[setting] = _one_off_campaign(seed, _SMALL_COUNTS, _SMALL_REPS, {"crmgc": options})
        CACHE[key] = campaign
    return CACHE[key]


@register_claim(
    "fig11-crmgc-fastest",
    "Sec. V-D, Fig. 11",
    "CR-MGC's average self-healing time J_s is smaller than that of every other algorithm at every number of "
    "destroyed UAVs.",
    "Simulate CR-MGC (under the paper's settings with meta parameters, the authors' code's and the fair default) "
    "and the five other algorithms on seeded one-off UEDs and compare the mean steps to reconnect.",
    quick=False,
)
def _fig11(seed: int) -> ClaimOutcome:
    campaign = _small_one_off(seed)
    baselines = _mean_js(campaign["baselines"])
    fastest_baseline = {k: min(baselines, key=lambda m: baselines[m][k]) for k in _SMALL_COUNTS}
    blocks, by_setting = {}, {}
    for setting in CAMPAIGN_SETTINGS:
        rows = campaign[setting]
        crmgc = _mean_js(rows)["crmgc"]
        fastest = {k: crmgc[k] <= baselines[fastest_baseline[k]][k] for k in _SMALL_COUNTS}
        by_setting[setting] = "holds" if all(fastest.values()) else "fails"
        blocks[setting] = {
            "setting": crmgc_options(setting)[1],
            "crmgc_mean_steps_to_connect": crmgc,
            "crmgc_fastest_per_count": fastest,
            "crmgc_mean_plan_J_s_m": {
                k: float(np.mean([r["plan_J_s_m"] for r in rows if r["destroyed"] == k])) for k in _SMALL_COUNTS
            },
            "gcn_output_connected": sum(int(bool(r["gcn_connected"])) for r in rows),
            "plans": len(rows),
        }
    verdict, corrected = settings_outcome(
        by_setting,
        "At this size the fastest baseline per destroyed count (mean steps to connect) is "
        + ", ".join(f"{k}: {fastest_baseline[k]} ({baselines[fastest_baseline[k]][k]:.1f} steps)" for k in _SMALL_COUNTS)
        + "; CR-MGC's means per setting are in the evidence.",
    )
    return ClaimOutcome(
        verdict,
        {"baselines_mean_steps_to_connect": baselines, "fastest_baseline_per_count": fastest_baseline, "settings": blocks},
        corrected,
        size_note=_CAMPAIGN_SIZE,
        verdict_by_setting=by_setting,
    )


@register_claim(
    "fig17-online-time",
    "Sec. V-F, Fig. 17",
    "CR-MGC's on-line time per step is of the same magnitude as HERO, CEN and SIDR and much smaller than CSDS and GCN-2017.",
    "Measure each method's decision time per disconnected step and CR-MGC's planning time (under the paper's "
    "settings with meta parameters, the authors' code's and the fair default) in the small one-off campaign.",
    quick=False,
)
def _fig17(seed: int) -> ClaimOutcome:
    campaign = _small_one_off(seed)

    def means(rows: list[dict[str, Any]], key: str) -> dict[str, float]:
        table: dict[str, list[float]] = {}
        for row in rows:
            table.setdefault(row["method"], []).append(row[key])
        return {m: float(np.mean(v)) for m, v in table.items()}

    base_step = means(campaign["baselines"], "online_time_per_step_s")
    base_first = means(campaign["baselines"], "first_decision_time_s")
    blocks, by_setting = {}, {}
    for setting in CAMPAIGN_SETTINGS:
        step = means(campaign[setting], "online_time_per_step_s")["crmgc"]
        first = means(campaign[setting], "first_decision_time_s")["crmgc"]
        magnitude = lambda v: math.floor(math.log10(v)) if v > 0 else 0  # noqa: E731
        same_as_light = all(abs(magnitude(first) - magnitude(base_first[m])) <= 1 for m in ("hero", "cen", "sidr"))
        below_heavy = all(first < base_first[m] for m in ("csds", "gcn2017"))
        by_setting[setting] = "holds" if same_as_light and below_heavy else "fails"
        blocks[setting] = {
            "setting": crmgc_options(setting)[1],
            "crmgc_mean_time_per_step_s": step,
            "crmgc_mean_first_decision_time_s": first,
            "same_magnitude_as_hero_cen_sidr": same_as_light,
            "below_csds_and_gcn2017": below_heavy,
        }
    verdict, corrected = settings_outcome(
        by_setting,
        "CR-MGC plans once (a GCN training of tenths of a second to seconds) while CEN, HERO and SIDR decide in "
        "microseconds per step; see the measured times.",
    )
    return ClaimOutcome(
        verdict,
        {"baselines_mean_time_per_step_s": base_step, "baselines_mean_first_decision_time_s": base_first, "settings": blocks},
        corrected,
        size_note="Same small one-off campaign as fig11-crmgc-fastest, this machine (2 CPU cores, one torch thread).",
        verdict_by_setting=by_setting,
    )
