"""What the report knows of one figure: its key, label, title, the experiments it reads, how it is
drawn and measured, and its caption. Each section's figure module (:mod:`reports.gco_figures`, ...)
declares its figures as :class:`FigureSpec` objects, and each experiment names the figures of its
records (:attr:`validation.experiments.base.Experiment.figures`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from matplotlib.figure import Figure

__all__ = ["FigureSpec"]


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
