"""The report page's building blocks: tables of display strings, methods under their names,
figures inlined as PNG with their provenance. :mod:`reports.html` and the experiments' section
builders (:attr:`validation.experiments.base.ReportSection.context`) share them.
"""

from __future__ import annotations

import base64
from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd

from reports import tables as _tables
from reports.evidence import number_text
from reports.figure_spec import FigureSpec
from reports.styles import figure_png, method_label

__all__ = ["WIDEST_FIGURE_IN", "cell_text", "column_label", "display_table", "figure_entry", "label_methods",
           "section_image"]

#: Width [in] of the widest figure, printed across the full text width.
WIDEST_FIGURE_IN = 9.6


def cell_text(value: Any) -> str:
    """Display text of one table cell; None / NaN become an en dash."""
    if value is None or (isinstance(value, float) and value != value):
        return "\u2013"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return number_text(value)
    return str(value)


#: Readable column headers (they must be able to wrap in a printed table).
COLUMN_LABELS = {
    "n_remaining": "RUAVs",
    "J_s_m": "J_s [m]",
    "median_J_s_m": "median J_s [m]",
    "connected_share": "connected share",
    "median_ratio_to_bound": "median J_s / bound",
    "worst_ratio_to_bound": "worst J_s / bound",
    "ratio_to_bound": "J_s / bound",
    "median_gap_to_best": "median gap to best (fraction)",
    "worst_gap_to_best": "worst gap to best (fraction)",
    "gap_to_best": "gap to best (fraction)",
    "median_wall_time_s": "median wall time [s]",
    "wall_time_s": "wall time [s]",
    "lower_bound": "lower bound [m]",
    "lower_bound_name": "bound from",
    "mean_J_c": "mean J_c",
    "median_J_c": "median J_c",
    "min_J_c": "min J_c",
    "max_J_c": "max J_c",
    "mean_steps_connected": "mean steps connected",
    "mean_online_time_per_step_s": "mean on-line time per step [s]",
    "median_online_time_per_step_s": "median on-line time per step [s]",
    "mean_plan_time_s": "mean planning time [s]",
    "mean_first_decision_time_s": "mean first decision time [s]",
}


def column_label(name: str) -> str:
    return COLUMN_LABELS.get(name, name.replace("_", " ") if not name.startswith(("J_", "mean_J_")) else name)


def display_table(frame: pd.DataFrame, *, labels: Mapping[str, str] | None = None) -> dict[str, Any] | None:
    """A DataFrame as ``{"columns": [...], "rows": [[...]]}`` of display strings (None if empty)."""
    if frame is None or frame.empty:
        return None
    labels = labels or {}
    columns = [labels.get(str(c), column_label(str(c))) for c in frame.columns]
    rows = [[cell_text(value) for value in row] for row in frame.itertuples(index=False, name=None)]
    return {"columns": columns, "rows": rows}


def label_methods(frame: pd.DataFrame, column: str) -> pd.DataFrame:
    if frame.empty or column not in frame:
        return frame
    """``frame`` with the method labels of ``column`` under their display names (:func:`reports.styles.method_label`)."""
    frame = frame.copy()
    frame[column] = [method_label(str(v)) for v in frame[column]]
    return frame


def figure_entry(spec: FigureSpec, ok: Sequence[Mapping[str, Any]], failed: Sequence[Mapping[str, Any]],
                 specs: Mapping[str, Any], store_path: str) -> dict[str, Any]:
    """What the page shows of one figure: its image (or the error that kept it from being drawn),
    its measure, caption, the paper's statement (from ``specs``, the experiments' specs by name) and
    the provenance of the records it reads."""
    used = [r for r in ok if r.get("experiment") in spec.experiments]
    failures = [r for r in failed if r.get("experiment") in spec.experiments]
    entry: dict[str, Any] = {
        "key": spec.key,
        "label": spec.label,
        "title": spec.title,
        "caption": spec.caption,
        "paper_says": getattr(specs.get(spec.spec_name), "paper_says", None) or "(no experiment spec for this figure)",
        "experiments": ", ".join(spec.experiments),
        "records": len(used),
        "failed": len(failures),
        "provenance": _tables.provenance(used, store_path=store_path),
        "image": None,
        "width_pct": 100.0,
        "error": None,
    }
    # A figure that cannot be drawn is reported with its error, never silently left out.
    try:
        figure = spec.draw(used)
        if figure is not None:
            entry["image"] = base64.b64encode(figure_png(figure)).decode("ascii")
            # Printed at its own size relative to the widest figure, so fonts match across figures.
            entry["width_pct"] = round(min(100.0, 100.0 * figure.get_figwidth() / WIDEST_FIGURE_IN), 1)
        entry["measured"] = spec.measure(used) if used else "No records stored for this figure."
    except Exception as exc:  # noqa: BLE001 - shown in the report
        entry["error"] = f"{type(exc).__name__}: {exc}"
        entry["measured"] = "The figure could not be drawn from the stored records."
    return entry


def section_image(figure: Any) -> dict[str, Any]:
    """A section's figure as the template shows it: the PNG inlined, and its width printed at its own size
    relative to the widest figure, as every other figure is ({} without a figure)."""
    if figure is None:
        return {}
    return {"image": base64.b64encode(figure_png(figure)).decode("ascii"),
            "width_pct": round(min(100.0, 100.0 * figure.get_figwidth() / WIDEST_FIGURE_IN), 1)}
