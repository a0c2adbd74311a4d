"""The report's scale section (issue 13): the one-off path's time against the swarm size.

The records are :class:`validation.experiments.scale.Record` (experiment ``"scale"``): one per
swarm size n, destroyed share and seed. The figure plots, per share, the median over the seeds of
each stage's wall time against n on log-log axes; a straight line of slope s is growth as n^s,
and dotted guides of slope 1 and 2 start from the smallest size's total. The table
(:func:`scale_table`) gives the medians, the log-log slope between consecutive sizes, the plan's
gap and the improvement heuristic's gap within its budget.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter, NullLocator

from reports.figure_spec import FigureSpec
from reports.records import read_rows
from reports.styles import new_figure

__all__ = ["STAGES", "scale_medians", "scale_sizes", "scale_table", "scale_context", "figure_scale", "measure_scale",
           "SCALE_FIGURE"]

#: Stage field of the record -> its name in the figure and table.
STAGES: dict[str, str] = {
    "generate_s": "generate",
    "bound_s": "bound",
    "plan_s": "mst-socp plan",
    "verify_s": "verify",
    "heuristic_s": "heuristic (budget)",
}

_STYLE = {"generate_s": ("#1f77b4", "o"), "bound_s": ("#2ca02c", "s"), "plan_s": ("#000000", "D"),
          "verify_s": ("#9467bd", "^"), "heuristic_s": ("#d62728", "v")}


def scale_medians(records: Iterable[Mapping[str, Any]]) -> dict[float, list[dict[str, Any]]]:
    """destroyed share -> rows by increasing n: the seeds' medians of every stage and gap."""
    groups: dict[tuple[float, int], list[Any]] = {}
    for row in read_rows(records, "scale"):
        groups.setdefault((row.record.destroyed_fraction, row.record.n_uavs), []).append(row.record)
    out: dict[float, list[dict[str, Any]]] = {}
    for (fraction, n), found in sorted(groups.items()):
        plan_gaps = [r.plan_gap if r.plan_gap is not None else math.inf for r in found]
        out.setdefault(fraction, []).append(
            {
                "n": n,
                "remaining": found[0].remaining,
                "seeds": len(found),
                **{stage: statistics.median(getattr(r, stage) for r in found) for stage in STAGES},
                "plan_gap": statistics.median(plan_gaps),
                "heuristic_gap": statistics.median(r.heuristic_gap for r in found),
                "heuristic_budget_s": max(r.heuristic_time_limit_s for r in found),
                "stopped_by": ", ".join(sorted({r.heuristic_stopped_by.replace("_", " ") for r in found})),  # "time limit"
                "all_connected": all(r.plan_connected and r.verified_connected and r.heuristic_connected for r in found),
            }
        )
    return out


def scale_sizes(records: Iterable[Mapping[str, Any]]) -> str:
    """The swarm sizes the stored scale records cover, for the section's text: ``"200 to 2,000
    UAVs"`` (``"200 UAVs"`` for one size, ``""`` for none).

    Parameters
    ----------
    records : iterable of dict
        Store records; those of the experiment "scale" count.

    Returns
    -------
    str

    Examples
    --------
    >>> scale_sizes([])
    ''
    """
    sizes = sorted({row.record.n_uavs for row in read_rows(records, "scale")})
    if not sizes:
        return ""
    return f"{sizes[0]:,} UAVs" if len(sizes) == 1 else f"{sizes[0]:,} to {sizes[-1]:,} UAVs"


def _slope(previous: Mapping[str, Any] | None, row: Mapping[str, Any], stage: str) -> float | None:
    if previous is None or previous[stage] <= 0 or row[stage] <= 0:
        return None
    return math.log(row[stage] / previous[stage]) / math.log(row["n"] / previous["n"])


