"""The paper's figures (Sec. V), redrawn from stored campaign records only.

Every drawing function takes the records of the result store
(:meth:`usnet_opt.campaign.ResultStore.records`: dicts with ``experiment``, ``status``, ``seed``
and the trial function's ``metrics``) and returns a :class:`matplotlib.figure.Figure`, or None
when there is no record to draw. It reads the metrics only as the experiment's typed ``Record``
(:func:`reports.records.read_rows`), so a record of another schema is an error, never an empty
figure. Records of other experiments are ignored, so the whole store can be passed; nothing
else is read (the destruction events of Figs. 13-14 are in the records too).

Each figure also has a *measure* function that says in one line what the records show, next to
what the paper reports (see :data:`FIGURES`). Values a trial stores as None -- a run that did not
heal, a GCO that did not converge -- are never silently dropped: each caption says how they are
counted.

Methods are keyed by their trial *label* (the records' ``label``): CR-MGC and CR-MGCM also run
under the paper's settings and the authors' code's (``crmgc-paper``, ``crmgc-reference-code``,
``crmgcm-published``, ...). :func:`method_label` names
them ("CR-MGC (paper settings)"); :data:`VARIANT_LABELS`, next to each method's own ``label``, is the
one mapping of settings to names, and each variant has its own colour and line style. Figures
9-10 draw one panel per setting; the measures of Figs. 11 and 15-16 state their verdicts per
setting.

Figures are drawn on :class:`~matplotlib.figure.Figure` objects with the Agg canvas, never
through :mod:`matplotlib.pyplot`, so rendering a report touches no global state and needs no
display.
"""

from __future__ import annotations

from functools import lru_cache

import io
import math
from collections import defaultdict
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import ScalarFormatter, SymmetricalLogLocator

from reports.evidence import counted
from reports.records import Row, finite_mean, js_steps, number, read_rows
from reports.statistics import CensoredSummary, bootstrap_interval, censored_summary
from usnet_opt.params import DEFAULT_HORIZON_STEPS
from validation.claims.meta_learning import loss_trend
from validation.claims.monitoring import JC_RATIO_TOLERANCE, PAPER_JC_RATIO, close_to_paper_ratio, jc_ratio

__all__ = [
    "FigureSpec",
    "FIGURES",
    "VARIANT_COLOURS",
    "VARIANT_LABELS",
    "DEFAULT_SETTING_LABEL",
    "method_label",
    "split_label",
    "setting_label",
    "figure_png",
    "figure_6",
    "figure_7",
    "figure_8",
    "figure_9",
    "figure_10",
    "figure_11",
    "figure_12",
    "figure_13_14",
    "figure_15_16",
    "figure_17",
    "figure_gaps",
    "measure_6",
    "measure_7",
    "measure_8",
    "measure_9",
    "measure_10",
    "measure_11",
    "measure_12",
    "measure_13_14",
    "measure_15_16",
    "measure_17",
    "measure_gaps",
    "js_censored",
    "reconnection_episodes",
    "reconnection_censored",
]

@lru_cache(maxsize=None)
def _style(name: str) -> Any:
    """The registered method's own label, colour and order (``RestorationMethod.style``), or
    None for a name no method has (a label of an older store, a plugin since uninstalled)."""
    from usnet_opt.errors import NoSuchMethodError
    from usnet_opt.methods.registry import method_style

    try:
        return method_style(name)
    except NoSuchMethodError:
        return None


def _is_method(name: str) -> bool:
    from usnet_opt.methods.registry import available_methods

    return name in available_methods()


#: What the setting suffix of a trial label adds to its method's display name: a label is the
#: registered method's name (the toolkit's default), or ``NAME-SETTING`` for one of these settings
#: (``validation.experiments.variants.METHOD_VARIANTS`` gives each label its options).
VARIANT_LABELS = {
    "meta": "meta",
    "paper": "paper settings",
    "reference-code": "authors' code settings",
    "published": "authors' code",
}
#: Display name of a bare method name's setting, where a text names the setting itself.
DEFAULT_SETTING_LABEL = "toolkit default"

#: Methods drawn as dashed reference lines in Fig. 11 (ours, not compared in the paper).
REFERENCE_METHODS = ("gco", "mst-socp")
#: The field's newer methods (issue 15): compared with CR-MGC apart from the paper's own five.
FIELD_METHODS = ("mdsg-gc", "mdsg-apf", "demd")

_SETTING_ORDER = (None, "meta", "paper", "reference-code", "published")
#: Each method's own colour is its ``colour`` (the method class says it); the variants of one
#: method get shades of it here (magenta for the meta start), so a legend groups them; their line
#: styles tell them apart in print.
VARIANT_COLOURS = {
    "crmgc-meta": "#e7298a",
    "crmgc-paper": "#7b0d1e",
    "crmgc-reference-code": "#f08080",
    "crmgcm-paper": "#7b0d1e",
    "crmgcm-published": "#f08080",
    "crmgcm-glob-paper": "#3f007d",
    "crmgcm-glob-published": "#c5b0d5",
}
# Line style and marker per setting; plain dashes stay the reference methods' own.
_DASH_DOT_DOT = (0, (4, 1.5, 1, 1.5, 1, 1.5))
_SETTING_LINES = {
    None: ("-", "o"),
    "meta": ("-", "s"),
    "paper": ("-.", "^"),
    "reference-code": (_DASH_DOT_DOT, "v"),
    "published": (_DASH_DOT_DOT, "v"),
}


def split_label(name: str) -> tuple[str, str | None]:
    """(registered method, setting) of a trial label; the setting is None for a bare name.

    Examples
    --------
    >>> split_label("crmgc-reference-code")
    ('crmgc', 'reference-code')
    >>> split_label("crmgcm-glob")
    ('crmgcm-glob', None)
    """
    for setting in sorted(VARIANT_LABELS, key=len, reverse=True):
        base = name[: -len(setting) - 1]
        if name.endswith("-" + setting) and _is_method(base):
            return base, setting
    return name, None


