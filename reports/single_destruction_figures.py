"""Fig. 12, drawn from the stored record of ``fig12``: one destruction of 100 UAVs, the GCO's
iterates, the planned flights and every method's clusters per step.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from reports.records import number, read_rows, series
from reports.styles import format_value, method_label, method_line, method_order, new_figure, plot_label, split_label
from reports.figure_spec import FigureSpec

__all__ = [
    "FIGURE_12",
    "figure_12",
    "measure_12",
]


def figure_12(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Fig. 12: one destruction. (a) RUAV clusters after the UED (x-y, one colour per cluster);
    (b) GCO iterates X^k moving the RUAVs towards their centre; (c) CR-MGC straight flights from
    start to target; (d) clusters versus time steps for every method."""
    rows = read_rows(records, "fig12")
    if not rows:
        return None
    record = rows[0].record
    figure, axes = new_figure(2, 2, width=9.0, height=8.0)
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
    for index, name in enumerate(method_order(traces)):
        clusters = series(traces[name].clusters)
        line = method_line(name, index)
        ax_d.step(np.arange(len(clusters)), clusters, where="post", color=line["color"], linestyle=line["linestyle"],
                  label=plot_label(name), linewidth=1.2)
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
        text += f"{method_label(method)} largest displacement {format_value(number(trace.J_s_m))} m"
        text += f", connected at step {connected}" if connected is not None else ", connected never (not healed)"
    if healed:
        first = min(healed.values())
        winners = [method_label(n) for n, s in healed.items() if s == first]
        text += f"; first to connect: {', '.join(winners)} (step {first})"
    unhealed = sorted(method_label(n) for n, s in steps.items() if s is None)
    if unhealed:
        text += f"; not healed within the horizon: {', '.join(unhealed)}"
    variants = [n for n in method_order(traces) if split_label(n)[0] == split_label(method)[0] and n != method]
    if variants:
        def said(name: str) -> str:
            trace = traces[name]
            connected = trace.steps_to_connect
            return (f"{method_label(name)} {format_value(number(trace.J_s_m))} m, "
                    + (f"step {connected}" if connected is not None else "not healed"))

        text += "; under the other settings (largest displacement, connected at): " + ", ".join(said(n) for n in variants)
    return text + "."


FIGURE_12 = FigureSpec("fig12", "Fig. 12", "One destruction of 100 UAVs", ("fig12",), "fig12", figure_12, measure_12,
    "(a) RUAV clusters (x-y projection); (b) GCO iterates, light grey: paths of each RUAV; (c) straight flights "
    "start -> target of the planned method; (d) clusters per time step of every method, CR-MGC under the four "
    "settings of Fig. 11 (symmetric log time axis).")
