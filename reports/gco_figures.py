"""Figs. 6-8, drawn from the stored records of ``fig6``, ``fig7`` and ``fig8``: the virtual RUAV
graph's clusters versus c, and the GCO's k* and L_max versus eta and epsilon.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from reports.evidence import counted
from reports.records import Row, finite_mean, number, read_rows
from reports.styles import format_value, method_colour, new_figure
from reports.figure_spec import FigureSpec

__all__ = [
    "FIGURE_6",
    "FIGURE_7",
    "FIGURE_8",
    "figure_6",
    "figure_7",
    "figure_8",
    "measure_6",
    "measure_7",
    "measure_8",
    "sorted_keys",
]


def _sweep(rows: Sequence[Row]) -> dict[int, dict[float, list[tuple[float | None, float | None, str]]]]:
    """destroyed -> grid value -> [(k*, L_max, reason)] for the GCO sweeps of Figs. 7 and 8."""
    out: dict[int, dict[float, list]] = defaultdict(lambda: defaultdict(list))
    for row in rows:
        sweep = row.record
        for value, k, length, reason in zip(sweep.grid, sweep.k_star, sweep.L_max_m, sweep.reason):
            out[sweep.destroyed][float(value)].append((number(k), number(length), reason))
    return out


def sorted_keys(mapping: Mapping[Any, Any]) -> list[Any]:
    return sorted(mapping, key=lambda key: (key is None, key if key is not None else 0))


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
    figure, axes = new_figure(width=6.4, height=3.6)
    ax = axes[0, 0]
    for index, destroyed in enumerate(sorted_keys(table)):
        cs = sorted(table[destroyed])
        runs = len(table[destroyed][cs[0]])
        ax.plot(cs, [np.mean(table[destroyed][c]) for c in cs], marker="o", markersize=3.5,
                color=method_colour("", index), label=f"{destroyed} destroyed ({counted(runs, 'run')})")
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
    for destroyed in sorted_keys(table):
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


def _gco_sweep_figure(records: Iterable[Mapping[str, Any]], experiment: str, symbol: str) -> Figure | None:
    sweep = _sweep(read_rows(records, experiment))
    if not sweep:
        return None
    figure, axes = new_figure(1, 3, width=9.6, height=3.3)
    ax_k, ax_l, ax_share = axes[0]
    all_values: dict[float, list] = defaultdict(list)
    diverged_at: set[float] = set()
    for index, destroyed in enumerate(sorted_keys(sweep)):
        grid = sorted(sweep[destroyed])
        colour = method_colour("", index)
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
        f"Over all destroyed counts, mean k* goes from {format_value(k_mean[grid[0]])} ({symbol} = {grid[0]:g}) to "
        f"{format_value(k_mean[grid[-1]])} ({symbol} = {grid[-1]:g}); mean L_max is smallest at {symbol} = "
        f"{'n/a' if best is None else f'{best:g}'} ({format_value(l_mean.get(best))} m); "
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


FIGURE_6 = FigureSpec("fig6", "Fig. 6", "Clusters of the virtual RUAV graph versus c", ("fig6",), "fig6", figure_6, measure_6,
    "Mean number of clusters of the VRG with d_v = 120 + c (d_min - 120), d_min from Algorithm 1, one line per "
    "destroyed count (log scale). Dotted: c = 1; dashed: one cluster.")


FIGURE_7 = FigureSpec("fig7", "Fig. 7", "GCO: k* and L_max versus eta (epsilon = 1)", ("fig7",), "fig7", figure_7, measure_7,
    "The virtual distance is eq. (15) in its swapped reading, d_v = (1 - eta) d_min + eta d_max, the one "
    "under which Sec. V-B's trends hold (the printed reading mirrors these curves about eta = 0.5; the claims "
    "ledger's eta-reading entry runs both). Means of k* and L_max are taken over converged runs only (a run "
    "that hit the iteration bound or diverged has neither k* nor L_max); the right panel gives the share of "
    "runs that did not converge.")


FIGURE_8 = FigureSpec("fig8", "Fig. 8", "GCO: k* and L_max versus epsilon (eta = 0.3)", ("fig8",), "fig8", figure_8, measure_8,
    "As Fig. 7. Values of epsilon at which some run diverged are shaded red (crosses in the right panel); the "
    "dotted line is the theoretical bound epsilon = 1.")