def setting_label(setting: str | None) -> str:
    """Display name of a setting (:data:`VARIANT_LABELS`; None is the toolkit's default)."""
    return DEFAULT_SETTING_LABEL if setting is None else VARIANT_LABELS.get(setting, setting)


def method_label(name: str) -> str:
    """The paper's name of a registered method or trial label (the label itself when unknown).

    A label ``NAME-SETTING`` reads "NAME (setting)", e.g. "CR-MGC (paper settings)",
    "CR-MGCM (authors' code)" (see :data:`VARIANT_LABELS`).
    """
    base, setting = split_label(name)
    style = _style(base)
    label = style.label if style is not None else base
    return f"{label} ({VARIANT_LABELS[setting]})" if setting is not None else label


def _plot_label(name: str) -> str:
    """Method name for a plot legend (mathtext subscript for CR-MGCM_glob)."""
    base, setting = split_label(name)
    if base == "crmgcm-glob":
        return "CR-MGCM$_{glob}$" + (f" ({VARIANT_LABELS[setting]})" if setting else "")
    return method_label(name)


def _color(name: str, index: int = 0) -> str:
    if name in VARIANT_COLOURS:
        return VARIANT_COLOURS[name]
    style = _style(split_label(name)[0])
    if style is not None:
        return style.colour
    palette = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f")
    return palette[index % len(palette)]


def _line(name: str, index: int = 0) -> dict[str, Any]:
    """Colour, line style and marker of a method's line: dashed without markers for the
    reference methods, a style per setting otherwise."""
    if name in REFERENCE_METHODS:
        return {"color": _color(name, index), "linestyle": "--", "marker": ""}
    linestyle, marker = _SETTING_LINES.get(split_label(name)[1], ("-", "o"))
    return {"color": _color(name, index), "linestyle": linestyle, "marker": marker}


#: Method names under a box or bar: slanted, anchored at their tick, so long variant names do not overlap.
_TICKS = {"rotation": 35, "ha": "right", "rotation_mode": "anchor", "fontsize": 7.5}


def _method_order(names: Iterable[str]) -> list[str]:
    """Methods in their ``display_order`` (the paper's order for its own), each followed by its
    variants; names of no registered method last."""
    def key(name: str) -> tuple:
        base, setting = split_label(name)
        rank = _SETTING_ORDER.index(setting) if setting in _SETTING_ORDER else len(_SETTING_ORDER)
        style = _style(base)
        return (0, style.order, rank, name) if style is not None else (1, 0, 0, name)

    return sorted(set(names), key=key)


# -- reading records ---------------------------------------------------------------------------
def _series(values: Iterable[Any] | None) -> np.ndarray:
    """A stored list of numbers as floats, None (or anything not finite) as NaN (a gap in a line)."""
    return np.array([np.nan if number(v) is None else float(v) for v in values or ()], dtype=float)


def _fmt(value: float | None, digits: int = 3) -> str:
    if value is None or not math.isfinite(value):
        return "n/a"
    if value != 0 and (abs(value) >= 10 ** (digits + 1) or abs(value) < 10 ** -(digits - 1)):
        return f"{value:.{digits - 1}e}"
    return f"{value:.{digits}g}"


def _new_figure(rows: int = 1, cols: int = 1, *, width: float = 7.2, height: float = 3.4) -> tuple[Figure, np.ndarray]:
    figure = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(figure)  # the Agg canvas: no display, no pyplot state
    axes = figure.subplots(rows, cols, squeeze=False)
    return figure, axes


def figure_png(figure: Figure, *, dpi: int = 130) -> bytes:
    """Render ``figure`` to PNG bytes (no metadata, so the same records give the same bytes)."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi, metadata={"Software": None})
    return buffer.getvalue()


def _sweep(rows: Sequence[Row]) -> dict[int, dict[float, list[tuple[float | None, float | None, str]]]]:
    """destroyed -> grid value -> [(k*, L_max, reason)] for the GCO sweeps of Figs. 7 and 8."""
    out: dict[int, dict[float, list]] = defaultdict(lambda: defaultdict(list))
    for row in rows:
        sweep = row.record
        for value, k, length, reason in zip(sweep.grid, sweep.k_star, sweep.L_max_m, sweep.reason):
            out[sweep.destroyed][float(value)].append((number(k), number(length), reason))
    return out


def _sorted_keys(mapping: Mapping[Any, Any]) -> list[Any]:
    return sorted(mapping, key=lambda key: (key is None, key if key is not None else 0))


# -- Fig. 6 ------------------------------------------------------------------------------------
def _fig6_table(rows: Sequence[Row]) -> dict[int, dict[float, list[float]]]:
    table: dict[int, dict[float, list[float]]] = defaultdict(lambda: defaultdict(list))
    for row in rows:
        for c, clusters in zip(row.record.c_values, row.record.clusters):
            table[row.record.destroyed][float(c)].append(float(clusters))
    return table


def figure_6(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Fig. 6: mean number of clusters of the virtual RUAV graph versus c, per destroyed count.

    The virtual distance is d_v = 120 + c (d_min - 120) with d_min from Algorithm 1; the paper's
    claim is that the VRG becomes a CCN exactly at c = 1.
    """
    table = _fig6_table(read_rows(records, "fig6"))
    if not table:
        return None
    figure, axes = _new_figure(width=6.4, height=3.6)
    ax = axes[0, 0]
    for index, destroyed in enumerate(_sorted_keys(table)):
        cs = sorted(table[destroyed])
        runs = len(table[destroyed][cs[0]])
        ax.plot(cs, [np.mean(table[destroyed][c]) for c in cs], marker="o", markersize=3.5,
                color=_color("", index), label=f"{destroyed} destroyed ({counted(runs, 'run')})")
    ax.axvline(1.0, color="0.4", linestyle=":", linewidth=1)
    ax.axhline(1.0, color="0.4", linestyle="--", linewidth=0.8)
    ax.set_xlabel(r"$c$   ($d_v = 120 + c\,(d_{min} - 120)$)")
    ax.set_ylabel("mean number of VRG clusters")
    ax.set_yscale("log")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return figure


