"""Checks of the field's N = 1,000 benchmark (MORPHICA's published table) and of its physical limit.

Each check flies the toolkit's methods on a seeded sample of the benchmark's cases
(:mod:`usnet_opt.sim.morphica_instances`); the report's section "Against MORPHICA's N = 1,000
table" (experiments ``morphica`` and ``limits``) runs all 950.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from validation.claims.ledger import ClaimOutcome, register_claim
from validation.claims.shared import CACHE

__all__: list[str] = []

_SET = "morphica-n1000"
#: The CR-MGC settings of the failure claim: the toolkit's default and the paper's settings.
_CRMGC_SETTINGS = {"fair": {"preset": "fair"}, "paper": {"preset": "paper", "meta_store": "shipped"}}
SETTING_NAMES = {"fair": "the toolkit's default", "paper": "the paper's settings"}
#: Ten destroyed counts: with 0 failures in 10 runs the Wilson 95% interval, [0, 0.28], excludes a third.
_CRMGC_COUNTS = tuple(range(50, 1000, 100))
_LIMIT_COUNTS = (50, 500, 950)
_LIMIT_TIME_LIMIT_S = 10.0
#: The factor of the physical limit within which the issue's first measurements put the field's best method.
_LIMIT_FACTOR = 6.0


def _flown(label: str, method: str, options: dict[str, Any], destroyed: int, case: int) -> dict[str, Any]:
    """One benchmark run of ``method`` (cached per run of the ledger)."""
    from validation.experiments.morphica_n1000 import benchmark_options, method_trial
    from usnet_opt.sim.instance_sets import instance_set

    key = f"n1000-{label}-{destroyed}-{case}"
    if key not in CACHE:
        area = instance_set(_SET).area_m
        CACHE[key] = method_trial({"method": method, "label": label, "destroyed": destroyed,
                                   "options": {**options, **benchmark_options(method, area)}}, case)
    return CACHE[key]


def _failure_share(rows: list[dict[str, Any]]) -> dict[str, Any]:
    from scipy.stats import binomtest

    failures = sum(not row["healed"] for row in rows)
    interval = binomtest(failures, len(rows)).proportion_ci(confidence_level=0.95, method="wilson")
    low, high = float(interval.low), float(interval.high)
    return {"failures": failures, "runs": len(rows), "share": failures / len(rows), "wilson_95": [low, high]}


@register_claim(
    "n1000-morphica-never-fails",
    "MORPHICA (lytxzt/morphica-swarm-repair), Paper/tables/main_n1000.csv",
    "MORPHICA never fails at N = 1,000: every case of the benchmark reconnects within its 1,800 steps (0 of 950).",
    "Fly the toolkit's MORPHICA (the benchmark's area) on case 0 of every destroyed count D = 50..950 of the "
    "N = 1,000 benchmark and count the runs that do not reconnect within the horizon.",
    quick=False,
)
def _morphica_never_fails(seed: int) -> ClaimOutcome:
    from usnet_opt.sim.instance_sets import instance_set

    counts = instance_set(_SET).destroyed_counts
    rows = [_flown("morphica", "morphica", {}, destroyed, seed % 50) for destroyed in counts]
    share = _failure_share(rows)
    steps = {row["destroyed"]: row["benchmark_steps"] for row in rows}
    return ClaimOutcome(
        "holds" if share["failures"] == 0 else "fails",
        {"failures": share, "published_failures": "0/950", "steps_by_destroyed": steps,
         "largest_step": max(steps.values()), "censor_step": rows[0]["censor_step"],
         "published_rmst_by_destroyed": {row["destroyed"]: row["published_rmst_steps"] for row in rows}},
        size_note=f"case {seed % 50} of each of the {len(counts)} destroyed counts ({len(rows)} runs; the report's "
                  "N = 1,000 section runs all 950).",
    )


@register_claim(
    "n1000-crmgc-fails-a-third",
    "MORPHICA (lytxzt/morphica-swarm-repair), Paper/tables/main_n1000.csv",
    "CR-MGC fails on about a third of the N = 1,000 cases (347 of 950 published runs do not reconnect within "
    "1,800 steps).",
    "Fly the toolkit's CR-MGC under its default (preset fair) and the paper's settings (preset paper with the "
    "shipped meta parameters), in the benchmark's area, on case 0 at 50, 150, ..., 950 destroyed; the claim holds "
    "under a setting when the Wilson 95% interval of its failure share contains 1/3.",
    quick=False,
)
def _crmgc_fails_a_third(seed: int) -> ClaimOutcome:
    from validation.claim_helpers import verdict_over_settings

    evidence: dict[str, Any] = {"published": {"failures": 347, "runs": 950, "share": 347 / 950}}
    by_setting: dict[str, str] = {}
    for setting, options in _CRMGC_SETTINGS.items():
        rows = [_flown(f"crmgc-{setting}", "crmgc", options, destroyed, seed % 50) for destroyed in _CRMGC_COUNTS]
        share = _failure_share(rows)
        low, high = share["wilson_95"]
        by_setting[setting] = "holds" if low <= 1 / 3 <= high else "fails"
        evidence[setting] = {**share, "steps_by_destroyed": {row["destroyed"]: row["benchmark_steps"] for row in rows},
                             "fallback_used": [row["fallback_used"] for row in rows]}
    return ClaimOutcome(
        verdict_over_settings(by_setting), evidence, verdict_by_setting=by_setting,
        corrected_statement=None if by_setting and all(v == "holds" for v in by_setting.values()) else (
            "Under the toolkit's CR-MGC the failure share is "
            + ", ".join(f"{evidence[s]['failures']}/{evidence[s]['runs']} ({SETTING_NAMES[s]})" for s in by_setting)
            + "; the published third comes from the benchmark's own re-implementation of CR-MGC."),
        size_note=f"case {seed % 50} at {', '.join(map(str, _CRMGC_COUNTS))} destroyed per setting (the report's "
                  "N = 1,000 section runs all 950 cases of each).",
    )


@register_claim(
    "n1000-best-method-near-the-limit",
    "Ours (the physical limit of the N = 1,000 benchmark)",
    f"The field's best method at N = 1,000 (MORPHICA) recovers within a factor {_LIMIT_FACTOR:g} of the best "
    "possible recovery time at every destroyed count.",
    "On case 0 at 50, 500 and 950 destroyed: the certified bracket [ceil(L), ceil(U)] of the best possible "
    f"recovery step (the exact MISOCP for {_LIMIT_TIME_LIMIT_S:g} s: a certified bound L and a re-checked plan U "
    "of P1) against MORPHICA's logged step; the factor is at most step / (earliest - 1) in the benchmark's "
    "convention.",
    quick=False,
)
def _best_method_near_the_limit(seed: int) -> ClaimOutcome:
    from validation.experiments.morphica_n1000 import limit_trial

    cases: dict[int, dict[str, Any]] = {}
    worst = 0.0
    for destroyed in _LIMIT_COUNTS:
        key = f"n1000-limit-{destroyed}-{seed % 50}"
        if key not in CACHE:
            CACHE[key] = limit_trial({"destroyed": destroyed, "time_limit": _LIMIT_TIME_LIMIT_S}, seed % 50)
        limit = CACHE[key]
        run = _flown("morphica", "morphica", {}, destroyed, seed % 50)
        earliest, latest = limit["earliest_benchmark_step"], limit["latest_benchmark_step"]
        at_most = run["benchmark_steps"] / earliest if earliest > 0 else math.inf
        at_least = run["benchmark_steps"] / latest if latest > 0 else math.inf
        worst = max(worst, at_most)
        cases[destroyed] = {"morphica_step": run["benchmark_steps"], "limit_bracket": [earliest, latest],
                            "factor_bracket": [at_least, at_most], "gap": limit["gap"],
                            "lower_bound_name": limit["lower_bound_name"]}
    return ClaimOutcome(
        "holds" if worst <= _LIMIT_FACTOR else "fails",
        {"by_destroyed": cases, "largest_factor": worst,
         "median_factor": float(np.median([c["factor_bracket"][1] for c in cases.values()]))},
        size_note=f"case {seed % 50} at {', '.join(map(str, _LIMIT_COUNTS))} destroyed (the report's N = 1,000 "
                  "section brackets all 950 cases and every method).",
    )
