"""Summary statistics as solver benchmarks state them (issue 19), as pandas DataFrames.

Per method of the gap study (``gaps``) or the one-off sweep (``fig11``), over the instances of
:func:`reports.benchmark_figures.benchmark_instances` (the figures' own reading, so a table and
its profile always agree):

* the shifted geometric mean of the time to the plan, ``exp(mean(log(t + s))) - s`` with the
  shift s = :data:`SGM_SHIFT_S`, a run stopped by its time limit scored at the limit
  (:func:`reports.statistics.shifted_geometric_mean`); runs without a time (a controller keeps
  no plan; a planner that raised) are left out of it;
* the counts of plans proven optimal (J_s within :data:`solvers.result.OPTIMALITY_GAP` of the
  instance's best certified lower bound, in the relative gap (J_s - LB) / LB of
  :func:`solvers.result.relative_gap`), within 1% and within 5% of it, each k/n over the
  instances with a Wilson 95% interval (:func:`reports.statistics.wilson_interval`); a plan
  that is not connected, or a missing record, is never within.

:func:`anytime_table` gives the MISOCP's anytime figures per gap-study instance (primal
integral, primal-dual integral, first plan, closing time; definitions in
:mod:`reports.benchmark_figures`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import pandas as pd

from reports.benchmark_figures import anytime_curves, benchmark_instances
from reports.styles import method_label, method_order
from reports.statistics import shifted_geometric_mean, wilson_interval
from solvers.result import OPTIMALITY_GAP, relative_gap

__all__ = ["SGM_SHIFT_S", "GAP_LEVELS", "benchmark_summary", "benchmark_summary_text", "anytime_table"]

#: The shift [s] of the shifted geometric mean of times: the plans take from milliseconds (CEN)
#: to the MISOCP's limit, and 1 s keeps the fast ones from deciding the mean by their noise.
SGM_SHIFT_S = 1.0
#: The gap levels counted: (column, relative gap to the certified bound at most, display name).
GAP_LEVELS: tuple[tuple[str, float, str], ...] = (
    ("optimal", OPTIMALITY_GAP, "proven optimal"),
    ("within_1pct", 0.01, "within 1% of the bound"),
    ("within_5pct", 0.05, "within 5% of the bound"),
)


def benchmark_summary(records: Iterable[Mapping[str, Any]], experiment: str) -> pd.DataFrame:
    """Per method: instances, connected plans, timeouts, the shifted geometric mean of time and
    the counts within each of :data:`GAP_LEVELS` with their Wilson 95% intervals.

    Parameters
    ----------
    records : iterable of dict
        Store records.
    experiment : {"gaps", "fig11"}

    Returns
    -------
    pandas.DataFrame
        Columns ``method, instances, connected, timeouts, timed_runs, sgm_time_s`` and, per
        level, ``LEVEL, LEVEL_low, LEVEL_high`` (count and interval of the share); methods in
        the figures' order. Empty without records.
    """
    instances = benchmark_instances(records, experiment)
    if not instances:
        return pd.DataFrame()
    methods = method_order({name for entries in instances.values() for name in entries})
    n = len(instances)
    out = []
    for method in methods:
        entries = [entries[method] for entries in instances.values() if method in entries]
        times = [e.time_s for e in entries if e.time_s is not None]
        limits = {e.time_limit_s for e in entries if e.time_limit_s is not None}
        row: dict[str, Any] = {
            "method": method,
            "instances": n,
            "connected": sum(e.J_s_m is not None for e in entries),
            "timeouts": sum(e.timed_out for e in entries),
            "timed_runs": len(times),
            # Timeouts are already scored at their limit (BenchmarkEntry.time_s); the cap also
            # scores any time past the limit at it.
            "sgm_time_s": shifted_geometric_mean(times, SGM_SHIFT_S, cap=max(limits) if limits else None) if times else math.nan,
        }
        gaps = [relative_gap(e.J_s_m, e.lower_bound_m) if e.J_s_m is not None and e.lower_bound_m is not None else math.inf for e in entries]
        for column, level, _ in GAP_LEVELS:
            count = sum(gap <= level for gap in gaps)
            low, high = wilson_interval(count, n)
            row.update({column: count, f"{column}_low": low, f"{column}_high": high})
        out.append(row)
    return pd.DataFrame(out)


def _count_text(count: int, n: int, low: float, high: float) -> str:
    return f"{count}/{n} [{100 * low:.0f}, {100 * high:.0f}%]"


def benchmark_summary_text(frame: pd.DataFrame) -> pd.DataFrame:
    """:func:`benchmark_summary` for display: methods named, counts as ``"k/n [low, high%]"``.

    Examples
    --------
    >>> frame = pd.DataFrame([{"method": "cen", "instances": 4, "connected": 4, "timeouts": 0, "timed_runs": 4,
    ...                        "sgm_time_s": 0.01, "optimal": 0, "optimal_low": 0.0, "optimal_high": 0.49,
    ...                        "within_1pct": 1, "within_1pct_low": 0.05, "within_1pct_high": 0.7,
    ...                        "within_5pct": 4, "within_5pct_low": 0.51, "within_5pct_high": 1.0}])
    >>> benchmark_summary_text(frame).iloc[0, 5:].tolist()
    ['0/4 [0, 49%]', '1/4 [5, 70%]', '4/4 [51, 100%]']
    """
    if frame.empty:
        return frame
    out = pd.DataFrame({
        "method": [method_label(m) for m in frame["method"]],
        "instances": frame["instances"],
        "connected plans": frame["connected"],
        "time limit hit": frame["timeouts"],
        f"shifted geometric mean of time [s] (shift {SGM_SHIFT_S:g} s)": frame["sgm_time_s"],
    })
    for column, _, name in GAP_LEVELS:
        out[name + " (Wilson 95%)"] = [
            _count_text(int(k), int(n), low, high)
            for k, n, low, high in zip(frame[column], frame["instances"], frame[f"{column}_low"], frame[f"{column}_high"])
        ]
    return out


def anytime_table(records: Iterable[Mapping[str, Any]], planner: str = "misocp") -> pd.DataFrame:
    """Per gap-study instance, the anytime figures of ``planner``'s solve.

    Returns
    -------
    pandas.DataFrame
        ``destroyed, seed, status, first_plan_s`` (the first event), ``within_1pct_s`` and
        ``closed_s`` (first time with g <= 1% and g <= OPTIMALITY_GAP; NaN when never),
        ``final_gap``, ``primal_integral_s``, ``gap_integral_s`` and ``horizon_s`` (T).
    """
    rows = []
    for curve in anytime_curves(records, planner):
        within = curve.first_time_within(0.01)
        closed = curve.first_time_within(OPTIMALITY_GAP)
        rows.append({
            "destroyed": curve.destroyed,
            "seed": curve.seed,
            "status": curve.status,
            "first_plan_s": float(curve.times[0]),
            "within_1pct_s": math.nan if within is None else within,
            "closed_s": math.nan if closed is None else closed,
            "final_gap": float(curve.gap[-1]),
            "primal_integral_s": curve.primal_integral,
            "gap_integral_s": curve.gap_integral,
            "horizon_s": curve.horizon_s,
        })
    return pd.DataFrame(rows)
