"""The tables of "Against MORPHICA's N = 1,000 table": recovery steps beside the published ones and the limit.

Reads only stored records of the ``morphica`` and ``limits`` experiments
(:mod:`validation.experiments.morphica_n1000`); each method record carries MORPHICA's published
row of its method at its destroyed count, and each limit record the certified bracket of its case.
Steps are in the benchmark's convention throughout (the loop index of MORPHICA's
``Swarm.solve()``: the toolkit's steps to connect minus one; a run that never reconnected is
censored at step 1,799).

* :func:`morphica_comparison`: per label and destroyed count, the toolkit's restricted mean (RMST)
  with its bootstrap 95% interval, the Kaplan-Meier median and failures k/n beside the published
  ones, whether the toolkit's RMST falls inside the published interval, the limit bracket of the
  same cases (the mean, over them, of the earliest step any method could reconnect at and of the
  step the certified plan flown straight reconnects by) and the RMST over that bracket;
* :func:`limit_summary`: per destroyed count, how tight the brackets are (proven, within 1% and
  5%, gaps, solve times) and whether every flown plan reconnected inside its bracket;
* :func:`reproduction_notes`, :func:`best_over_limit`: the sentences and numbers the report and
  the claims ledger quote.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from reports.statistics import censored_summary
from reports.styles import method_label

__all__ = ["morphica_comparison", "limit_summary", "reproduction_notes", "best_over_limit", "morphica_context", "LIKELY_REASONS",
           "MIN_CASES_TO_COMPARE"]


def _records(records: Sequence[Mapping[str, Any]], experiment: str) -> list[Any]:
    from validation.experiments.morphica_n1000 import LimitRecord, Record

    record_type = Record if experiment == "morphica" else LimitRecord
    return [record_type.from_dict(r["metrics"]) for r in records
            if r.get("experiment") == experiment and r.get("status", "ok") == "ok"]


def _limits_by_case(records: Sequence[Mapping[str, Any]]) -> dict[tuple[int, int], Any]:
    return {(limit.destroyed, limit.case): limit for limit in _records(records, "limits")}


def morphica_comparison(records: Sequence[Mapping[str, Any]], *, seed: int = 0) -> pd.DataFrame:
    """One row per label x destroyed count: the toolkit's censored statistics, the published ones
    and the limit bracket of the same cases.

    Parameters
    ----------
    records : sequence of mapping
        Stored records (``ResultStore.records``); those of other experiments are ignored.
    seed : int
        Seed of the bootstrap intervals.

    Returns
    -------
    DataFrame
        Columns: label, published_method, destroyed, cases, rmst, rmst_low, rmst_high, median,
        failures, published_rmst, published_low, published_high, published_median,
        published_failures, within_ci (None without a published row), limit_cases, limit_low,
        limit_high, over_limit_low, over_limit_high (RMST / limit_high and RMST / limit_low).
        Empty when there are no method records.
    """
    limits = _limits_by_case(records)
    grouped: dict[tuple[str, int], list[Any]] = defaultdict(list)
    for record in _records(records, "morphica"):
        grouped[(record.label, record.destroyed)].append(record)
    rows = []
    for (label, destroyed), items in sorted(grouped.items()):
        items.sort(key=lambda r: r.case)
        censor = items[0].censor_step
        # The published table counts a run logged at the censoring step as failed, also one that
        # reconnected on its very last move (benchmark_healed of the toolkit's MORPHICA instances,
        # a module the report does not import: it reads stored records only).
        summary = censored_summary([r.benchmark_steps for r in items], [r.benchmark_steps < censor for r in items],
                                   censor, seed=seed)
        low, high = summary.restricted_mean_interval
        published = items[0]
        has_published = published.published_rmst_steps is not None
        matched = [limits[(destroyed, r.case)] for r in items if (destroyed, r.case) in limits]
        limit_low = float(np.mean([m.earliest_benchmark_step for m in matched])) if matched else math.nan
        limit_high = float(np.mean([m.latest_benchmark_step for m in matched])) if matched else math.nan
        rmst = summary.restricted_mean
        rows.append({
            "label": label,
            "published_method": published.published_method,
            "destroyed": destroyed,
            "cases": summary.n,
            "rmst": rmst,
            "rmst_low": low,
            "rmst_high": high,
            "median": math.nan if summary.median is None else summary.median,
            "failures": f"{summary.failures}/{summary.n}",
            "published_rmst": published.published_rmst_steps if has_published else math.nan,
            "published_low": published.published_rmst_ci_low if has_published else math.nan,
            "published_high": published.published_rmst_ci_high if has_published else math.nan,
            "published_median": published.published_median_steps if has_published else math.nan,
            "published_failures": (f"{published.published_failures}/{published.published_cases}" if has_published else None),
            # A handful of cases says little about a 50-case mean: no verdict below MIN_CASES_TO_COMPARE.
            "within_ci": (bool(published.published_rmst_ci_low <= rmst <= published.published_rmst_ci_high)
                          if has_published and summary.n >= MIN_CASES_TO_COMPARE else None),
            "limit_cases": len(matched),
            "limit_low": limit_low,
            "limit_high": limit_high,
            # The best possible RMST of these cases lies in [limit_low, limit_high] (a
            # per-case bracket averaged); zero-step limits leave the ratio undefined.
            "over_limit_low": rmst / limit_high if limit_high > 0 else math.nan,
            "over_limit_high": rmst / limit_low if limit_low > 0 else math.nan,
        })
    return pd.DataFrame(rows)


def limit_summary(records: Sequence[Mapping[str, Any]]) -> pd.DataFrame:
    """One row per destroyed count: how tight the certified brackets of its cases are.

    Returns
    -------
    DataFrame
        Columns: destroyed, cases, remaining, limit_low, limit_high (mean earliest and latest
        benchmark step), proven (gap <= 1e-4), within_1pct, within_5pct, median_gap, worst_gap,
        median_solve_s, worst_solve_s, flown_inside (cases whose flown plan reconnected inside the
        bracket, of all), bounds (which bounds closed the cases, with counts). Empty without
        limit records.
    """
    grouped: dict[int, list[Any]] = defaultdict(list)
    for limit in _records(records, "limits"):
        grouped[limit.destroyed].append(limit)
    rows = []
    for destroyed, items in sorted(grouped.items()):
        gaps = np.array([math.inf if r.gap is None else r.gap for r in items])
        times = np.array([r.solve_time_s for r in items])
        names: dict[str, int] = defaultdict(int)
        for r in items:
            names[r.lower_bound_name] += 1
        rows.append({
            "destroyed": destroyed,
            "cases": len(items),
            "remaining": int(np.median([r.n_remaining for r in items])),
            "limit_low": float(np.mean([r.earliest_benchmark_step for r in items])),
            "limit_high": float(np.mean([r.latest_benchmark_step for r in items])),
            "proven": int(np.count_nonzero(gaps <= 1e-4)),
            "within_1pct": int(np.count_nonzero(gaps <= 0.01)),
            "within_5pct": int(np.count_nonzero(gaps <= 0.05)),
            "median_gap": float(np.median(gaps)),
            "worst_gap": float(np.max(gaps)),
            "median_solve_s": float(np.median(times)),
            "worst_solve_s": float(np.max(times)),
            "flown_inside": f"{sum(r.flown_within_bracket for r in items)}/{len(items)}",
            "bounds": ", ".join(f"{name} {count}" for name, count in sorted(names.items(), key=lambda kv: -kv[1])),
        })
    return pd.DataFrame(rows)


#: Why a toolkit method may differ from the published one (used by :func:`reproduction_notes`).
LIKELY_REASONS: dict[str, str] = {
    "MORPHICA": "the toolkit's controller is written from the published code's description; a difference in one "
                "of its gains or gates changes every step",
    "ML-DAGL": "the published runs start from pre-trained weights (pickles without a licence, which the toolkit "
               "does not load); the toolkit trains from a seeded start",
    "DEMD": "the benchmark's DEMD adapts k and trains for up to 1000 steps; the toolkit's default trains k = 4 for up to 300",
    "CEN": "the same rule in both codes; differences come from the step and stop conventions",
    "CR-MGC": "the benchmark ran its own re-implementation of CR-MGC (width 500, no meta-learned start, "
              "outputs in the area's box); the toolkit's settings differ",
    "HERO": "the benchmark's HERO blends 0.2 CEN into it; a difference in the initial neighbourhoods it restores changes "
            "which runs ever reconnect",
    "SIDR": "the benchmark's SIDR rallies at the area's centre; its clusters' stop rule may differ",
}


#: The fewest cases of one destroyed count whose RMST is judged against the published 95% interval
#: (of 50 cases): below it the sampling spread of a few cases decides the verdict (CEN, which
#: reproduces the table exactly, has first-five-case means 0.77-1.26 times its 50-case means).
MIN_CASES_TO_COMPARE = 10


def reproduction_notes(table: pd.DataFrame) -> list[str]:
    """One sentence per label: on how many destroyed counts the toolkit's RMST falls inside the
    published 95% interval, and by how much it differs where it does not."""
    if table.empty:
        return []
    from reports.evidence import counted
    lines = []
    for label, frame in table.groupby("label", sort=True):
        name = method_label(str(label))
        compared = frame[frame["within_ci"].notna()]
        published = frame[frame["published_rmst"].notna()]
        if compared.empty and not published.empty:
            lines.append(f"{name} (published as {published['published_method'].iloc[0]}): too few cases to compare with "
                         f"the published interval (at most {int(frame['cases'].max())} per destroyed count, "
                         f"{MIN_CASES_TO_COMPARE} needed).")
            continue
        if compared.empty:
            lines.append(f"{name}: no published row to compare with (RMST {frame['rmst'].mean():.1f} steps on average "
                         f"over {counted(len(frame), 'destroyed count')}).")
            continue
        inside = int(compared["within_ci"].astype(bool).sum())
        outside = compared[~compared["within_ci"].astype(bool)]
        method = compared["published_method"].iloc[0]
        text = (f"{name} (published as {method}): the toolkit's RMST lies inside the published 95% interval at {inside} of "
                f"{counted(len(compared), 'destroyed count')} with at least {MIN_CASES_TO_COMPARE} cases")
        if len(outside):
            difference = (outside["rmst"] - outside["published_rmst"]).to_numpy()
            worst = outside.iloc[int(np.argmax(np.abs(difference)))]
            text += (f"; outside it the toolkit is {np.mean(difference):+.1f} steps off on average (at most "
                     f"{worst['rmst'] - worst['published_rmst']:+.1f} at D = {int(worst['destroyed'])}); likely reason: "
                     f"{LIKELY_REASONS.get(method, 'unknown')}")
        lines.append(text + ".")
    return lines


def best_over_limit(table: pd.DataFrame) -> pd.DataFrame:
    """Per destroyed count: the label with the lowest RMST, its RMST and its ratio to the limit bracket.

    Returns
    -------
    DataFrame
        Columns: destroyed, best_label, rmst, limit_low, limit_high, over_limit_low, over_limit_high.
    """
    if table.empty:
        return table
    rows = []
    for destroyed, frame in table.groupby("destroyed", sort=True):
        best = frame.loc[frame["rmst"].idxmin()]
        rows.append({"destroyed": int(destroyed), "best_label": best["label"], "rmst": best["rmst"],
                     "limit_low": best["limit_low"], "limit_high": best["limit_high"],
                     "over_limit_low": best["over_limit_low"], "over_limit_high": best["over_limit_high"]})
    return pd.DataFrame(rows)


def _interval_text(centre: float, low: float, high: float) -> str:
    """``"centre [low, high]"``; the centre alone where the interval is undefined (fewer than two runs)."""
    if not np.isfinite(centre):
        return ""
    if not (np.isfinite(low) and np.isfinite(high)):
        return f"{centre:.1f}"
    return f"{centre:.1f} [{low:.1f}, {high:.1f}]"


def _morphica_display(table: pd.DataFrame) -> pd.DataFrame:
    """The comparison table as a reader sees it: one cell per quantity with its interval."""
    rows = []
    for row in table.sort_values(["label", "destroyed"]).itertuples(index=False):
        has_published = row.published_rmst == row.published_rmst  # NaN without a published row
        inside = {True: "yes", False: "no"}.get(row.within_ci, "too few cases" if has_published else "")
        ratio = "" if not np.isfinite(row.over_limit_low) else (
            f"{row.over_limit_low:.1f}" + ("" if not np.isfinite(row.over_limit_high) or
                                           abs(row.over_limit_high - row.over_limit_low) < 0.05
                                           else f"-{row.over_limit_high:.1f}"))
        rows.append({
            "method": method_label(str(row.label)), "D": int(row.destroyed), "cases": int(row.cases),
            "RMST [95% CI]": _interval_text(row.rmst, row.rmst_low, row.rmst_high),
            "median": "" if not np.isfinite(row.median) else f"{row.median:.0f}", "failures": row.failures,
            "published RMST [95% CI]": _interval_text(row.published_rmst, row.published_low, row.published_high),
            "published median": "" if not np.isfinite(row.published_median) else f"{row.published_median:.0f}",
            "published failures": row.published_failures or "", "inside CI": inside,
            "limit (steps)": "" if not np.isfinite(row.limit_low) else f"{row.limit_low:.1f}-{row.limit_high:.1f}",
            "RMST / limit": ratio,
        })
    return pd.DataFrame(rows)


def morphica_context(ok: Sequence[Mapping[str, Any]], **_: Any) -> dict[str, Any]:
    """The "Against MORPHICA's N = 1,000 table" section (issue 28): figure, tables, notes, from the
    store's ok records (the section's context builder,
    :attr:`validation.experiments.base.ReportSection.context`)."""
    from reports import morphica_figures
    from reports.page import display_table, section_image

    context: dict[str, Any] = {"table": None, "limits": None, "best": None, "image": None, "width_pct": 100.0,
                               "notes": [], "error": None}
    try:
        table = morphica_comparison(ok)
        limits = limit_summary(ok)
        if not table.empty:
            context["table"] = display_table(_morphica_display(table))
            context["notes"] = reproduction_notes(table)
            best = best_over_limit(table)
            best["best_label"] = [method_label(str(v)) for v in best["best_label"]]
            context["best"] = display_table(best)
        if not limits.empty:
            context["limits"] = display_table(limits)
        context.update(section_image(morphica_figures.morphica_figure(table, limits)))
    except Exception as exc:  # noqa: BLE001 - shown in the report, as a figure's error is
        context["error"] = f"{type(exc).__name__}: {exc}"
    return context
