"""How the report's figures name, colour, order and draw methods, and how they print numbers.

Methods are keyed by their trial *label* (the records' ``label``): CR-MGC and CR-MGCM also run
under the paper's settings and the authors' code's (``crmgc-paper``, ``crmgc-reference-code``,
``crmgcm-published``, ...). :func:`method_label` names them ("CR-MGC (paper settings)");
:data:`VARIANT_LABELS`, next to each method's own ``label``, ``colour`` and ``display_order``
(:func:`usnet_opt.methods.registry.method_style`), is the one mapping of settings to names, and
each variant has its own colour (:data:`VARIANT_COLOURS`) and line style.

Figures are drawn on :class:`~matplotlib.figure.Figure` objects with the Agg canvas
(:func:`new_figure`), never through :mod:`matplotlib.pyplot`, so rendering a report touches no
global state and needs no display.
"""

from __future__ import annotations

import io
import math
from collections.abc import Iterable
from functools import lru_cache
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from validation.experiments.variants import (
    DEFAULT_SETTING_NAME,
    FIELD_METHODS,
    REFERENCE_LABELS,
    SETTING_NAMES,
)

__all__ = [
    "DEFAULT_SETTING_LABEL",
    "FIELD_METHODS",
    "REFERENCE_METHODS",
    "SETTING_ORDER",
    "TICK_STYLE",
    "VARIANT_COLOURS",
    "VARIANT_LABELS",
    "figure_png",
    "format_value",
    "method_colour",
    "method_label",
    "method_line",
    "method_order",
    "new_figure",
    "relative_change",
    "plot_label",
    "setting_label",
    "split_label",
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


#: The method groups and the settings' names are the experiments' own
#: (:mod:`validation.experiments.variants`, one place): what a setting suffix adds to a method's
#: display name, our reference planners (dashed lines in Fig. 11) and the field's newer methods.
VARIANT_LABELS = SETTING_NAMES
DEFAULT_SETTING_LABEL = DEFAULT_SETTING_NAME
REFERENCE_METHODS = REFERENCE_LABELS

SETTING_ORDER = (None, "meta", "paper", "reference-code", "published")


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


def plot_label(name: str) -> str:
    """Method name for a plot legend (mathtext subscript for CR-MGCM_glob)."""
    base, setting = split_label(name)
    if base == "crmgcm-glob":
        return "CR-MGCM$_{glob}$" + (f" ({VARIANT_LABELS[setting]})" if setting else "")
    return method_label(name)


def method_colour(name: str, index: int = 0) -> str:
    if name in VARIANT_COLOURS:
        return VARIANT_COLOURS[name]
    style = _style(split_label(name)[0])
    if style is not None:
        return style.colour
    palette = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f")
    return palette[index % len(palette)]


def method_line(name: str, index: int = 0) -> dict[str, Any]:
    """Colour, line style and marker of a method's line: dashed without markers for the
    reference methods, a style per setting otherwise."""
    if name in REFERENCE_METHODS:
        return {"color": method_colour(name, index), "linestyle": "--", "marker": ""}
    linestyle, marker = _SETTING_LINES.get(split_label(name)[1], ("-", "o"))
    return {"color": method_colour(name, index), "linestyle": linestyle, "marker": marker}


#: Method names under a box or bar: slanted, anchored at their tick, so long variant names do not overlap.
TICK_STYLE = {"rotation": 35, "ha": "right", "rotation_mode": "anchor", "fontsize": 7.5}


def method_order(names: Iterable[str]) -> list[str]:
    """Methods in their ``display_order`` (the paper's order for its own), each followed by its
    variants; names of no registered method last."""
    def key(name: str) -> tuple:
        base, setting = split_label(name)
        rank = SETTING_ORDER.index(setting) if setting in SETTING_ORDER else len(SETTING_ORDER)
        style = _style(base)
        return (0, style.order, rank, name) if style is not None else (1, 0, 0, name)

    return sorted(set(names), key=key)


def format_value(value: float | None, digits: int = 3) -> str:
    if value is None or not math.isfinite(value):
        return "n/a"
    if value != 0 and (abs(value) >= 10 ** (digits + 1) or abs(value) < 10 ** -(digits - 1)):
        return f"{value:.{digits - 1}e}"
    return f"{value:.{digits}g}"


def new_figure(rows: int = 1, cols: int = 1, *, width: float = 7.2, height: float = 3.4) -> tuple[Figure, np.ndarray]:
    figure = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(figure)  # the Agg canvas: no display, no pyplot state
    axes = figure.subplots(rows, cols, squeeze=False)
    return figure, axes


def figure_png(figure: Figure, *, dpi: int = 130) -> bytes:
    """Render ``figure`` to PNG bytes (no metadata, so the same records give the same bytes)."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi, metadata={"Software": None})
    return buffer.getvalue()


def relative_change(value: float, other: float, *, tolerance: float = 0.01) -> str:
    """``"lower by 12%"``, ``"higher by 3%"`` or ``"the same within 1%"`` (value against other)."""
    if not (math.isfinite(value) and math.isfinite(other)) or other == 0:
        return "not comparable"
    change = (value - other) / abs(other)
    if abs(change) <= tolerance:
        return f"the same within {100 * tolerance:.0f}%"
    return f"{'lower' if change < 0 else 'higher'} by {100 * abs(change):.0f}%"
