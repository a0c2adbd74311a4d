"""What the report knows of one figure (its key, label, title, the experiments it reads, how it is
drawn and measured, its caption) and of one result table. Each section's figure module
(:mod:`reports.gco_figures`, ...) declares its figures as :class:`FigureSpec` objects,
:mod:`reports.result_tables` its tables as :class:`TableSpec` objects, and each experiment names
the figures and tables of its records (:attr:`validation.experiments.base.Experiment.figures`,
``tables``); :func:`report_figures` and :func:`report_tables` collect them in the report's order.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import pandas as pd
from matplotlib.figure import Figure

__all__ = ["FigureSpec", "TableSpec", "declared", "report_figures", "report_tables"]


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


@dataclass(frozen=True)
class TableSpec:
    """One table of the report's "Result tables" section.

    Attributes
    ----------
    key : str
        Identifier (the table's name in the template's ``tables``), e.g. ``"js"``.
    title : str or None
        Its heading (None: it goes on under the table before it).
    experiments : tuple of str
        Store experiments the table reads.
    build : callable
        ``build(ok_records) -> pandas.DataFrame``, ready to show (methods under their names).
    caption : str
        How to read it (may hold the page's own markup: a :class:`markupsafe.Markup`).
    empty : str
        What the page says without records.
    labels : mapping of str to str, optional
        Column headers that differ from the page's usual ones.
    """

    key: str
    title: str | None
    experiments: tuple[str, ...]
    build: Callable[[Iterable[Mapping[str, Any]]], pd.DataFrame]
    caption: str
    empty: str
    labels: Mapping[str, str] | None = None


def declared(item: Any) -> Any:
    """What an experiment's declaration names: the object at a ``"module:NAME"`` address of the
    report layer, or ``item`` itself when it is the object.

    Raises
    ------
    InvalidParameterError
        If the address does not name an importable object.

    Examples
    --------
    >>> declared("reports.gco_figures:FIGURE_6").key
    'fig6'
    """
    from usnet_opt.errors import InvalidParameterError, parameter_message

    if not isinstance(item, str):
        return item
    module_name, _, name = item.partition(":")
    try:
        return getattr(importlib.import_module(module_name), name)
    except (ImportError, AttributeError, ValueError) as exc:
        raise InvalidParameterError(parameter_message("figures", "Experiment", "'module:NAME' addresses of the report's "
                                                      "objects", item)) from exc


def report_figures(only: Sequence[str] | None = None) -> tuple[FigureSpec, ...]:
    """The figures the experiments declare (:attr:`validation.experiments.base.Experiment.figures`),
    in the report's order, each once; with ``only``, the figures that read one of those experiments.

    Examples
    --------
    >>> [spec.key for spec in report_figures(["fig7", "fig8"])]
    ['fig7', 'fig8']
    """
    return tuple(spec for spec in _declared_once("figures") if only is None or set(spec.experiments) & set(only))

def report_tables() -> tuple[TableSpec, ...]:
    """The result tables the experiments declare (``Experiment.tables``), in the report's order,
    each once.

    Examples
    --------
    >>> [spec.key for spec in report_tables()][:2]
    ['js', 'js_censored']
    """
    return _declared_once("tables")


def _declared_once(attribute: str) -> tuple[Any, ...]:
    """The objects the experiments' declarations name under ``attribute`` (``"figures"``,
    ``"tables"``), in the experiments' order, each key once."""
    from validation.experiments import declarations

    found: dict[str, Any] = {}
    for declaration in declarations():
        for item in getattr(declaration, attribute):
            spec = declared(item)
            found.setdefault(spec.key, spec)
    return tuple(found.values())
