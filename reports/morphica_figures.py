"""The figure of "Against MORPHICA's N = 1,000 table": RMST against D with the physical limit shaded.

Drawn from the comparison table (:func:`reports.morphica_tables.morphica_comparison`) and the
limit summary (:func:`reports.morphica_tables.limit_summary`), which read only stored records.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

__all__ = ["morphica_figure"]


def morphica_figure(table: pd.DataFrame, limits: pd.DataFrame) -> Figure | None:
    """The toolkit's RMST per label (solid, with its 95% interval), the published RMST of the same
    method (dashed), and the band of the best possible recovery step (the limit brackets' means),
    against the destroyed count, on a log scale. None when there is nothing to draw.

    Parameters
    ----------
    table : DataFrame
        :func:`reports.morphica_tables.morphica_comparison`.
    limits : DataFrame
        :func:`reports.morphica_tables.limit_summary`.
    """
    if (table is None or table.empty) and (limits is None or limits.empty):
        return None
    from reports.styles import method_colour, method_label

    figure = Figure(figsize=(7.4, 4.2), constrained_layout=True)
    ax = figure.subplots()
    if limits is not None and not limits.empty:
        frame = limits.sort_values("destroyed")
        # The brackets' lower ends can be 0 steps (a case one move from connected): the band is
        # drawn from 1 so that the log axis keeps it.
        low = np.maximum(frame["limit_low"].to_numpy(), 1.0)
        ax.fill_between(frame["destroyed"], low, np.maximum(frame["limit_high"].to_numpy(), low),
                        color="#2ca02c", alpha=0.25, step=None, label="physical limit (certified bracket)")
        ax.plot(frame["destroyed"], np.maximum(frame["limit_high"].to_numpy(), 1.0), color="#2ca02c", lw=0.8)
    if table is not None and not table.empty:
        for label, part in table.groupby("label", sort=True):
            part = part.sort_values("destroyed")
            colour = method_colour(label)
            errors = np.vstack([part["rmst"] - part["rmst_low"], part["rmst_high"] - part["rmst"]])
            ax.errorbar(part["destroyed"], part["rmst"], yerr=np.maximum(errors, 0.0), color=colour, marker="o", ms=3,
                        lw=1.2, capsize=2, label=f"toolkit: {method_label(label)}")
            published = part.dropna(subset=["published_rmst"])
            if not published.empty and label == published["label"].iloc[0] and not label.endswith("-paper"):
                ax.plot(published["destroyed"], published["published_rmst"], color=colour, ls="--", lw=1.0, alpha=0.8,
                        label=f"published: {published['published_method'].iloc[0]}")
    ax.set_yscale("log")
    ax.set_xlabel("destroyed UAVs D (of 1,000)")
    ax.set_ylabel("recovery step (RMST, censored at 1,799)")
    ax.axhline(1799, color="0.5", lw=0.6, ls=":")
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=6.5, loc="lower right", ncol=2, framealpha=0.85)
    figure.suptitle("Against MORPHICA's N = 1,000 table: recovery steps and the physical limit", fontsize=10)
    return figure