def measure_6(records: Iterable[Mapping[str, Any]]) -> str:
    """One line: clusters at c = 0 and at c = 1, and whether every run is a CCN from c = 1 on."""
    table = _fig6_table(read_rows(records, "fig6"))
    if not table:
        return "No records."
    parts, exact = [], True
    for destroyed in _sorted_keys(table):
        by_c = table[destroyed]
        first = min(by_c)
        at_one = by_c.get(1.0)
        below = [c for c in by_c if c < 1.0 and np.mean(by_c[c]) <= 1.0]
        above_ok = all(max(by_c[c]) == 1.0 for c in by_c if c >= 1.0)
        if at_one is None or not above_ok or below:
            exact = False
        parts.append(
            f"{destroyed} destroyed: {np.mean(by_c[first]):.3g} clusters at c = {first:g}, "
            f"{'n/a' if at_one is None else f'{np.mean(at_one):.3g}'} at c = 1"
        )
    verdict = (
        "every run is a CCN from c = 1 on and none is at a smaller c"
        if exact
        else "the CCN threshold is not exactly c = 1 in every run"
    )
    return "; ".join(parts) + f"; {verdict}."


# -- Figs. 7 and 8 -----------------------------------------------------------------------------
def _gco_sweep_figure(records: Iterable[Mapping[str, Any]], experiment: str, symbol: str) -> Figure | None:
    sweep = _sweep(read_rows(records, experiment))
    if not sweep:
        return None
    figure, axes = _new_figure(1, 3, width=9.6, height=3.3)
    ax_k, ax_l, ax_share = axes[0]
    all_values: dict[float, list] = defaultdict(list)
    diverged_at: set[float] = set()
    for index, destroyed in enumerate(_sorted_keys(sweep)):
        grid = sorted(sweep[destroyed])
        colour = _color("", index)
        k_mean = [finite_mean(k for k, _, _ in sweep[destroyed][g]) for g in grid]
        l_mean = [finite_mean(length for _, length, _ in sweep[destroyed][g]) for g in grid]
        share = [100.0 * np.mean([k is None for k, _, _ in sweep[destroyed][g]]) for g in grid]
        label = f"{destroyed} destroyed"
        ax_k.plot(grid, [np.nan if v is None else v for v in k_mean], marker="o", markersize=3, color=colour, label=label)
        ax_l.plot(grid, [np.nan if v is None else v for v in l_mean], marker="o", markersize=3, color=colour, label=label)
        ax_share.plot(grid, share, marker="o", markersize=3, color=colour, label=label)
        for g in grid:
            all_values[g].extend(sweep[destroyed][g])
            if any(reason == "diverged" for _, _, reason in sweep[destroyed][g]):
                diverged_at.add(g)
    for ax in (ax_k, ax_l, ax_share):
        ax.set_xlabel(symbol)
        ax.grid(alpha=0.3)
        for g in sorted(diverged_at):
            ax.axvline(g, color="#d62728", alpha=0.15, linewidth=6)
    if diverged_at:
        ax_share.plot(sorted(diverged_at), [102.0] * len(diverged_at), "x", color="#d62728", label="diverged (some run)")
    ax_k.set_ylabel(r"mean $k^*$ (converged runs)")
    ax_k.set_yscale("log")
    ax_l.set_ylabel(r"mean $L_{max}$ [m] (converged runs)")
    ax_share.set_ylabel("runs not converged [%]")
    ax_share.set_ylim(-3, 108)
    ax_k.legend(fontsize=7)
    ax_share.legend(fontsize=7)
    return figure


def _gco_sweep_measure(records: Iterable[Mapping[str, Any]], experiment: str, symbol: str) -> str:
    sweep = _sweep(read_rows(records, experiment))
    if not sweep:
        return "No records."
    pooled: dict[float, list] = defaultdict(list)
    for by_value in sweep.values():
        for g, values in by_value.items():
            pooled[g].extend(values)
    grid = sorted(pooled)
    k_mean = {g: finite_mean(k for k, _, _ in pooled[g]) for g in grid}
    l_mean = {g: finite_mean(length for _, length, _ in pooled[g]) for g in grid}
    not_converged = {g: float(np.mean([k is None for k, _, _ in pooled[g]])) for g in grid}
    diverged = [g for g in grid if any(reason == "diverged" for _, _, reason in pooled[g])]
    l_best = [g for g in grid if l_mean[g] is not None]
    best = min(l_best, key=lambda g: l_mean[g]) if l_best else None
    total = sum(len(pooled[g]) for g in grid)
    failed = sum(k is None for g in grid for k, _, _ in pooled[g])
    text = (
        f"Over all destroyed counts, mean k* goes from {_fmt(k_mean[grid[0]])} ({symbol} = {grid[0]:g}) to "
        f"{_fmt(k_mean[grid[-1]])} ({symbol} = {grid[-1]:g}); mean L_max is smallest at {symbol} = "
        f"{'n/a' if best is None else f'{best:g}'} ({_fmt(l_mean.get(best))} m); "
        f"{failed} of {counted(total, 'run')} did not converge"
    )
    if failed:
        worst = max(grid, key=lambda g: not_converged[g])
        text += f" (most at {symbol} = {worst:g}: {100 * not_converged[worst]:.0f}%)"
    text += "; divergence seen at " + (f"{symbol} = " + ", ".join(f"{g:g}" for g in diverged) if diverged else "no value") + "."
    return text


