"""Fig. 11, drawn from the stored records of ``fig11``: J_s versus the number of destroyed UAVs, in
steps (censored at the horizon) and in metres, one line per method label.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import ScalarFormatter, SymmetricalLogLocator

from reports.censoring import js_censored
from reports.evidence import counted
from reports.records import Row, js_steps, number, read_rows
from reports.statistics import CensoredSummary, bootstrap_interval
from reports.styles import (
    FIELD_METHODS,
    REFERENCE_METHODS,
    format_value,
    method_label,
    method_line,
    method_order,
    new_figure,
    plot_label,
    relative_change,
    split_label,
)
from reports.figure_spec import FigureSpec
from usnet_opt.params import DEFAULT_HORIZON_STEPS

__all__ = [
    "FIGURE_11",
    "figure_11",
    "measure_11",
]


def _fig11_table(rows: Sequence[Row]) -> dict[str, dict[int, list[Row]]]:
    table: dict[str, dict[int, list[Row]]] = defaultdict(lambda: defaultdict(list))
    for row in rows:
        table[row.record.label][row.record.destroyed].append(row)
    return table


def _js_summaries(rows: Sequence[Row]) -> dict[str, dict[int, CensoredSummary]]:
    return {method: {k: js_censored(row.record for row in by_k[k]) for k in by_k}
            for method, by_k in _fig11_table(rows).items()}


def _dodge(counts: Sequence[int], index: int, total: int) -> np.ndarray:
    """x positions of method ``index`` of ``total``, shifted apart so intervals do not overlap."""
    span = (max(counts) - min(counts)) if len(counts) > 1 else 0
    step = 0.006 * max(span, 60)
    return np.asarray(counts, dtype=float) + (index - (total - 1) / 2) * step


def _interval_errors(centres: Sequence[float], intervals: Sequence[tuple[float, float]]) -> np.ndarray:
    """Error-bar lengths below and above from (low, high); 0 where the interval is undefined."""
    low = [c - lo if math.isfinite(lo) else 0.0 for c, (lo, _) in zip(centres, intervals)]
    high = [hi - c if math.isfinite(hi) else 0.0 for c, (_, hi) in zip(centres, intervals)]
    return np.maximum(np.asarray([low, high], dtype=float), 0.0)


def figure_11(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Fig. 11: J_s versus the number of destroyed UAVs per method, with 95% intervals.

    Left, J_s in time steps: the restricted mean up to the horizon T (runs that did not heal are
    censored at T) with its percentile-bootstrap 95% interval; a hollow marker says some runs did
    not heal (their k/n is in :func:`reports.tables.js_censored_table`; text on the plot would
    cover the curves). Right, J_s in metres (the largest displacement at the moment of
    connection): the mean over healed runs with its bootstrap 95% interval. Methods are shifted
    slightly apart on the x axis so their intervals do not cover each other. GCO and MST-SOCP
    are ours, drawn dashed as reference lines.
    """
    rows = read_rows(records, "fig11")
    table = _fig11_table(rows)
    if not table:
        return None
    summaries = _js_summaries(rows)
    figure, axes = new_figure(1, 2, width=9.6, height=4.3)
    ax_steps, ax_m = axes[0]
    plotted: list[float] = []
    methods = method_order(table)
    for index, method in enumerate(methods):
        counts = sorted(table[method])
        x = _dodge(counts, index, len(methods))
        reference = method in REFERENCE_METHODS
        style = {**method_line(method, index), "markersize": 3, "linewidth": 1.2 if reference else 1.6}
        label = plot_label(method) + (" (reference)" if reference else "")
        chosen = [summaries[method][k] for k in counts]
        means = [s.restricted_mean for s in chosen]
        intervals = [s.restricted_mean_interval for s in chosen]
        plotted.extend([*means, *(v for i in intervals for v in i if math.isfinite(v))])
        ax_steps.plot(x, means, label=label, **style)
        ax_steps.errorbar(x, means, yerr=_interval_errors(means, intervals), fmt="none", ecolor=style["color"],
                          elinewidth=0.9, capsize=2, alpha=0.8)
        # A point with runs not healed is drawn hollow; its k/n is in the censored table, not on
        # the plot, where methods sit close together and any text would cover a curve.
        censored = [i for i, summary in enumerate(chosen) if summary.failures]
        if censored:
            ax_steps.plot(x[censored], [means[i] for i in censored], linestyle="none", marker=style.get("marker") or "o",
                          markersize=5, markerfacecolor="white", markeredgecolor=style["color"], markeredgewidth=1.1,
                          label="_nolegend_")
        metres = [[v for v in (number(row.record.J_s_m) for row in table[method][k]) if v is not None]
                  for k in counts]
        m_mean = [float(np.mean(m)) if m else np.nan for m in metres]
        m_ci = [bootstrap_interval(m, np.mean, seed=0) if m else (np.nan, np.nan) for m in metres]
        ax_m.plot(x, m_mean, label=label, **style)
        ax_m.errorbar(x, m_mean, yerr=_interval_errors(m_mean, m_ci), fmt="none", ecolor=style["color"],
                      elinewidth=0.9, capsize=2, alpha=0.8)
    horizons = {s.horizon for by_k in summaries.values() for s in by_k.values() if s.failures}
    for horizon in sorted(horizons):  # the restriction: no mean can exceed T; named in the legend, off the curves
        ax_steps.axhline(horizon, color="0.35", linestyle=":", linewidth=1, label=f"T = {horizon:g} (means restricted to T)")
    if horizons:
        ax_steps.plot([], [], linestyle="none", marker="o", markerfacecolor="white", markeredgecolor="0.35",
                      label="hollow: some runs not healed (k/n in the table)")
    if plotted:  # explicit limits: the horizon line must not stretch the log axis down to 0
        ax_steps.set_ylim(max(0.8 * min(plotted), 0.0), 1.15 * max([*plotted, *horizons]))
    every_count = sorted({k for by_k in table.values() for k in by_k})
    for ax in (ax_steps, ax_m):  # ticks at the counts run, not at the shifted positions
        ax.set_xticks(every_count)
    ax_steps.set_ylabel(r"restricted mean $J_s$ up to T [time steps]")
    ax_m.set_ylabel(r"mean $J_s$ [m] over healed runs")
    for ax in (ax_steps, ax_m):
        ax.set_xlabel("destroyed UAVs")
        ax.grid(alpha=0.3)
    ax_steps.set_yscale("symlog", linthresh=10, subs=[1, 2, 5])
    ax_steps.yaxis.set_major_locator(SymmetricalLogLocator(base=10, linthresh=10, subs=[1, 2, 5]))
    ax_steps.yaxis.set_major_formatter(ScalarFormatter())
    handles, labels = ax_steps.get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 4), fontsize=8, frameon=False)
    return figure


