"""The table of "Against the MDSG logs": the toolkit's steps to reconnect beside the logged ones.

Reads only stored records of the ``mdsg`` experiment (:mod:`validation.experiments.mdsg_logs`),
each of which carries the logs' step of its own case and the logs' mean over all their cases.
Per label and destroyed count it gives

* the capped mean in the logs' convention (a run that never reconnected counts as 499) for the
  toolkit and for the logs on the same cases (the logged steps of the cases the toolkit ran,
  matched by case index), and the logs' mean over all their cases;
* the censored view of both: failures k/n, the restricted mean up to 499 (which equals the
  capped mean when every unhealed run is censored at the horizon) and the Kaplan-Meier median;
* the toolkit's median J_s / certified lower bound over the healed runs (one-off J_s applies:
  every case is one destruction at t = 0).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from reports.statistics import capped_mean, median_iqr, restricted_mean

__all__ = ["LOG_CAP", "mdsg_comparison", "largest_differences", "comparison_note", "mdsg_context"]

#: The logs' value for a run that never reconnected (the last step of a 500-step run).
LOG_CAP = 499


def _records(records: Sequence[Mapping[str, Any]]) -> list[Any]:
    from validation.experiments.mdsg_logs import Record

    return [Record.from_dict(r["metrics"]) for r in records if r.get("experiment") == "mdsg" and r.get("status", "ok") == "ok"]


def mdsg_comparison(records: Sequence[Mapping[str, Any]]) -> pd.DataFrame:
    """One row per label x destroyed count with the toolkit's and the logs' numbers.

    Parameters
    ----------
    records : sequence of mapping
        Stored records (``ResultStore.records``); those of other experiments are ignored.

    Returns
    -------
    DataFrame
        Columns: label, log_method, destroyed, cases, toolkit_capped_mean, logs_capped_mean
        (same cases), logs_mean_all, difference (toolkit - logs, same cases), toolkit_failures,
        logs_failures, toolkit_rmst, logs_rmst, toolkit_km_median, logs_km_median,
        median_ratio_to_bound. Empty when there are no records.
    """
    grouped: dict[tuple[str, int], list[Any]] = defaultdict(list)
    for record in _records(records):
        grouped[(record.label, record.destroyed)].append(record)
    if not grouped:
        return pd.DataFrame()
    rows = []
    for (label, destroyed), items in sorted(grouped.items(), key=lambda item: (item[0][0], item[0][1])):
        items.sort(key=lambda r: r.case)
        log_method = items[0].log_method
        ours_t = [r.logged_steps for r in items]
        ours_h = [r.healed for r in items]
        theirs_t = [r.log_steps_same_case for r in items if r.log_steps_same_case is not None]
        theirs_h = [t < LOG_CAP for t in theirs_t]
        ratios = [r.J_s_m / r.lower_bound_m for r in items
                  if r.healed and r.J_s_m is not None and r.lower_bound_m > 0]
        ours_median = median_iqr(ours_t, ours_h, LOG_CAP)[0]
        theirs_median = median_iqr(theirs_t, theirs_h, LOG_CAP)[0] if theirs_t else None
        ours_mean = capped_mean(ours_t, ours_h, LOG_CAP)
        theirs_mean = capped_mean(theirs_t, theirs_h, LOG_CAP) if theirs_t else math.nan
        rows.append({
            "label": label,
            "log_method": log_method,
            "destroyed": destroyed,
            "cases": len(items),
            "toolkit_capped_mean": ours_mean,
            "logs_capped_mean": theirs_mean,
            "logs_mean_all": next((r.log_mean_all_cases for r in items if r.log_mean_all_cases is not None), math.nan),
            "difference": ours_mean - theirs_mean,
            "toolkit_failures": f"{len(ours_h) - sum(ours_h)}/{len(ours_h)}",
            "logs_failures": f"{len(theirs_h) - sum(theirs_h)}/{len(theirs_h)}",
            "toolkit_rmst": restricted_mean(ours_t, ours_h, LOG_CAP),
            "logs_rmst": restricted_mean(theirs_t, theirs_h, LOG_CAP) if theirs_t else math.nan,
            "toolkit_km_median": math.nan if ours_median is None else ours_median,
            "logs_km_median": math.nan if theirs_median is None else theirs_median,
            "median_ratio_to_bound": float(np.median(ratios)) if ratios else math.nan,
        })
    return pd.DataFrame(rows)


#: Why a toolkit method may differ from the logged one (used by :func:`comparison_note`).
LIKELY_REASONS: dict[str, str] = {
    "CR-MGC": "the logs ran the MDSG authors' own re-implementation (8 layers of width 500, no meta-learned start); "
              "the toolkit's settings and its GCO fallback differ",
    "HERO": "the logs' HERO blends 0.2 CEN into it and flies it on the 2-D swarm; the toolkit's variant is the seed paper's",
    "SIDR": "the logs' SIDR is the MDSG authors' 2-D version; the toolkit's default is the seed paper's published variant",
    "CEN": "identical rule; differences come from the stop and landing conventions",
    "GCN_2017": "the logs' GCN-2017 trains with their settings on the 2-D positions",
    "MDSG-GC": "the logs start from a pre-trained network (a pickle the toolkit does not load); "
               "the toolkit trains 50 steps from a seeded random start and falls back to a shrink plan",
    "MDSG-APF": "same field and k selection; only the neighbourhood-level guard differs",
    "DEMD": "the logs train k = 4..8 for up to 1000 steps each; the toolkit's default trains k = 4 for up to 300",
}


def largest_differences(table: pd.DataFrame, *, threshold: float = 0.25) -> pd.DataFrame:
    """Rows where the toolkit's capped mean differs from the logs' (same cases) by more than
    ``threshold`` (relative) and at least 10 steps, with the relative difference."""
    if table.empty:
        return table
    frame = table.copy()
    frame["relative"] = frame["difference"] / frame["logs_capped_mean"].where(frame["logs_capped_mean"] > 0)
    keep = (frame["relative"].abs() > threshold) & (frame["difference"].abs() >= 10)
    return frame[keep].sort_values("difference", key=lambda s: -s.abs())


def comparison_note(table: pd.DataFrame) -> list[str]:
    """Sentences for the report: per label, the mean difference over the counts and, where it
    is large, the likely reason."""
    if table.empty:
        return []
    from reports.evidence import counted

    lines = []
    for label, frame in table.groupby("label", sort=True):
        method = frame["log_method"].iloc[0]
        difference = float(frame["difference"].mean())
        theirs = float(frame["logs_capped_mean"].mean())
        relative = difference / theirs if theirs > 0 else math.nan
        text = (f"{label}: toolkit {frame['toolkit_capped_mean'].mean():.1f} steps against {theirs:.1f} logged on the same "
                f"cases ({difference:+.1f} steps, {100 * relative:+.0f}%) "
                + (f"over {counted(len(frame), 'destroyed count')}" if len(frame) != 1
                   else f"at {int(frame['destroyed'].iloc[0])} destroyed"))
        if abs(difference) >= 10 and abs(relative) > 0.25:
            text += f"; likely reason: {LIKELY_REASONS.get(method, 'unknown')}"
        lines.append(text + ".")
    return lines


def mdsg_context(ok: Sequence[Mapping[str, Any]], **_: Any) -> dict[str, Any]:
    """The "Against the MDSG logs" section (issue 15): its figure, table and notes, from the store's
    ok records (the section's context builder, :attr:`validation.experiments.base.ReportSection.context`)."""
    from reports import mdsg_figures
    from reports.page import display_table, label_methods, section_image
    from validation.experiments.mdsg_logs import inconsistent_log_rows, logs_provenance

    context: dict[str, Any] = {"provenance": logs_provenance(), "table": None, "image": None, "width_pct": 100.0,
                               "notes": [], "error": None, "inconsistent": inconsistent_log_rows()}
    try:
        table = mdsg_comparison(ok)
        if not table.empty:
            shown = label_methods(table.drop(columns=["log_method"]), "label")
            context["table"] = display_table(shown)
            context["notes"] = comparison_note(table)
            context.update(section_image(mdsg_figures.mdsg_figure(table)))
    except Exception as exc:  # noqa: BLE001 - shown in the report, as a figure's error is
        context["error"] = f"{type(exc).__name__}: {exc}"
    return context