def figure_7(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Fig. 7: mean k* and mean L_max of the GCO versus eta (epsilon = 1), and the share of runs
    that did not converge. Means are over converged runs only."""
    return _gco_sweep_figure(records, "fig7", r"$\eta$")


def measure_7(records: Iterable[Mapping[str, Any]]) -> str:
    """One line: k* trend, the eta minimising mean L_max, non-converged runs."""
    return _gco_sweep_measure(records, "fig7", "eta")


def figure_8(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Fig. 8: mean k* and mean L_max of the GCO versus epsilon (eta = 0.3); values of epsilon at
    which some run diverged are shaded red and marked with a cross."""
    figure = _gco_sweep_figure(records, "fig8", r"$\epsilon$")
    if figure is not None:
        for ax in figure.axes:
            ax.axvline(1.0, color="0.3", linestyle=":", linewidth=1)
    return figure


def measure_8(records: Iterable[Mapping[str, Any]]) -> str:
    """One line: k* trend, the epsilon minimising mean L_max, where the GCO diverged."""
    return _gco_sweep_measure(records, "fig8", "epsilon")


# -- Figs. 9 and 10: per setting ---------------------------------------------------------------
def _by_setting(rows: Sequence[Row]) -> dict[str | None, list[Row]]:
    """Fig. 9 / 10 records by the setting of their label (its suffix), in the settings' order."""
    groups: dict[str | None, list[Row]] = defaultdict(list)
    for row in rows:
        groups[split_label(row.record.label)[1]].append(row)
    order = {setting: i for i, setting in enumerate(_SETTING_ORDER)}
    return dict(sorted(groups.items(), key=lambda item: order.get(item[0], len(order))))


def _curves(rows: Sequence[Row], name: str) -> dict[int, np.ndarray]:
    return {row.record.n: _series(getattr(row.record, name)) for row in rows}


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
    figure, axes = _new_figure(len(groups), 2, width=8.4, height=3.0 * len(groups) + 0.3)
    for row_axes, (setting, rows) in zip(axes, groups.items()):
        update = _update_of(rows)
        for ax, name, title in zip(row_axes, ("support_loss", "query_loss"), ("support set", "query set")):
            curves = _curves(rows, name)
            for index, n in enumerate(_sorted_keys(curves)):
                ax.plot(np.arange(1, len(curves[n]) + 1), curves[n], color=_color("", index), alpha=0.7, linewidth=1, label=f"n = {n}")
            mean = _stack_mean(curves.values())
            if mean.size and len(curves) > 1:
                ax.plot(np.arange(1, mean.size + 1), mean, color="black", linewidth=2, label="mean over n")
            if mean.size and name == "query_loss":
                # The trend the text and the ledger state: the mean of the first and the last tenth.
                trend = loss_trend(mean)
                for start, level in ((1, trend.first), (mean.size - trend.window + 1, trend.last)):
                    ax.hlines(level, start, start + trend.window - 1 + 0.01, color="#d62728", linewidth=2.5, zorder=4)
                ax.plot([], [], color="#d62728", linewidth=2.5, label=f"tenth means {_fmt(trend.first)} -> {_fmt(trend.last)}")
            ax.set_title(f"{setting_label(setting)}" + (f" ({update} update)" if update else "") + f": {title}", fontsize=9)
            ax.set_xlabel("meta episode")
            ax.set_ylabel("loss")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    return figure


def measure_9(records: Iterable[Mapping[str, Any]]) -> str:
    """One line per setting: the query-loss trend of each stored mGCN and of their mean, as the
    mean of the first and of the last tenth of the episodes
    (:func:`validation.claims.meta_learning.loss_trend`, the computation of the ledger's
    fig9-meta-loss, which meta-trains its own mGCN at n = 100)."""
    groups = _by_setting(read_rows(records, "fig9"))
    if not groups:
        return "No records."

    def said(trend: Any) -> str:
        return f"{_fmt(trend.first)} -> {_fmt(trend.last)} ({'drops' if trend.decreasing else 'does not drop'})"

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
        each = ", ".join(f"n = {n} {said(loss_trend(curves[n]))}" for n in _sorted_keys(curves) if curves[n].size)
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
        curves = [_series(getattr(row.record, key)) for row in rows if getattr(row.record, key)]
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
    figure, axes = _new_figure(1, len(groups), width=6.4 if len(groups) == 1 else 9.6, height=3.6)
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


def _relative(value: float, other: float, *, tolerance: float = 0.01) -> str:
    """``"lower by 12%"``, ``"higher by 3%"`` or ``"the same within 1%"`` (value against other)."""
    if not (math.isfinite(value) and math.isfinite(other)) or other == 0:
        return "not comparable"
    change = (value - other) / abs(other)
    if abs(change) <= tolerance:
        return f"the same within {100 * tolerance:.0f}%"
    return f"{'lower' if change < 0 else 'higher'} by {100 * abs(change):.0f}%"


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
        curves = ", ".join(f"{key} {_fmt(mean[0])} -> {_fmt(mean[-1])}" + (f" ({mean.size} episodes)" if len(lengths) > 1 else "")
                           for key, mean in means.items())
        lowest = min(means, key=lambda k: means[k][-1])
        start_lowest = min(means, key=lambda k: means[k][0])
        text = (f"{setting_label(setting)} (meta: {_meta_sources(rows)}): mean on-line loss, first -> last episode: "
                f"{curves}; lowest start: {start_lowest}; lowest end: {lowest}")
        if "meta" in means and "random" in means:
            def versus(a: float, b: float) -> str:
                return f"{_fmt(a)} versus {_fmt(b)} ({_relative(a, b)})"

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


# -- Fig. 11 -----------------------------------------------------------------------------------
def _fig11_table(rows: Sequence[Row]) -> dict[str, dict[int, list[Row]]]:
    table: dict[str, dict[int, list[Row]]] = defaultdict(lambda: defaultdict(list))
    for row in rows:
        table[row.record.label][row.record.destroyed].append(row)
    return table


def _time_to_heal(record: Any) -> float | None:
    """J_s in steps of a healed one-off run, the toolkit's ``steps_to_connect``; None for a run
    that did not heal (censored at its horizon)."""
    return number(record.steps_to_connect) if record.healed else None


def js_censored(records: Iterable[Any]) -> CensoredSummary:
    """The censored summary of J_s [steps] over one-off records (:class:`one_off.Record`).

    A run that did not heal within its horizon T is censored at T, not given T as its value
    (:func:`reports.statistics.censored_summary`); with several horizons the summary is
    restricted to the smallest. Seeded: the same records give the same intervals.

    Parameters
    ----------
    records : iterable of validation.experiments.one_off.Record

    Returns
    -------
    reports.statistics.CensoredSummary
    """
    records = list(records)
    times = [_time_to_heal(record) for record in records]
    horizon = min(float(record.horizon) for record in records)
    return censored_summary(times, [t is not None for t in times], horizon, seed=0)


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
    figure, axes = _new_figure(1, 2, width=9.6, height=4.3)
    ax_steps, ax_m = axes[0]
    plotted: list[float] = []
    methods = _method_order(table)
    for index, method in enumerate(methods):
        counts = sorted(table[method])
        x = _dodge(counts, index, len(methods))
        reference = method in REFERENCE_METHODS
        style = {**_line(method, index), "markersize": 3, "linewidth": 1.2 if reference else 1.6}
        label = _plot_label(method) + (" (reference)" if reference else "")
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
            f"{_fmt(mean_a)} versus {_fmt(mean_b)} steps ({_relative(mean_a, mean_b)}); faster in {faster}, slower in "
            f"{slower}, equal in {counted(len(steps) - faster - slower, 'case')}")
    if metres:
        m_a, m_b = float(np.mean([a for a, _ in metres])), float(np.mean([b for _, b in metres]))
        text += f"; {_fmt(m_a)} versus {_fmt(m_b)} m over the {counted(len(metres), 'case')} both healed ({_relative(m_a, m_b)})"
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
        return "Records of the reference methods only: " + ", ".join(method_label(m) for m in _method_order(means)) + "."
    low, high = counts[0], counts[-1]

    def at(k: int) -> str:
        def one(summary: CensoredSummary) -> str:
            lo, hi = summary.restricted_mean_interval
            interval = f" [{_fmt(lo)}, {_fmt(hi)}]" if math.isfinite(lo) else ""
            return f"{_fmt(summary.restricted_mean)}{interval} ({summary.failures}/{summary.n} not healed)"
        return ", ".join(f"{method_label(m)} {one(summaries[m][k])}" for m in _method_order(compared) if k in compared[m])

    text = (f"Restricted mean J_s up to T [steps] with its bootstrap 95% interval at {low} destroyed: {at(low)}"
            + (f"; at {high} destroyed: {at(high)}" if high != low else "") + ". ")
    family = [m for m in _method_order(compared) if split_label(m)[0] == "crmgc"]
    others = {m: v for m, v in compared.items() if split_label(m)[0] != "crmgc" and m not in FIELD_METHODS}
    field = {m: v for m, v in compared.items() if m in FIELD_METHODS}
    for rivals in (others, field):
        if family and rivals:
            # Each CR-MGC setting against the paper's other algorithms (the paper's claim), then
            # against the field's newer methods; never against another CR-MGC setting.
            verdicts = [f"{method_label(m)}: {_lowest_at(compared[m], rivals, counts)}" for m in family]
            text += f"Against {', '.join(method_label(m) for m in _method_order(rivals))}: " + "; ".join(verdicts) + ". "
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


