"""Figs. 9 and 10, drawn from the stored records of ``fig9`` and ``fig10``: the mGCNs' meta-learning
loss and the on-line loss from meta, pre-trained and random parameters, one panel per GCN setting.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from reports.records import Row, read_rows, series
from reports.styles import (
    SETTING_ORDER,
    format_value,
    method_colour,
    new_figure,
    relative_change,
    setting_label,
    split_label,
)
from reports.gco_figures import sorted_keys
from validation.experiments.meta_learning import loss_trend
from reports.figure_spec import FigureSpec

__all__ = [
    "FIGURE_9",
    "FIGURE_10",
    "figure_9",
    "figure_10",
    "measure_9",
    "measure_10",
]


def _by_setting(rows: Sequence[Row]) -> dict[str | None, list[Row]]:
    """Fig. 9 / 10 records by the setting of their label (its suffix), in the settings' order."""
    groups: dict[str | None, list[Row]] = defaultdict(list)
    for row in rows:
        groups[split_label(row.record.label)[1]].append(row)
    order = {setting: i for i, setting in enumerate(SETTING_ORDER)}
    return dict(sorted(groups.items(), key=lambda item: order.get(item[0], len(order))))


def _curves(rows: Sequence[Row], name: str) -> dict[int, np.ndarray]:
    return {row.record.n: series(getattr(row.record, name)) for row in rows}


def _stack_mean(curves: Iterable[Sequence[float]]) -> np.ndarray:
    curves = [np.asarray(c, dtype=float) for c in curves if len(c)]
    if not curves:
        return np.array([])
    length = min(len(c) for c in curves)
    return np.nanmean(np.vstack([c[:length] for c in curves]), axis=0)


def _update_of(rows: Sequence[Row]) -> str | None:
    updates = sorted({row.record.meta_update for row in rows if row.record.meta_update})
    return ", ".join(updates) if updates else None


