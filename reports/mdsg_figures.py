"""The figure of "Against the MDSG logs": capped mean steps per destroyed count, toolkit and logs.

Drawn from the comparison table (:func:`reports.mdsg_tables.mdsg_comparison`), which reads only
stored records and the shipped logs.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

from typing import Any  # noqa: E402

import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

__all__ = ["mdsg_figure"]


def mdsg_figure(table: pd.DataFrame) -> Figure | None:
    """One panel per logged method: the toolkit's capped mean (solid, per label) and the logs'
    capped mean on the same cases (dashed) and over all their cases (dotted) against the
    destroyed count. None when the table is empty.

    Parameters
    ----------
    table : DataFrame
        :func:`reports.mdsg_tables.mdsg_comparison`.
    """
    if table is None or table.empty:
        return None
    from reports.styles import method_colour, method_label

    methods = sorted(table["log_method"].unique())
    columns = min(4, len(methods))
    rows = (len(methods) + columns - 1) // columns
    figure = Figure(figsize=(2.25 * columns + 0.6, 2.2 * rows + 1.1), constrained_layout=True)
    axes = figure.subplots(rows, columns, squeeze=False, sharex=True, sharey=True)
    legend: dict[str, Any] = {}
    for index, method in enumerate(methods):
        ax = axes[index // columns][index % columns]
        frame = table[table["log_method"] == method].sort_values("destroyed")
        for label, part in frame.groupby("label", sort=True):
            ax.plot(part["destroyed"], part["toolkit_capped_mean"], marker="o", ms=4, color=method_colour(label),
                    label=f"toolkit: {method_label(label)}")
        logs = frame.drop_duplicates("destroyed")
        ax.plot(logs["destroyed"], logs["logs_capped_mean"], "k--", marker="x", ms=4, label="logs, same cases")
        ax.plot(logs["destroyed"], logs["logs_mean_all"], "k:", marker="+", ms=4, label="logs, all cases")
        ax.set_title(method, fontsize=9)
        ax.set_ylim(0, 520)
        ax.grid(alpha=0.3)
        # One legend for the figure, below the panels: inside a panel it covers the points.
        for handle, text in zip(*ax.get_legend_handles_labels()):
            legend.setdefault(text, handle)
    counts = sorted(table["destroyed"].unique())
    if len(counts) == 1:  # a single count: the points sit mid-panel with a tick at the count only
        for ax in axes.flat:
            ax.set_xlim(counts[0] - 10, counts[0] + 10)
            ax.set_xticks(counts)
    for index in range(len(methods), rows * columns):
        axes[index // columns][index % columns].set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("destroyed UAVs")
    for row in axes:
        row[0].set_ylabel("mean steps (499 = never)")
    figure.legend(list(legend.values()), list(legend), loc="outside lower center", ncol=min(4, len(legend)), fontsize=7,
                  frameon=False)
    # On two lines: a figure of one or two panels is narrower than the title on one.
    figure.suptitle("Against the MDSG logs: capped mean steps to reconnect\n(MDSG swarm, 2-D)", fontsize=10)
    return figure