# -- Fig. 12 -----------------------------------------------------------------------------------
def figure_12(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Fig. 12: one destruction. (a) RUAV clusters after the UED (x-y, one colour per cluster);
    (b) GCO iterates X^k moving the RUAVs towards their centre; (c) CR-MGC straight flights from
    start to target; (d) clusters versus time steps for every method."""
    rows = read_rows(records, "fig12")
    if not rows:
        return None
    record = rows[0].record
    figure, axes = _new_figure(2, 2, width=9.0, height=8.0)
    (ax_a, ax_b), (ax_c, ax_d) = axes
    remaining = np.asarray(record.remaining, dtype=float).reshape(-1, 3)
    labels = np.asarray(record.labels, dtype=int)
    ax_a.scatter(remaining[:, 0], remaining[:, 1], c=labels, cmap="tab20", s=14, edgecolors="none")
    ax_a.set_title(f"(a) {record.clusters_at_start} RUAV clusters after the UED", fontsize=9)
    frames = [np.asarray(f, dtype=float).reshape(-1, 3) for f in record.gco_positions]
    frame_ids = record.gco_frames
    if frames:
        stack = np.stack(frames)
        for i in range(stack.shape[1]):
            ax_b.plot(stack[:, i, 0], stack[:, i, 1], color="0.7", linewidth=0.5, zorder=1)
        shades = np.linspace(0.25, 1.0, len(frames))
        for shade, frame, k in zip(shades, frames, frame_ids):
            ax_b.scatter(frame[:, 0], frame[:, 1], s=8, color=(0.12, 0.47, 0.71, float(shade)), edgecolors="none",
                         label=f"k = {k}", zorder=2)
        ax_b.legend(fontsize=6, loc="best")
    k_star = "not reached" if record.gco_k_star is None else record.gco_k_star
    ax_b.set_title(f"(b) GCO iterates ($k^*$ = {k_star})", fontsize=9)
    targets = record.targets
    method = record.trajectory_method
    if targets is not None and len(remaining):
        targets = np.asarray(targets, dtype=float).reshape(-1, 3)
        for start, end in zip(remaining, targets):
            ax_c.annotate("", xy=(end[0], end[1]), xytext=(start[0], start[1]),
                          arrowprops={"arrowstyle": "->", "color": "#d62728", "linewidth": 0.6})
        ax_c.scatter(remaining[:, 0], remaining[:, 1], s=8, color="0.5", label="start")
        ax_c.scatter(targets[:, 0], targets[:, 1], s=8, color="#d62728", label="target")
        ax_c.legend(fontsize=7)
        largest = float(np.linalg.norm(targets - remaining, axis=1).max())
        # The plan's largest flight and the displacement flown until the swarm reconnected (the
        # text's J_s [m]) differ when the UAVs reconnect before reaching their targets.
        trace = record.traces.get(method)
        flown = None if trace is None else number(trace.J_s_m)
        ax_c.set_title(f"(c) {method_label(method)} flights: largest planned {largest:.0f} m, flown "
                       + (f"{flown:.0f} m until connected" if flown is not None else "n/a"), fontsize=9)
    else:
        ax_c.text(0.5, 0.5, f"no {method_label(method)} plan stored", ha="center", va="center", transform=ax_c.transAxes)
        ax_c.set_title(f"(c) {method_label(method)} flights", fontsize=9)
    for ax in (ax_a, ax_b, ax_c):
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.2)
    traces = record.traces
    for index, name in enumerate(_method_order(traces)):
        clusters = _series(traces[name].clusters)
        line = _line(name, index)
        ax_d.step(np.arange(len(clusters)), clusters, where="post", color=line["color"], linestyle=line["linestyle"],
                  label=_plot_label(name), linewidth=1.2)
    ax_d.set_xscale("symlog", linthresh=10)
    ax_d.set_xlabel("time step")
    ax_d.set_ylabel("clusters")
    ax_d.set_title("(d) clusters versus time", fontsize=9)
    ax_d.grid(alpha=0.3)
    if traces:
        ax_d.legend(fontsize=7)
    return figure


def measure_12(records: Iterable[Mapping[str, Any]]) -> str:
    """One line: clusters after the UED, the planned method's largest displacement, who connects first."""
    rows = read_rows(records, "fig12")
    if not rows:
        return "No records."
    record = rows[0].record
    traces = record.traces
    method = record.trajectory_method
    steps = {name: t.steps_to_connect for name, t in traces.items()}
    healed = {name: s for name, s in steps.items() if s is not None}
    k_star = "not reached (no connected iterate)" if record.gco_k_star is None else record.gco_k_star
    text = f"{record.clusters_at_start} clusters after the UED; GCO k* = {k_star}; "
    trace = traces.get(method)
    if trace is None:
        text += f"{method_label(method)} did not run"
    else:
        connected = trace.steps_to_connect
        text += f"{method_label(method)} largest displacement {_fmt(number(trace.J_s_m))} m"
        text += f", connected at step {connected}" if connected is not None else ", connected never (not healed)"
    if healed:
        first = min(healed.values())
        winners = [method_label(n) for n, s in healed.items() if s == first]
        text += f"; first to connect: {', '.join(winners)} (step {first})"
    unhealed = sorted(method_label(n) for n, s in steps.items() if s is None)
    if unhealed:
        text += f"; not healed within the horizon: {', '.join(unhealed)}"
    variants = [n for n in _method_order(traces) if split_label(n)[0] == split_label(method)[0] and n != method]
    if variants:
        def said(name: str) -> str:
            trace = traces[name]
            connected = trace.steps_to_connect
            return (f"{method_label(name)} {_fmt(number(trace.J_s_m))} m, "
                    + (f"step {connected}" if connected is not None else "not healed"))

        text += "; under the other settings (largest displacement, connected at): " + ", ".join(said(n) for n in variants)
    return text + "."


# -- Figs. 13-16 -------------------------------------------------------------------------------
def _general_rows(records: Iterable[Mapping[str, Any]]) -> list[Row]:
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
    rows = _general_rows(records)
    scenario = _shown_scenario(rows)
    if scenario is None:
        return None
    events = _events(rows, scenario)
    figure, axes = _new_figure(1, 2, width=9.6, height=4.4)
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
        for index, method in enumerate(_method_order(by_method)):
            clusters = _series(by_method[method].clusters)
            line = _line(method, index)
            ax.step(np.arange(len(clusters)), clusters, where="post", color=line["color"], linestyle=line["linestyle"],
                    label=_plot_label(method), linewidth=1.1)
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
    rows = _general_rows(records)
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


def reconnection_episodes(record: Any) -> list[tuple[int, bool, int]]:
    """The times to reconnect of one general-UED run, one per destruction that disconnected it.

    After a destruction at step s that leaves more than one cluster, the time to reconnect is
    the first t > s with one cluster, minus s. The run is watched until the step before the
    next destruction (or until T); a run still disconnected then is censored there -- not
    given the window as its value.

    Parameters
    ----------
    record : validation.experiments.general_ued.Record

    Returns
    -------
    list of (time, reconnected, window)
        ``time``: steps to reconnect, or the censoring time (the steps watched) when not
        reconnected; ``window``: the steps watched.
    """
    clusters = _series(record.clusters)
    last = len(clusters) - 1
    steps = sorted(int(step) for step, _ in record.events)
    out = []
    for i, start in enumerate(steps):
        if start > last or not clusters[start] > 1:  # NaN or one cluster: nothing to heal
            continue
        end = steps[i + 1] - 1 if i + 1 < len(steps) else last  # the next destruction hides a reconnection at its step
        window = end - start
        if window < 1:
            continue
        healed = np.nonzero(clusters[start + 1:end + 1] == 1)[0]
        out.append((int(healed[0]) + 1, True, window) if len(healed) else (window, False, window))
    return out


def reconnection_censored(records: Iterable[Any]) -> CensoredSummary | None:
    """The censored summary of the times to reconnect (:func:`reconnection_episodes`) of
    general-UED records; None when no destruction disconnected them.

    The restriction T is the longest window watched among the episodes; beyond a shorter
    window the Kaplan-Meier curve uses the episodes still watched (and is held at its last
    value beyond the last one). Seeded: the same records give the same intervals.
    """
    episodes = [episode for record in records for episode in reconnection_episodes(record)]
    if not episodes:
        return None
    horizon = max(window for _, _, window in episodes)
    return censored_summary([t for t, _, _ in episodes], [h for _, h, _ in episodes], horizon, seed=0)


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
    values = _jc_values(_general_rows(records))
    if not any(values.values()):
        return None
    figure, axes = _new_figure(1, 2, width=9.6, height=4.2)
    for ax, information, title in zip(axes[0], ("global", "monitoring"), (r"Fig. 15: $J_c^G$, global information", r"Fig. 16: $J_c$, monitoring mechanism")):
        by_method = values.get(information, {})
        methods = _method_order(by_method)
        if methods:
            data = [by_method[m] for m in methods]
            ax.boxplot(data, showmeans=True, meanprops={"marker": "D", "markerfacecolor": "white", "markeredgecolor": "black"})
            ax.set_xticks(range(1, len(methods) + 1), [_plot_label(m) for m in methods], **_TICKS)
            rng = np.random.default_rng(0)  # fixed jitter: the same records give the same picture
            for position, (method, points) in enumerate(zip(methods, data), start=1):
                ax.scatter(position + rng.uniform(-0.12, 0.12, len(points)), points, s=9, color=_color(method), alpha=0.7, zorder=3)
        else:
            ax.text(0.5, 0.5, "no records", ha="center", va="center", transform=ax.transAxes)
        ax.set_title(title, fontsize=9)
        ax.set_ylabel("connected time step ratio")
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3, axis="y")
    return figure


