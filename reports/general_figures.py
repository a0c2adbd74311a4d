"""Figs. 13-16, drawn from the stored records of ``fig15_16``: clusters per step under one general
UED, and the connected time step ratios J_c and J_c^G over the scenarios.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from reports.censoring import reconnection_censored
from reports.evidence import counted
from reports.records import Row, number, read_rows, series
from reports.styles import (
    SETTING_ORDER,
    TICK_STYLE,
    method_colour,
    method_label,
    method_line,
    method_order,
    new_figure,
    plot_label,
    setting_label,
)
from validation.experiments.general_ued import JC_RATIO_TOLERANCE, PAPER_JC_RATIO, close_to_paper_ratio, jc_ratio
from reports.figure_spec import FigureSpec

__all__ = [
    "FIGURE_13_14",
    "FIGURE_15_16",
    "figure_13_14",
    "figure_15_16",
    "general_rows",
    "measure_13_14",
    "measure_15_16",
]


def general_rows(records: Iterable[Mapping[str, Any]]) -> list[Row]:
    return read_rows(records, "fig15_16")


def _shown_scenario(rows: Sequence[Row]) -> str | None:
    scenarios = sorted({row.record.scenario for row in rows})
    if not scenarios:
        return None
    return "general-01" if "general-01" in scenarios else scenarios[0]


def _events(rows: Sequence[Row], scenario: str) -> list[tuple[int, int]]:
    """(time step, UAVs destroyed) of the scenario's destructions, as its records applied them.

    Every method faced the same schedule; a record of a shorter run (a smaller horizon) has
    fewer events, so the record with the most is the schedule.
    """
    shown = [row.record for row in rows if row.record.scenario == scenario]
    longest = max(shown, key=lambda record: len(record.events), default=None)
    return [] if longest is None else [(int(step), int(count)) for step, count in longest.events]


def figure_13_14(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Figs. 13-14: clusters versus time steps under one general UED (general-01 when stored)
    for every method, with global information (left, Fig. 13) and with the monitoring mechanism
    (right, Fig. 14); dotted lines mark the destruction events, with their UAV counts on the top axis."""
    rows = general_rows(records)
    scenario = _shown_scenario(rows)
    if scenario is None:
        return None
    events = _events(rows, scenario)
    figure, axes = new_figure(1, 2, width=9.6, height=4.4)
    for ax, information, title in zip(axes[0], ("global", "monitoring"), ("Fig. 13: global information", "Fig. 14: monitoring mechanism")):
        by_method = {row.record.label: row.record for row in rows
                     if row.record.scenario == scenario and row.record.information == information}
        for step, _ in events:
            ax.axvline(step, color="0.45", linestyle=":", linewidth=0.9, zorder=0)
        if events:
            # The counts sit on a top axis, clear of the curves and the legend.
            top = ax.secondary_xaxis("top")
            top.set_xticks([step for step, _ in events], labels=[str(count) for _, count in events], fontsize=6)
            top.tick_params(length=2, pad=1, colors="0.35")
            top.set_xlabel("UAVs destroyed", fontsize=7, color="0.35", labelpad=2)
        for index, method in enumerate(method_order(by_method)):
            clusters = series(by_method[method].clusters)
            line = method_line(method, index)
            ax.step(np.arange(len(clusters)), clusters, where="post", color=line["color"], linestyle=line["linestyle"],
                    label=plot_label(method), linewidth=1.1)
        ax.set_title(f"{title} ({scenario})", fontsize=9)
        ax.set_xlabel("time step")
        ax.set_ylabel("clusters")
        ax.grid(alpha=0.3)
        if by_method:
            # Below the axes: inside, the legend covered the curves' late steps.
            ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, frameon=False)
        else:
            ax.text(0.5, 0.5, "no records", ha="center", va="center", transform=ax.transAxes)
    return figure


def measure_13_14(records: Iterable[Mapping[str, Any]]) -> str:
    """One line: per information, which methods spend the most steps connected in the shown scenario."""
    rows = general_rows(records)
    scenario = _shown_scenario(rows)
    if scenario is None:
        return "No records."
    parts = []
    for information in ("global", "monitoring"):
        chosen = [row.record for row in rows if row.record.scenario == scenario and row.record.information == information]
        if not chosen:
            parts.append(f"{information}: no records")
            continue
        connected = {record.label: sum(1 for c in record.clusters[1:] if c == 1) for record in chosen}
        ordered = sorted(connected.items(), key=lambda item: -item[1])
        parts.append(f"{information}: " + ", ".join(f"{method_label(m)} {s}" for m, s in ordered))
    events = ", ".join(f"{count} at step {step}" for step, count in _events(rows, scenario))
    schedule = f" Destructions: {events}." if events else ""
    return f"Steps with one cluster in {scenario} (most first) -- " + "; ".join(parts) + "." + schedule


def _jc_values(rows: Sequence[Row]) -> dict[str, dict[str, list[float]]]:
    out: dict[str, dict[str, list[float]]] = {"global": defaultdict(list), "monitoring": defaultdict(list)}
    for row in rows:
        value = number(row.record.J_c)
        if value is not None:
            out.setdefault(row.record.information, defaultdict(list))[row.record.label].append(value)
    return out


