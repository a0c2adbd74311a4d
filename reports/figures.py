"""The paper's figures (Sec. V), redrawn from stored campaign records only: the figures' catalogue.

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

The figures live in one module per report section: :mod:`reports.gco_figures` (Figs. 6-8),
:mod:`reports.gcn_figures` (Figs. 9-10), :mod:`reports.one_off_figures` (Fig. 11),
:mod:`reports.single_destruction_figures` (Fig. 12), :mod:`reports.general_figures` (Figs.
13-16), :mod:`reports.timing_figures` (Fig. 17) and :mod:`reports.gap_figures` (the gap study);
how methods are named, coloured and ordered is :mod:`reports.styles`, and the censored
statistics of J_s and of the times to reconnect :mod:`reports.censoring`. This module re-exports
their public names.
"""

from __future__ import annotations

from typing import Any

from reports.censoring import js_censored, reconnection_censored, reconnection_episodes
from reports.figure_spec import FigureSpec, report_figures
from reports.gap_figures import figure_gaps, measure_gaps
from reports.gcn_figures import figure_9, figure_10, measure_9, measure_10
from reports.gco_figures import (
    figure_6,
    figure_7,
    figure_8,
    measure_6,
    measure_7,
    measure_8,
)
from reports.general_figures import figure_13_14, figure_15_16, measure_13_14, measure_15_16
from reports.one_off_figures import figure_11, measure_11
from reports.records import series as _series
from reports.single_destruction_figures import figure_12, measure_12
from reports.styles import (
    DEFAULT_SETTING_LABEL,
    FIELD_METHODS,
    REFERENCE_METHODS,
    VARIANT_COLOURS,
    VARIANT_LABELS,
    _style,
    figure_png,
    method_label,
    setting_label,
    split_label,
)
from reports.styles import format_value as _fmt
from reports.styles import method_colour as _color
from reports.styles import method_line as _line
from reports.styles import method_order as _method_order
from reports.styles import new_figure as _new_figure
from reports.styles import plot_label as _plot_label
from reports.timing_figures import figure_17, measure_17

__all__ = [
    "FigureSpec",
    "FIGURES",
    "report_figures",
    "FIELD_METHODS",
    "REFERENCE_METHODS",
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

#: The private names the siblings imported before the split (tests and other branches still
#: use them), kept as aliases of the public ones.
_PRIVATE_ALIASES = (_series, _fmt, _color, _line, _method_order, _new_figure, _plot_label, _style)



def __getattr__(name: str) -> Any:
    # FIGURES follows the experiments' declarations (each names its figures), in the report's order.
    if name == "FIGURES":
        return report_figures()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