def measure_15_16(records: Iterable[Mapping[str, Any]]) -> str:
    """One line: mean J_c^G and J_c per method and J_c(CR-MGCM) / J_c^G(CR-MGCM_glob)."""
    values = _jc_values(_general_rows(records))
    if not any(values.values()):
        return "No records."
    parts = []
    for information, symbol in (("global", "J_c^G"), ("monitoring", "J_c")):
        by_method = values.get(information, {})
        if by_method:
            means = {m: float(np.mean(v)) for m, v in by_method.items()}
            best = max(means, key=means.get)
            parts.append(
                f"mean {symbol}: " + ", ".join(f"{method_label(m)} {means[m]:.3f}" for m in _method_order(means))
                + f" (largest: {method_label(best)})"
            )
    ratios = []
    for setting in _SETTING_ORDER:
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
    rows = _general_rows(records)
    for information in ("global", "monitoring"):
        by_method: dict[str, list[Any]] = defaultdict(list)
        for row in rows:
            if row.record.information == information:
                by_method[row.record.label].append(row.record)
        for method in _method_order(by_method):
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


# -- Fig. 17 -----------------------------------------------------------------------------------
def _online_times(records: Iterable[Mapping[str, Any]]) -> dict[str, list[float]]:
    records = list(records or ())
    out: dict[str, list[float]] = defaultdict(list)
    for row in read_rows(records, "fig11"):
        value = number(row.record.online_time_per_step_s)
        if value is not None:
            out[row.record.label].append(value)
    for row in _general_rows(records):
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
    methods = _method_order(times)
    figure, axes = _new_figure(width=min(9.6, 3.0 + 0.45 * len(methods)), height=3.8)
    ax = axes[0, 0]
    means = [float(np.mean(times[m])) for m in methods]
    lows = [m - min(times[name]) for m, name in zip(means, methods)]
    highs = [max(times[name]) - m for m, name in zip(means, methods)]
    bars = ax.bar(range(len(methods)), means, color=[_color(m, i) for i, m in enumerate(methods)],
                  yerr=[lows, highs], capsize=3, ecolor="0.3")
    for bar, method in zip(bars, methods):
        if method in REFERENCE_METHODS:
            bar.set_hatch("//")
            bar.set_alpha(0.6)
    ax.set_xticks(range(len(methods)), [_plot_label(m) for m in methods], **_TICKS)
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
    text = "Mean on-line time per step: " + ", ".join(f"{method_label(m)} {_fmt(means[m])} s" for m in _method_order(means))
    if "crmgc" in means and means["crmgc"] > 0:
        ratios = [f"{method_label(m)} x{means[m] / means['crmgc']:.2g}" for m in _method_order(means) if m != "crmgc"]
        text += "; relative to CR-MGC: " + ", ".join(ratios)
    return text + "."