def figure_9(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Fig. 9: meta-learning loss per episode of the n-th mGCN, support and query sets, one row
    per setting (the paper's update and the authors' code's); the black line is the mean over
    the mGCNs stored (over the common number of episodes)."""
    groups = _by_setting(read_rows(records, "fig9"))
    if not groups:
        return None
    figure, axes = new_figure(len(groups), 2, width=8.4, height=3.0 * len(groups) + 0.3)
    for row_axes, (setting, rows) in zip(axes, groups.items()):
        update = _update_of(rows)
        for ax, name, title in zip(row_axes, ("support_loss", "query_loss"), ("support set", "query set")):
            curves = _curves(rows, name)
            for index, n in enumerate(sorted_keys(curves)):
                ax.plot(np.arange(1, len(curves[n]) + 1), curves[n], color=method_colour("", index), alpha=0.7, linewidth=1, label=f"n = {n}")
            mean = _stack_mean(curves.values())
            if mean.size and len(curves) > 1:
                ax.plot(np.arange(1, mean.size + 1), mean, color="black", linewidth=2, label="mean over n")
            if mean.size and name == "query_loss":
                # The trend the text and the ledger state: the mean of the first and the last tenth.
                trend = loss_trend(mean)
                for start, level in ((1, trend.first), (mean.size - trend.window + 1, trend.last)):
                    ax.hlines(level, start, start + trend.window - 1 + 0.01, color="#d62728", linewidth=2.5, zorder=4)
                ax.plot([], [], color="#d62728", linewidth=2.5, label=f"tenth means {format_value(trend.first)} -> {format_value(trend.last)}")
            ax.set_title(f"{setting_label(setting)}" + (f" ({update} update)" if update else "") + f": {title}", fontsize=9)
            ax.set_xlabel("meta episode")
            ax.set_ylabel("loss")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    return figure


def measure_9(records: Iterable[Mapping[str, Any]]) -> str:
    """One line per setting: the query-loss trend of each stored mGCN and of their mean, as the
    mean of the first and of the last tenth of the episodes
    (:func:`validation.experiments.meta_learning.loss_trend`, the computation of the ledger's
    fig9-meta-loss, which meta-trains its own mGCN at n = 100)."""
    groups = _by_setting(read_rows(records, "fig9"))
    if not groups:
        return "No records."

    def said(trend: Any) -> str:
        return f"{format_value(trend.first)} -> {format_value(trend.last)} ({'drops' if trend.decreasing else 'does not drop'})"

    parts = []
    for setting, rows in groups.items():
        curves = _curves(rows, "query_loss")
        query = _stack_mean(curves.values())
        support = _stack_mean(_curves(rows, "support_loss").values())
        update = _update_of(rows)
        head = setting_label(setting) + (f" ({update} update)" if update else "")
        if not query.size:
            parts.append(f"{head}: records hold no loss values")
            continue
        trend = loss_trend(query)
        each = ", ".join(f"n = {n} {said(loss_trend(curves[n]))}" for n in sorted_keys(curves) if curves[n].size)
        parts.append(
            f"{head}: query loss, mean of the first and the last {trend.window} of {trend.episodes} episodes: {each}; "
            f"mean over n {said(trend)}" + (f"; support loss {said(loss_trend(support))}" if support.size else "")
        )
    return ". ".join(parts) + " (the paper: about 1000 -> 500; the claims ledger's fig9-meta-loss states the same tenths for its own mGCN)."


_INITS = (("meta", "meta parameters"), ("pretrained", "pre-trained parameters"), ("random", "random parameters"))


def _online(rows: Sequence[Row]) -> dict[str, list[np.ndarray]]:
    """Initialisation -> its curve in each record that has one."""
    out: dict[str, list[np.ndarray]] = {}
    for key, _ in _INITS:
        curves = [series(getattr(row.record, key)) for row in rows if getattr(row.record, key)]
        if curves:
            out[key] = curves
    return out


def _meta_sources(rows: Sequence[Row]) -> str:
    return ", ".join(sorted({row.record.meta_source for row in rows}))


def figure_10(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Fig. 10: on-line loss per episode from meta, pre-trained and random parameters (mean over
    the stored instances, band from the smallest to the largest), one panel per setting (the
    paper's, meta parameters from the shipped store; the authors' code's)."""
    groups = {setting: _online(rows) for setting, rows in _by_setting(read_rows(records, "fig10")).items()}
    groups = {setting: online for setting, online in groups.items() if online}
    if not groups:
        return None
    figure, axes = new_figure(1, len(groups), width=6.4 if len(groups) == 1 else 9.6, height=3.6)
    colours = {"meta": "#d62728", "pretrained": "#1f77b4", "random": "#7f7f7f"}
    sources = {setting: _meta_sources(rows) for setting, rows in _by_setting(read_rows(records, "fig10")).items()}
    for ax, (setting, online) in zip(axes[0], groups.items()):
        for key, label in _INITS:
            if key not in online:
                continue
            length = min(len(c) for c in online[key])
            stack = np.vstack([c[:length] for c in online[key]])
            episodes = np.arange(length)
            ax.plot(episodes, np.nanmean(stack, axis=0), color=colours[key], label=f"{label} ({stack.shape[0]} runs)")
            if stack.shape[0] > 1:
                ax.fill_between(episodes, np.nanmin(stack, axis=0), np.nanmax(stack, axis=0), color=colours[key], alpha=0.15)
        ax.set_title(f"{setting_label(setting)} (meta: {sources[setting]})", fontsize=8)
        ax.set_xlabel("on-line episode")
        ax.set_ylabel("loss")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return figure


def measure_10(records: Iterable[Mapping[str, Any]]) -> str:
    """One line per setting: start and end of the mean curve of each initialisation, which ends
    lowest, and the meta parameters' effect against the random start, stated whatever it is."""
    by_setting = _by_setting(read_rows(records, "fig10"))
    parts = []
    for setting, rows in by_setting.items():
        online = _online(rows)
        if not online:
            continue
        means = {key: _stack_mean(online[key]) for key, _ in _INITS if key in online}
        # With an early stop (the authors' code) the curves end at different episodes.
        lengths = {mean.size for mean in means.values()}
        curves = ", ".join(f"{key} {format_value(mean[0])} -> {format_value(mean[-1])}" + (f" ({mean.size} episodes)" if len(lengths) > 1 else "")
                           for key, mean in means.items())
        lowest = min(means, key=lambda k: means[k][-1])
        start_lowest = min(means, key=lambda k: means[k][0])
        text = (f"{setting_label(setting)} (meta: {_meta_sources(rows)}): mean on-line loss, first -> last episode: "
                f"{curves}; lowest start: {start_lowest}; lowest end: {lowest}")
        if "meta" in means and "random" in means:
            def versus(a: float, b: float) -> str:
                return f"{format_value(a)} versus {format_value(b)} ({relative_change(a, b)})"

            meta, random = means["meta"], means["random"]
            text += (f"; the meta parameters against the random start: first episode {versus(meta[0], random[0])}, "
                     f"last episode {versus(meta[-1], random[-1])}, best loss "
                     f"{versus(float(np.nanmin(meta)), float(np.nanmin(random)))}")
        elif "random" in means:
            text += "; no meta curve (no meta parameters for this n)"
        pretrain = sorted({row.record.pretrain_episodes for row in rows if row.record.pretrain_episodes})
        if pretrain and "pretrained" in means:
            text += f"; pre-trained for {', '.join(map(str, pretrain))} episodes in the trial"
        parts.append(text)
    if not parts:
        return "No records."
    return ". ".join(parts) + "."


FIGURE_9 = FigureSpec("fig9", "Fig. 9", "Meta-learning loss of the mGCNs", ("fig9",), "fig9", figure_9, measure_9,
    "Loss per meta episode of each stored mGCN (support and query sets); black: mean over the stored n. One row per "
    "setting: the paper's (preset paper, the printed gradient update) and the authors' code's (preset "
    "reference-code, its Adam-delta update).")


FIGURE_10 = FigureSpec("fig10", "Fig. 10", "On-line loss from meta, pre-trained and random parameters", ("fig10",), "fig10", figure_10, measure_10,
    "Mean over the stored instances of the on-line loss per episode; bands from the smallest to the largest run. "
    "Left: the paper's settings (M = 50), meta parameters from the shipped store; right: the authors' code's "
    "settings (up to 1000 episodes with its early stop, so curves end where the runs stopped), meta parameters "
    "trained in the trial. The pre-trained start is trained in the trial under both.")