def _js_means(rows: Sequence[Row]) -> dict[str, dict[int, float]]:
    """Restricted mean J_s [steps] per method and destroyed count."""
    return {method: {k: s.restricted_mean for k, s in by_k.items()} for method, by_k in _js_summaries(rows).items()}


def _lowest_at(mine: Mapping[int, float], others: Mapping[str, Mapping[int, float]], counts: Sequence[int]) -> str:
    """"lowest at every count", or "lowest at 2 of 5 counts (not at 10, 50, 100; tied at 150)", against ``others``."""
    shared = [k for k in counts if k in mine and any(k in v for v in others.values())]
    if not shared:
        return "no count shared with the other methods"
    losses = [k for k in shared if any(k in v and v[k] < mine[k] for v in others.values())]
    ties = [k for k in shared if k not in losses and any(k in v and v[k] == mine[k] for v in others.values())]
    tied = f"tied at {', '.join(map(str, ties))}" if ties else ""
    if not losses:
        return "lowest at every count" + (f" ({tied})" if tied else "")
    return (f"lowest at {len(shared) - len(losses)} of {counted(len(shared), 'count')} (not at {', '.join(map(str, losses))}"
            + (f"; {tied}" if tied else "") + ")")


def _paired(rows: Sequence[Row], label: str, other: str) -> list[tuple[Any, Any]]:
    """Records of ``label`` and ``other`` on the same case (destroyed count and seed)."""
    cases: dict[tuple, dict[str, Any]] = defaultdict(dict)
    for row in rows:
        if row.record.label in (label, other):
            cases[(row.record.destroyed, row.seed)][row.record.label] = row.record
    return [(case[label], case[other]) for case in cases.values() if label in case and other in case]


def _meta_effect(rows: Sequence[Row], label: str = "crmgc-meta", other: str = "crmgc") -> str | None:
    """The shipped meta initialisation's effect in Fig. 11: ``label`` against ``other`` on the
    same cases, in steps and metres, stated whatever it is."""
    pairs = _paired(rows, label, other)
    if not pairs:
        return None
    steps = [(js_steps(a), js_steps(b)) for a, b in pairs]
    metres = [(number(a.J_s_m), number(b.J_s_m)) for a, b in pairs]
    metres = [(a, b) for a, b in metres if a is not None and b is not None]
    faster = sum(a < b for a, b in steps)
    slower = sum(a > b for a, b in steps)
    mean_a, mean_b = float(np.mean([a for a, _ in steps])), float(np.mean([b for _, b in steps]))
    text = (f"{method_label(label)} against {method_label(other)} on the same {counted(len(pairs), 'case')}: mean J_s "
            f"{format_value(mean_a)} versus {format_value(mean_b)} steps ({relative_change(mean_a, mean_b)}); faster in {faster}, slower in "
            f"{slower}, equal in {counted(len(steps) - faster - slower, 'case')}")
    if metres:
        m_a, m_b = float(np.mean([a for a, _ in metres])), float(np.mean([b for _, b in metres]))
        text += f"; {format_value(m_a)} versus {format_value(m_b)} m over the {counted(len(metres), 'case')} both healed ({relative_change(m_a, m_b)})"
    return text