# -- gap study ---------------------------------------------------------------------------------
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
    planners = _method_order({r.planner for r in rows})
    figure, axes = _new_figure(1, 2, width=9.6, height=3.8)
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
        ax.set_xticks(range(1, len(planners) + 1), labels, **{**_TICKS, "fontsize": 7})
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
    planners = _method_order({r.planner for r in rows})
    medians = []
    for planner in planners:
        values = [number(r.ratio_to_bound) for r in rows if r.planner == planner]
        finite = [v for v in values if v is not None]
        medians.append(f"{method_label(planner)} {_fmt(float(np.median(finite))) if finite else 'n/a'}")
    best_by: dict[str, int] = defaultdict(int)
    instances = 0
    for row in read_rows(records, "gaps"):
        if row.record.rows:
            instances += 1
            best_by[str(row.record.rows[0].best_known_by)] += 1
    best = ", ".join(f"{method_label(p)} {c}" for p, c in sorted(best_by.items(), key=lambda item: -item[1]))
    return (f"Median J_s / bound: {', '.join(medians)}; best known plan of the {counted(instances, 'instance')} found "
            f"by: {best}.")


# -- the catalogue -----------------------------------------------------------------------------
@dataclass(frozen=True)
class FigureSpec:
    """One figure of the report.

    Attributes
    ----------
    key : str
        Identifier (HTML anchor), e.g. ``"fig11"``.
    label : str
        The paper's figure number, e.g. ``"Fig. 11"``.
    title : str
        Short title.
    experiments : tuple of str
        Store experiments the figure reads.
    spec_name : str
        Name of the :class:`validation.experiments.ExperimentSpec` whose ``paper_says`` applies.
    draw : callable
        ``draw(records) -> Figure | None``.
    measure : callable
        ``measure(records) -> str``: what the records show, in one line.
    caption : str
        How the figure is drawn, including how missing values (None) are counted.
    """

    key: str
    label: str
    title: str
    experiments: tuple[str, ...]
    spec_name: str
    draw: Callable[[Iterable[Mapping[str, Any]]], Figure | None]
    measure: Callable[[Iterable[Mapping[str, Any]]], str]
    caption: str


FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec("fig6", "Fig. 6", "Clusters of the virtual RUAV graph versus c", ("fig6",), "fig6", figure_6, measure_6,
               "Mean number of clusters of the VRG with d_v = 120 + c (d_min - 120), d_min from Algorithm 1, one line per "
               "destroyed count (log scale). Dotted: c = 1; dashed: one cluster."),
    FigureSpec("fig7", "Fig. 7", "GCO: k* and L_max versus eta (epsilon = 1)", ("fig7",), "fig7", figure_7, measure_7,
               "The virtual distance is eq. (15) in its swapped reading, d_v = (1 - eta) d_min + eta d_max, the one "
               "under which Sec. V-B's trends hold (the printed reading mirrors these curves about eta = 0.5; the claims "
               "ledger's eta-reading entry runs both). Means of k* and L_max are taken over converged runs only (a run "
               "that hit the iteration bound or diverged has neither k* nor L_max); the right panel gives the share of "
               "runs that did not converge."),
    FigureSpec("fig8", "Fig. 8", "GCO: k* and L_max versus epsilon (eta = 0.3)", ("fig8",), "fig8", figure_8, measure_8,
               "As Fig. 7. Values of epsilon at which some run diverged are shaded red (crosses in the right panel); the "
               "dotted line is the theoretical bound epsilon = 1."),
    FigureSpec("fig9", "Fig. 9", "Meta-learning loss of the mGCNs", ("fig9",), "fig9", figure_9, measure_9,
               "Loss per meta episode of each stored mGCN (support and query sets); black: mean over the stored n. One row per "
               "setting: the paper's (preset paper, the printed gradient update) and the authors' code's (preset "
               "reference-code, its Adam-delta update)."),
    FigureSpec("fig10", "Fig. 10", "On-line loss from meta, pre-trained and random parameters", ("fig10",), "fig10", figure_10, measure_10,
               "Mean over the stored instances of the on-line loss per episode; bands from the smallest to the largest run. "
               "Left: the paper's settings (M = 50), meta parameters from the shipped store; right: the authors' code's "
               "settings (up to 1000 episodes with its early stop, so curves end where the runs stopped), meta parameters "
               "trained in the trial. The pre-trained start is trained in the trial under both."),
    FigureSpec("fig11", "Fig. 11", "J_s versus the number of destroyed UAVs", ("fig11",), "fig11", figure_11, measure_11,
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
               "authors' code's settings (preset reference-code)."),
    FigureSpec("fig12", "Fig. 12", "One destruction of 100 UAVs", ("fig12",), "fig12", figure_12, measure_12,
               "(a) RUAV clusters (x-y projection); (b) GCO iterates, light grey: paths of each RUAV; (c) straight flights "
               "start -> target of the planned method; (d) clusters per time step of every method, CR-MGC under the four "
               "settings of Fig. 11 (symmetric log time axis)."),
    FigureSpec("fig13_14", "Figs. 13-14", "General UED: clusters versus time", ("fig15_16",), "fig15_16", figure_13_14, measure_13_14,
               "Clusters per time step of each method under one general UED (general-01 when stored), with global information "
               "(Fig. 13, CR-MGCM_glob) and with the monitoring mechanism (Fig. 14, CR-MGCM). CR-MGCM and CR-MGCM_glob under "
               "the toolkit's default, the paper's settings (preset paper, shipped meta initialisation) and the authors' "
               "code (its CR-MGCM variant, its GCN settings, ghost relays in the monitoring mechanism)."),
    FigureSpec("fig15_16", "Figs. 15-16", "General UEDs: connected time step ratio", ("fig15_16",), "fig15_16", figure_15_16, measure_15_16,
               "Box plots over the stored scenarios (whiskers 1.5 IQR, diamond: mean, dots: scenarios) of J_c^G (global "
               "information) and J_c (monitoring mechanism); CR-MGCM and CR-MGCM_glob under the three settings of Figs. "
               "13-14. J_c is a share of steps, not a time averaged over runs; the times to reconnect after each "
               "disconnecting destruction are summarised below the figure and in the J_c table with censoring (a run "
               "still disconnected at the next destruction or at T is censored there): restricted mean with its bootstrap "
               "95% interval, not reconnected k/n."),
    FigureSpec("fig17", "Fig. 17", "On-line execution time per step", ("fig11", "fig15_16"), "fig11", figure_17, measure_17,
               "Mean on-line time per time step (log scale; whiskers: min-max) from the one-off runs of Fig. 11; CR-MGCM and "
               "CR-MGCM_glob from the general-UED runs, each method under each of its settings. Hatched: our reference "
               "methods. Times are of this machine."),
    FigureSpec("gap-study", "Gap study (ours)", "Optimality gaps against certified bounds", ("gaps",), "gaps", figure_gaps, measure_gaps,
               "Per planner, over the stored instances: J_s [m] divided by the best certified lower bound (>= 1 for any "
               "connected plan), and the gap to the best known plan. Plans that are not connected have no ratio (n/a)."),
)
