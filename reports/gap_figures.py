"""The optimality-gap study's figure (ours, the report's Optimality gaps section), drawn from the
stored records of ``gaps``: each planner's J_s against the best certified lower bound.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from reports.evidence import counted
from reports.records import number, read_rows
from reports.styles import TICK_STYLE, format_value, method_label, method_order, new_figure
from reports.figure_spec import FigureSpec

__all__ = [
    "FIGURE_GAPS",
    "figure_gaps",
    "measure_gaps",
]


def _gap_rows(records: Iterable[Mapping[str, Any]]) -> list[Any]:
    """Every planner's row of every stored gap-study instance."""
    return [entry for row in read_rows(records, "gaps") for entry in row.record.rows]


def figure_gaps(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Optimality gaps (ours): per planner, the ratio of its J_s [m] to the best certified lower
    bound (left) and its gap to the best known plan (right), over the stored instances. Plans
    that are not connected have no ratio; their count is written under each box."""
    rows = _gap_rows(records)
    if not rows:
        return None
    planners = method_order({r.planner for r in rows})
    figure, axes = new_figure(1, 2, width=9.6, height=3.8)
    for ax, field, ylabel in zip(axes[0], ("ratio_to_bound", "gap_to_best"), (r"$J_s$ / certified lower bound", "gap to best known plan [%]")):
        data, missing = [], []
        for planner in planners:
            values = [number(getattr(r, field)) for r in rows if r.planner == planner]
            finite = [v for v in values if v is not None]
            if field == "gap_to_best":
                finite = [100.0 * v for v in finite]
            data.append(finite if finite else [np.nan])
            missing.append(len(values) - len(finite))
        ax.boxplot(data, showmeans=True, meanprops={"marker": "D", "markerfacecolor": "white", "markeredgecolor": "black"})
        labels = [f"{method_label(p)}\n({m} n/a)" if m else method_label(p) for p, m in zip(planners, missing)]
        ax.set_xticks(range(1, len(planners) + 1), labels, **{**TICK_STYLE, "fontsize": 7})
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3, axis="y")
        if field == "ratio_to_bound":
            ax.axhline(1.0, color="0.3", linestyle=":", linewidth=1)
    return figure


def measure_gaps(records: Iterable[Mapping[str, Any]]) -> str:
    """One line: median ratio to the bound per planner and who found the best known plans."""
    rows = _gap_rows(records)
    if not rows:
        return "No records."
    planners = method_order({r.planner for r in rows})
    medians = []
    for planner in planners:
        values = [number(r.ratio_to_bound) for r in rows if r.planner == planner]
        finite = [v for v in values if v is not None]
        medians.append(f"{method_label(planner)} {format_value(float(np.median(finite))) if finite else 'n/a'}")
    best_by: dict[str, int] = defaultdict(int)
    instances = 0
    for row in read_rows(records, "gaps"):
        if row.record.rows:
            instances += 1
            best_by[str(row.record.rows[0].best_known_by)] += 1
    best = ", ".join(f"{method_label(p)} {c}" for p, c in sorted(best_by.items(), key=lambda item: -item[1]))
    return (f"Median J_s / bound: {', '.join(medians)}; best known plan of the {counted(instances, 'instance')} found "
            f"by: {best}.")


FIGURE_GAPS = FigureSpec("gap-study", "Gap study (ours)", "Optimality gaps against certified bounds", ("gaps",), "gaps", figure_gaps, measure_gaps,
    "Per planner, over the stored instances: J_s [m] divided by the best certified lower bound (>= 1 for any "
    "connected plan), and the gap to the best known plan. Plans that are not connected have no ratio (n/a).")