def _random_starts(rows: Sequence[Row]) -> str | None:
    """Runs of labels that asked for a meta store but started from random parameters."""
    counts: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    for row in rows:
        record = row.record
        if record.meta_store is not None and record.initialisation in ("meta", "random"):
            counts[record.label][0] += record.initialisation == "random"
            counts[record.label][1] += 1
    notes = [f"{method_label(label)} {random} of {total}" for label, (random, total) in sorted(counts.items()) if random]
    if not notes:
        return None
    return "runs with a meta store that found no meta parameters for their n and started at random: " + ", ".join(notes)


def measure_11(records: Iterable[Mapping[str, Any]]) -> str:
    """One line: restricted mean J_s (up to T, with its 95% interval and the runs not healed)
    per method at the smallest and largest count; under each setting, at how many counts CR-MGC
    is lowest; the shipped meta initialisation's effect."""
    rows = read_rows(records, "fig11")
    summaries = _js_summaries(rows)
    means = _js_means(rows)
    if not means:
        return "No records."
    compared = {m: v for m, v in means.items() if m not in REFERENCE_METHODS}
    counts = sorted({k for by_k in compared.values() for k in by_k})
    if not counts:
        return "Records of the reference methods only: " + ", ".join(method_label(m) for m in method_order(means)) + "."
    low, high = counts[0], counts[-1]

    def at(k: int) -> str:
        def one(summary: CensoredSummary) -> str:
            lo, hi = summary.restricted_mean_interval
            interval = f" [{format_value(lo)}, {format_value(hi)}]" if math.isfinite(lo) else ""
            return f"{format_value(summary.restricted_mean)}{interval} ({summary.failures}/{summary.n} not healed)"
        return ", ".join(f"{method_label(m)} {one(summaries[m][k])}" for m in method_order(compared) if k in compared[m])

    text = (f"Restricted mean J_s up to T [steps] with its bootstrap 95% interval at {low} destroyed: {at(low)}"
            + (f"; at {high} destroyed: {at(high)}" if high != low else "") + ". ")
    family = [m for m in method_order(compared) if split_label(m)[0] == "crmgc"]
    others = {m: v for m, v in compared.items() if split_label(m)[0] != "crmgc" and m not in FIELD_METHODS}
    field = {m: v for m, v in compared.items() if m in FIELD_METHODS}
    for rivals in (others, field):
        if family and rivals:
            # Each CR-MGC setting against the paper's other algorithms (the paper's claim), then
            # against the field's newer methods; never against another CR-MGC setting.
            verdicts = [f"{method_label(m)}: {_lowest_at(compared[m], rivals, counts)}" for m in family]
            text += f"Against {', '.join(method_label(m) for m in method_order(rivals))}: " + "; ".join(verdicts) + ". "
    effect = _meta_effect(rows)
    if effect:
        text += f"Shipped meta initialisation: {effect}. "
    random_starts = _random_starts(rows)
    if random_starts:
        text += random_starts[0].upper() + random_starts[1:] + ". "
    not_healed = sum(1 for row in rows if not row.record.healed)
    text += (f"{not_healed} of {counted(len(rows), 'run')} did not heal within the horizon (censored at T; the paper's capped "
             "mean counts them as T, which with every run censored at T gives the same mean).")
    return text


FIGURE_11 = FigureSpec("fig11", "Fig. 11", "J_s versus the number of destroyed UAVs", ("fig11",), "fig11", figure_11, measure_11,
    "Left: J_s in time steps (steps to connect, the report's one convention), symmetric log scale. A "
    f"run that did not heal within the horizon T = {DEFAULT_HORIZON_STEPS} is censored at T, not given T as its "
    "value: each point is the restricted mean up to T (the area under the Kaplan-Meier curve of runs not yet "
    "healed, i.e. the mean of min(J_s, T)) with its percentile-bootstrap 95% interval (2000 resamples, seed 0), "
    "and a hollow marker says some runs did not heal (their count k/n is in the censored J_s table). With every "
    "run censored at T this restricted mean is "
    f"numerically the paper's capped mean (not healed counted as T = {DEFAULT_HORIZON_STEPS}, the paper's "
    "convention), which the J_s table keeps as a labelled column with the medians and failure intervals. "
    "Right: J_s in metres (largest displacement when the network reconnects), mean over healed runs only with "
    "its bootstrap 95% interval. Methods are shifted slightly apart on the x axis so intervals do not overlap. "
    "GCO and MST-SOCP (dashed) are our reference lines, not in the paper. "
    "CR-MGC runs under four settings: the toolkit's default (random start), with the shipped meta "
    "initialisation (meta), the paper's settings (preset paper, M = 50, shipped meta initialisation) and the "
    "authors' code's settings (preset reference-code).")
