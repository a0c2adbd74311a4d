"""Fig. 17 (the report's Timings section), drawn from the stored records of ``fig11`` and
``fig15_16``: every method's on-line execution time per step.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from reports.records import number, read_rows
from reports.styles import (
    REFERENCE_METHODS,
    TICK_STYLE,
    format_value,
    method_colour,
    method_label,
    method_order,
    new_figure,
    plot_label,
    split_label,
)
from reports.general_figures import general_rows
from reports.figure_spec import FigureSpec

__all__ = [
    "FIGURE_17",
    "figure_17",
    "measure_17",
]


def _online_times(records: Iterable[Mapping[str, Any]]) -> dict[str, list[float]]:
    records = list(records or ())
    out: dict[str, list[float]] = defaultdict(list)
    for row in read_rows(records, "fig11"):
        value = number(row.record.online_time_per_step_s)
        if value is not None:
            out[row.record.label].append(value)
    for row in general_rows(records):
        method = row.record.label
        value = number(row.record.online_time_per_step_s)
        if split_label(method)[0] in ("crmgcm", "crmgcm-glob") and value is not None:
            out[method].append(value)  # the paper's Fig. 17 notes their time equals CR-MGC's
    return out


def figure_17(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Fig. 17: mean on-line execution time per time step of each method (log scale; whiskers
    from the smallest to the largest run). One-off UED runs of Fig. 11; CR-MGCM and CR-MGCM_glob
    from the general-UED runs."""
    times = _online_times(records)
    if not times:
        return None
    methods = method_order(times)
    figure, axes = new_figure(width=min(9.6, 3.0 + 0.45 * len(methods)), height=3.8)
    ax = axes[0, 0]
    means = [float(np.mean(times[m])) for m in methods]
    lows = [m - min(times[name]) for m, name in zip(means, methods)]
    highs = [max(times[name]) - m for m, name in zip(means, methods)]
    bars = ax.bar(range(len(methods)), means, color=[method_colour(m, i) for i, m in enumerate(methods)],
                  yerr=[lows, highs], capsize=3, ecolor="0.3")
    for bar, method in zip(bars, methods):
        if method in REFERENCE_METHODS:
            bar.set_hatch("//")
            bar.set_alpha(0.6)
    ax.set_xticks(range(len(methods)), [plot_label(m) for m in methods], **TICK_STYLE)
    ax.set_yscale("log")
    ax.set_ylabel("on-line time per step [s]")
    # Major gridlines only, light and behind the bars: minor log gridlines stripe the bars.
    ax.set_axisbelow(True)
    ax.grid(alpha=0.25, axis="y", which="major", linewidth=0.6)
    return figure


def measure_17(records: Iterable[Mapping[str, Any]]) -> str:
    """One line: mean on-line time per step per method and CR-MGC's ratio to the others."""
    times = _online_times(records)
    if not times:
        return "No records."
    means = {m: float(np.mean(v)) for m, v in times.items()}
    text = "Mean on-line time per step: " + ", ".join(f"{method_label(m)} {format_value(means[m])} s" for m in method_order(means))
    if "crmgc" in means and means["crmgc"] > 0:
        ratios = [f"{method_label(m)} x{means[m] / means['crmgc']:.2g}" for m in method_order(means) if m != "crmgc"]
        text += "; relative to CR-MGC: " + ", ".join(ratios)
    return text + "."


FIGURE_17 = FigureSpec("fig17", "Fig. 17", "On-line execution time per step", ("fig11", "fig15_16"), "fig11", figure_17, measure_17,
    "Mean on-line time per time step (log scale; whiskers: min-max) from the one-off runs of Fig. 11; CR-MGCM and "
    "CR-MGCM_glob from the general-UED runs, each method under each of its settings. Hatched: our reference "
    "methods. Times are of this machine.")
