"""Checks against certified optima: CR-MGC's J_s beside the exact MISOCP and the best lower bound
on small instances (Sec. III-B, P1 and P1-dagger; Sec. V-D)."""

from __future__ import annotations

from typing import Any

import numpy as np

from validation.claims.ledger import ClaimOutcome, register_claim
from validation.claims.settings import CAMPAIGN_SETTINGS, crmgc_options, settings_outcome
from validation.claims.shared import destroyed_instances

__all__: list[str] = []


@register_claim(
    "crmgc-minimises-js",
    "Sec. III-B (P1 and P1-dagger), Sec. V-D",
    "CR-MGC's output approximates the solution of P1, i.e. it minimises the largest displacement J_s.",
    "Compare CR-MGC's J_s (under the paper's settings with meta parameters, the authors' code's and the fair "
    "default) with the certified optimum of the exact MISOCP (SCIP) and the best lower bound on seeded small "
    "instances.",
    quick=False,
)
def _crmgc_minimises(seed: int) -> ClaimOutcome:
    from usnet_opt.methods.registry import get_method
    from validation.gaps import gap_rows

    planners = {"gco": {}, "cen": {}, "mst-socp": {}, "misocp": {"time_limit": 30.0}}
    settings = {setting: crmgc_options(setting) for setting in CAMPAIGN_SETTINGS}
    instances = []
    for k, trial_seed, remaining in destroyed_instances([188, 190], 2, seed):
        rows = {row["planner"]: row for row in gap_rows(remaining, planners, seed=trial_seed)}
        optimum = rows["misocp"]["J_s_m"]
        bound = rows["misocp"]["lower_bound_m"]
        entry: dict[str, Any] = {
            "destroyed": k, "seed": trial_seed, "n_remaining": int(remaining.shape[0]),
            "misocp_J_s_m": optimum, "misocp_status": rows["misocp"]["status"], "lower_bound_m": bound,
        }
        for setting, (options, _) in settings.items():
            plan = get_method("crmgc", **options).plan(remaining, seed=trial_seed)
            js = float(plan.J_s_m)
            entry[setting] = {
                "J_s_m": js, "connected": bool(plan.connected), "fallback_used": plan.info.get("fallback_used"),
                "initialisation": plan.info.get("initialisation"),
                "gap_to_optimum": (js - optimum) / optimum if optimum else None,
                "ratio_to_bound": js / bound if bound and bound > 0 else None,
            }
        instances.append(entry)
    optimal = [i for i in instances if i["misocp_status"] == "optimal" and i["misocp_J_s_m"] is not None]
    by_setting = {}
    for setting in settings:
        worse = [i for i in optimal if not i[setting]["connected"] or i[setting]["J_s_m"] > i["misocp_J_s_m"] * (1 + 1e-3) + 1e-6]
        by_setting[setting] = "not checkable" if not optimal else ("fails" if worse else "holds")
    summary = {
        setting: {"mean_gap_to_optimum": float(np.mean([i[setting]["gap_to_optimum"] for i in optimal])) if optimal else None}
        for setting in settings
    }
    verdict, corrected = settings_outcome(
        by_setting,
        "Where CR-MGC fails it returns a connected plan but not a minimiser of J_s: its largest displacement exceeds "
        "the certified optimum on the instances listed (mean excess per setting in the evidence).",
    )
    return ClaimOutcome(
        verdict,
        {"instances": instances, "summary": summary, "settings": {s: facts for s, (_, facts) in settings.items()}},
        corrected,
        size_note="4 seeded UEDs leaving 10-12 UAVs (188 and 190 destroyed), MISOCP time limit 30 s; CR-MGC under "
        "the paper's settings (meta parameters), reference-code and fair (small n keeps reference-code at about 1.5 s "
        "per plan).",
        verdict_by_setting=by_setting,
    )