def figure_15_16(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Figs. 15-16: box plots over the general-UED scenarios of J_c^G (global information, left)
    and J_c (monitoring mechanism, right) per method; the white diamond is the mean, the dots
    the scenarios."""
    values = _jc_values(general_rows(records))
    if not any(values.values()):
        return None
    figure, axes = new_figure(1, 2, width=9.6, height=4.2)
    for ax, information, title in zip(axes[0], ("global", "monitoring"), (r"Fig. 15: $J_c^G$, global information", r"Fig. 16: $J_c$, monitoring mechanism")):
        by_method = values.get(information, {})
        methods = method_order(by_method)
        if methods:
            data = [by_method[m] for m in methods]
            ax.boxplot(data, showmeans=True, meanprops={"marker": "D", "markerfacecolor": "white", "markeredgecolor": "black"})
            ax.set_xticks(range(1, len(methods) + 1), [plot_label(m) for m in methods], **TICK_STYLE)
            rng = np.random.default_rng(0)  # fixed jitter: the same records give the same picture
            for position, (method, points) in enumerate(zip(methods, data), start=1):
                ax.scatter(position + rng.uniform(-0.12, 0.12, len(points)), points, s=9, color=method_colour(method), alpha=0.7, zorder=3)
        else:
            ax.text(0.5, 0.5, "no records", ha="center", va="center", transform=ax.transAxes)
        ax.set_title(title, fontsize=9)
        ax.set_ylabel("connected time step ratio")
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3, axis="y")
    return figure


def measure_15_16(records: Iterable[Mapping[str, Any]]) -> str:
    """One line: mean J_c^G and J_c per method and J_c(CR-MGCM) / J_c^G(CR-MGCM_glob)."""
    values = _jc_values(general_rows(records))
    if not any(values.values()):
        return "No records."
    parts = []
    for information, symbol in (("global", "J_c^G"), ("monitoring", "J_c")):
        by_method = values.get(information, {})
        if by_method:
            means = {m: float(np.mean(v)) for m, v in by_method.items()}
            best = max(means, key=means.get)
            parts.append(
                f"mean {symbol}: " + ", ".join(f"{method_label(m)} {means[m]:.3f}" for m in method_order(means))
                + f" (largest: {method_label(best)})"
            )
    ratios = []
    for setting in SETTING_ORDER:
        # The paper's ratio under each setting: CR-MGCM and CR-MGCM_glob of the same setting.
        suffix = "" if setting is None else f"-{setting}"
        glob = values.get("global", {}).get("crmgcm-glob" + suffix)
        mon = values.get("monitoring", {}).get("crmgcm" + suffix)
        if glob and mon:
            # The ledger's jc-ratio-98 computes the same ratio of means (on its one scenario) and
            # the same test against the paper's 98.11%.
            g, m, value = float(np.mean(glob)), float(np.mean(mon)), jc_ratio(mon, glob)
            ratio = "undefined (J_c^G = 0)" if value is None else (
                f"{100 * value:.1f}%, {'within' if close_to_paper_ratio(value) else 'not within'} "
                f"{100 * JC_RATIO_TOLERANCE:.0f} points of the paper's {100 * PAPER_JC_RATIO:.1f}%")
            ratios.append(f"= {m:.3f} / {g:.3f} = {ratio} ({setting_label(setting)}, {counted(len(mon), 'scenario')})")
    reconnect = []
    rows = general_rows(records)
    for information in ("global", "monitoring"):
        by_method: dict[str, list[Any]] = defaultdict(list)
        for row in rows:
            if row.record.information == information:
                by_method[row.record.label].append(row.record)
        for method in method_order(by_method):
            summary = reconnection_censored(by_method[method])
            if summary is not None:
                reconnect.append(f"{method_label(method)} ({information}) {summary.restricted_mean_text()} "
                                 f"({summary.failures}/{summary.n} not reconnected)")
    if reconnect:
        parts.append("restricted mean time to reconnect after a disconnecting destruction [steps] with its bootstrap "
                     "95% interval (censored at the next destruction or T): " + ", ".join(reconnect))
    if ratios:
        parts.append("J_c(CR-MGCM) / J_c^G(CR-MGCM_glob) " + ", ".join(ratios))
    return "; ".join(parts) + "."


FIGURE_13_14 = FigureSpec("fig13_14", "Figs. 13-14", "General UED: clusters versus time", ("fig15_16",), "fig15_16", figure_13_14, measure_13_14,
    "Clusters per time step of each method under one general UED (general-01 when stored), with global information "
    "(Fig. 13, CR-MGCM_glob) and with the monitoring mechanism (Fig. 14, CR-MGCM). CR-MGCM and CR-MGCM_glob under "
    "the toolkit's default, the paper's settings (preset paper, shipped meta initialisation) and the authors' "
    "code (its CR-MGCM variant, its GCN settings, ghost relays in the monitoring mechanism).")


FIGURE_15_16 = FigureSpec("fig15_16", "Figs. 15-16", "General UEDs: connected time step ratio", ("fig15_16",), "fig15_16", figure_15_16, measure_15_16,
    "Box plots over the stored scenarios (whiskers 1.5 IQR, diamond: mean, dots: scenarios) of J_c^G (global "
    "information) and J_c (monitoring mechanism); CR-MGCM and CR-MGCM_glob under the three settings of Figs. "
    "13-14. J_c is a share of steps, not a time averaged over runs; the times to reconnect after each "
    "disconnecting destruction are summarised below the figure and in the J_c table with censoring (a run "
    "still disconnected at the next destruction or at T is censored there): restricted mean with its bootstrap "
    "95% interval, not reconnected k/n.")
