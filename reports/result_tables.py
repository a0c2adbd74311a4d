"""The report's "Result tables": the tables of J_s (Fig. 11) and J_c (Figs. 15-16), declared by the
experiments whose records they read (``Experiment.tables`` of :mod:`validation.experiments.one_off`
and :mod:`validation.experiments.general_ued`) and built by :mod:`reports.tables`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import pandas as pd
from markupsafe import Markup

from reports import tables
from reports.figure_spec import TableSpec
from reports.page import label_methods

__all__ = ["JC_TABLE", "JS_CENSORED_TABLE", "JS_METRE_TABLE", "JS_TABLE", "RECONNECT_TABLE"]


def _jc(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    # Two tables of one frame: fourteen columns do not fit a printed page.
    return label_methods(tables.jc_summary(records), "method").drop(columns=list(tables.RECONNECT_COLUMNS), errors="ignore")


def _reconnect(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    frame = label_methods(tables.jc_summary(records), "method")
    return frame[[c for c in ("method", "information", *tables.RECONNECT_COLUMNS) if c in frame]]


JS_TABLE = TableSpec(
    "js", "J_s [time steps] per destroyed count and method (Fig. 11)", ("fig11",), tables.js_summary_wide,
    Markup('J_s in steps to connect (<a href="#steps-convention">the report\'s one convention</a>). A run that did not '
           "heal within the horizon T is censored at T: each cell is the restricted mean up to T [its percentile-bootstrap "
           "95% interval]; in brackets, healed runs / runs."),
    "No Fig. 11 records.", labels={"destroyed": "destroyed"})
JS_CENSORED_TABLE = TableSpec(
    "js_censored", "J_s [time steps] with censoring (Fig. 11)", ("fig11",), tables.js_censored_table,
    Markup("Per destroyed count and method: runs not healed within T, k/n, with the Wilson 95% interval of k/n; the "
           "restricted mean up to T (the area under the Kaplan-Meier curve of runs not yet healed, the mean of min(J_s, T)) "
           'with its bootstrap 95% interval; the Kaplan-Meier median with its interquartile range ("&gt; T" where fewer '
           "than that share healed within T); and the paper's capped mean, a run not healed counted as T. With every run "
           "censored at T the restricted and the capped mean are the same number; the restricted mean says what it is."),
    "No Fig. 11 records.")
JS_METRE_TABLE = TableSpec(
    "J_s_m", "J_s [m] per destroyed count and method (Fig. 11)", ("fig11",),
    lambda records: tables.js_summary_wide(records, unit="m"),
    "Mean largest displacement at reconnection, over healed runs only (an en dash: no run healed).",
    "No Fig. 11 records.")
JC_TABLE = TableSpec(
    "jc", "J_c per method and information (Figs. 15-16)", ("fig15_16",), _jc,
    'Over the general-UED scenarios; "global" rows are J_c^G. Times to reconnect: after each destruction that '
    "disconnected the swarm, the steps until one cluster again, censored at the step before the next destruction or at T "
    "(a run still disconnected is censored, not given its window); restricted to T', the longest window watched.",
    "No general-UED records.")
RECONNECT_TABLE = TableSpec(
    "reconnect", None, ("fig15_16",), _reconnect,
    "Times to reconnect after each destruction that disconnected the swarm, per method and information:",
    "No general-UED records.")