def scale_table(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """One row per destroyed share and size: median seconds per stage, the log-log slope of the
    plan's time from the previous size, the gaps (as fractions) and why the heuristic stopped
    (with "NOT ALL CONNECTED" when a plan of the row failed the re-check)."""
    rows = []
    for fraction, by_size in scale_medians(records).items():
        previous = None
        for row in by_size:
            plan_slope = _slope(previous, row, "plan_s")
            rows.append(
                {
                    "destroyed": f"{fraction:.0%}",
                    "n": row["n"],
                    "remaining": row["remaining"],
                    "seeds": row["seeds"],
                    **{f"{name} [s]": row[stage] for stage, name in STAGES.items()},
                    "plan slope": plan_slope,
                    "plan gap": row["plan_gap"],
                    "heuristic gap": row["heuristic_gap"],
                    "heuristic stopped by": row["stopped_by"] + ("" if row["all_connected"] else "; NOT ALL CONNECTED"),
                }
            )
            previous = row
    return pd.DataFrame(rows)


def figure_scale(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Median time of each stage against n, log-log, one panel per destroyed share (module doc)."""
    medians = scale_medians(records)
    if not medians:
        return None
    figure, axes = new_figure(1, len(medians), width=4.4 * len(medians) + 0.6, height=4.0)
    for ax, (fraction, by_size) in zip(axes[0], medians.items()):
        sizes = [row["n"] for row in by_size]
        for stage, name in STAGES.items():
            colour, marker = _STYLE[stage]
            times = [max(row[stage], 1e-4) for row in by_size]
            ax.plot(sizes, times, color=colour, marker=marker, linewidth=1.4, markersize=4, label=name)
        if len(sizes) > 1:
            base = sum(by_size[0][stage] for stage in ("generate_s", "bound_s", "plan_s", "verify_s"))
            for power, style in ((1, ":"), (2, "--")):
                ax.plot(sizes, [base * (n / sizes[0]) ** power for n in sizes], color="#999999", linestyle=style,
                        linewidth=0.9, label=f"slope {power}")
        budget = max(row["heuristic_budget_s"] for row in by_size)
        ax.axhline(budget, color="#d62728", linestyle="-.", linewidth=0.8, alpha=0.6)
        ax.set_xscale("log")
        ax.set_yscale("log")
        # Ticks at the sizes run, in plain numbers: the log axis' own minor labels (2x10^2,
        # 3x10^2, ...) collide over a decade or less.
        ax.set_xticks(sizes, [f"{n:,}" for n in sizes])
        ax.xaxis.set_minor_locator(NullLocator())
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("UAVs in the swarm, n")
        ax.set_ylabel("median wall time [s]")
        ax.set_title(f"{fraction:.0%} destroyed", fontsize=10)
        ax.grid(alpha=0.3, which="both")
    # One legend below the panels: inside one it covers the guides' and the stages' first points.
    handles, labels = axes[0][0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 4), fontsize=7, frameon=False)
    return figure


def measure_scale(records: Iterable[Mapping[str, Any]]) -> str:
    """One line: at the largest size of each share, the stages' medians and the gaps."""
    medians = scale_medians(records)
    if not medians:
        return "No scale records stored."
    parts = []
    for fraction, by_size in medians.items():
        row = by_size[-1]
        slope = _slope(by_size[-2] if len(by_size) > 1 else None, row, "plan_s")
        parts.append(
            f"n = {row['n']:,} with {fraction:.0%} destroyed ({row['remaining']:,} left, {row['seeds']} seed(s)): "
            + ", ".join(f"{name} {row[stage]:.3g} s" for stage, name in STAGES.items())
            + (f"; plan time slope {slope:.2f} from n = {by_size[-2]['n']:,}" if slope is not None else "")
            + f"; plan gap {row['plan_gap']:.1%}, heuristic gap {row['heuristic_gap']:.1%} ({row['stopped_by']})"
            + ("" if row["all_connected"] else "; SOME PLANS NOT CONNECTED")
        )
    return "; ".join(parts) + "."


SCALE_FIGURE = FigureSpec(
    "scale-times", "Scale (ours)", "The one-off path's time against the swarm size", ("scale",), "scale", figure_scale,
    measure_scale,
    "Median wall time over the seeds of each stage of the one-off path against the swarm size n (log-log), for half and "
    "nine tenths of the swarm destroyed: drawing the connected swarm at the paper's density, the certified bounds, the "
    "mst-socp plan (its own bound, the tree SOCP and the re-check), the plan check, and the improvement heuristic, "
    "which stops at its budget (dash-dotted line). Dotted and dashed grey lines have slopes 1 and 2 (linear and "
    "quadratic growth). Times were measured inside campaign workers, with whatever else the machine ran; "
    "benchmarks/bench_scale.py measures them in fresh processes with their peak memory.",
)


def scale_context(ok: Sequence[Mapping[str, Any]], *, failed: Sequence[Mapping[str, Any]], specs: Mapping[str, Any],
                  store_path: str, chosen: Sequence[str] | None, **_: Any) -> dict[str, Any]:
    """The "Scale" section: the one-off path's time against n and its table (issue 13), from the
    store's records (the section's context builder,
    :attr:`validation.experiments.base.ReportSection.context`)."""
    from reports.page import display_table, figure_entry

    if chosen is not None and "scale" not in chosen:
        return {"figure": None, "table": None, "error": None, "sizes": ""}
    try:
        table, error, sizes = display_table(scale_table(ok)), None, scale_sizes(ok)
    except Exception as exc:  # noqa: BLE001 - shown in the report
        table, error, sizes = None, f"{type(exc).__name__}: {exc}", ""
    figure = figure_entry(SCALE_FIGURE, ok, failed, specs, store_path)
    return {"figure": figure, "table": table, "error": error, "sizes": sizes}
