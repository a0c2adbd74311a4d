"""Checks of how the report reads once laid out: table cells in the printed page (WeasyPrint's
layout of the same HTML the PDF is printed from) and text in matplotlib figures.

A reader of the quick report found numbers and words broken mid-token in narrow ledger columns
("Algorith|m 1", "624.|5", "1.648e|+04"), text running out of its cell, and tick labels and
annotations drawn over each other or over the curves (issue 32). These helpers find each of
those in a rendered page or a drawn figure, so that the tests can say which cell or label.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["CellLine", "split_tokens", "overflowing_cells", "overflowing_tables", "pages_holding", "render_print_layout",
           "overlapping_texts", "points_under_legends", "texts_outside", "texts_over_lines", "figure_texts"]

#: Characters after which a line may break inside a word (hyphens, dashes, slashes).
_BREAK_AFTER = "-\u2010\u2011\u2013\u2014/"
#: Layout slack [CSS px] before a line counts as running out of its cell.
_TOLERANCE_PX = 0.75


@dataclass(frozen=True)
class CellLine:
    """One laid-out line of a table cell: its text, page and where it ends against the cell."""

    page: int
    text: str
    right: float
    cell_right: float
    source: str


def render_print_layout(html_path: str | Path) -> Any:
    """WeasyPrint's layout of the page in print media (what ``report.pdf`` is made of)."""
    from weasyprint import HTML

    return HTML(filename=str(html_path), media_type="print").render()


def _source_text(element: Any) -> str:
    # Text nodes joined by a space: a break at an element's edge is never reported as a split.
    return " ".join(" ".join(element.itertext()).split()) if element is not None else ""


def _own_blocks(cell: Any) -> Iterator[Any]:
    """The boxes holding line boxes inside ``cell``, not descending into nested table cells."""
    from weasyprint.formatting_structure import boxes

    stack = [cell]
    while stack:
        box = stack.pop()
        children = list(getattr(box, "children", ()))
        if any(isinstance(child, boxes.LineBox) for child in children):
            yield box
        stack.extend(reversed([c for c in children if not isinstance(c, (boxes.LineBox, boxes.TableCellBox))]))


def _cells(document: Any) -> Iterator[tuple[int, Any]]:
    from weasyprint.formatting_structure import boxes

    for number, page in enumerate(document.pages, start=1):
        for box in page._page_box.descendants():
            if isinstance(box, boxes.TableCellBox):
                yield number, box


def _cell_paragraphs(document: Any) -> list[list[CellLine]]:
    """Every paragraph of every table cell as its laid-out lines (a cell split over two pages
    gives a paragraph on each)."""
    from weasyprint.formatting_structure import boxes

    paragraphs: list[list[CellLine]] = []
    for number, cell in _cells(document):
        right_edge = cell.content_box_x() + cell.width
        for block in _own_blocks(cell):
            lines = []
            for line in block.children:
                if not isinstance(line, boxes.LineBox):
                    continue
                texts = [box for box in line.descendants() if isinstance(box, boxes.TextBox)]
                text = "".join(box.text for box in texts).strip()
                if not text:
                    continue
                right = max(box.position_x + box.width for box in texts)
                lines.append(CellLine(number, text, right, right_edge, _source_text(block.element)))
            if lines:
                paragraphs.append(lines)
    return paragraphs


def split_tokens(document: Any) -> list[str]:
    """Words or numbers of table cells broken across two lines where the text has no space:
    ``"Algorith|m 1"``, ``"624.|5"``. A break after a hyphen, dash or slash is a line-break
    opportunity and is not reported.

    Returns
    -------
    list of str
        ``"page P: 'end of line|start of next'"`` for each split.
    """
    found = []
    for lines in _cell_paragraphs(document):
        for before, after in zip(lines, lines[1:]):
            if before.text[-1] in _BREAK_AFTER:
                continue
            tail, head = before.text.split()[-1], after.text.split()[0]
            # One token in the source (no space between) and nowhere the two words apart.
            if tail + head in before.source and not re.search(rf"{re.escape(tail)}\s+{re.escape(head)}", before.source):
                found.append(f"page {before.page}: {tail[-12:]!r}|{head[:12]!r}")
    return found


def overflowing_cells(document: Any) -> list[str]:
    """Lines of table cells that run past their cell's right edge (a token too wide for its
    column, left unbroken): ``"page P: 'text' (+N px)"``."""
    found = []
    for lines in _cell_paragraphs(document):
        for line in lines:
            if line.right > line.cell_right + _TOLERANCE_PX:
                found.append(f"page {line.page}: {line.text[:40]!r} (+{line.right - line.cell_right:.1f} px)")
    return found


def overflowing_tables(document: Any) -> list[str]:
    """Tables wider than the printed page's text column (their right columns would be cut off):
    ``"page P: table of 'first header' (+N px)"``."""
    from weasyprint.formatting_structure import boxes

    found = []
    for number, page in enumerate(document.pages, start=1):
        root = page._page_box
        right = root.content_box_x() + root.width
        for box in root.descendants():
            if isinstance(box, boxes.TableBox):
                end = box.border_box_x() + box.border_width()
                if end > right + _TOLERANCE_PX:
                    header = next((t.text for t in box.descendants() if isinstance(t, boxes.TextBox)), "")
                    found.append(f"page {number}: table of {header[:30]!r} (+{end - right:.1f} px)")
    return found


def pages_holding(document: Any, tag: str, css_class: str) -> list[int]:
    """The printed pages (from 1) on which an element ``<tag class="css_class">`` has a box: one
    page for an element that fits where it starts, more for one split across pages."""
    found = []
    for number, page in enumerate(document.pages, start=1):
        for box in page._page_box.descendants():
            element = getattr(box, "element", None)
            if element is not None and element.tag == tag and css_class in (element.get("class") or "").split():
                found.append(number)
                break
    return found


# -- figures ------------------------------------------------------------------------------------
def _drawn(figure: Any) -> Any:
    """The figure drawn on an Agg canvas (a plain ``Figure`` gets one); returns its renderer."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    if not hasattr(figure.canvas, "get_renderer"):
        FigureCanvasAgg(figure)
    figure.canvas.draw()
    return figure.canvas.get_renderer()


def _in_view(value: float, interval: tuple[float, float]) -> bool:
    low, high = sorted(interval)
    span = max(high - low, 1e-12)
    return low - 1e-6 * span <= value <= high + 1e-6 * span


def figure_texts(figure: Any) -> list[tuple[str, Any, Any]]:
    """The visible, non-empty text artists of a drawn figure: ``(kind, artist, window extent)``;
    kind is ``"xtick"``/``"ytick"`` (major and minor tick labels inside the view, the ones
    matplotlib draws), ``"figure"`` (the suptitle, figure texts and legend entries),
    ``"label"`` (axis labels, titles) or ``"text"`` (annotations and texts inside the axes)."""
    renderer = _drawn(figure)
    out = []

    def add(kind: str, artist: Any) -> None:
        if artist.get_visible() and artist.get_text().strip():
            out.append((kind, artist, artist.get_window_extent(renderer)))

    for ax in figure.axes:
        if not ax.get_visible() or not ax.axison:
            continue
        for minor in (False, True):
            for tick in ax.get_xticklabels(minor=minor):
                if _in_view(tick.get_position()[0], ax.xaxis.get_view_interval()):
                    add("xtick", tick)
            for tick in ax.get_yticklabels(minor=minor):
                if _in_view(tick.get_position()[1], ax.yaxis.get_view_interval()):
                    add("ytick", tick)
        for artist in (ax.xaxis.label, ax.yaxis.label, ax.title):
            add("label", artist)
        for artist in ax.texts:
            add("text", artist)
    for artist in figure.texts:  # the suptitle among them
        add("figure", artist)
    for legend in figure.legends:
        for artist in legend.get_texts():
            add("figure", artist)
    return out


def texts_outside(figure: Any) -> list[str]:
    """Texts (tick and axis labels, titles, the suptitle, legend entries) that run past the
    figure's edges, where the saved image cuts them: ``"'text' (left|right|top|bottom)"``."""
    texts = figure_texts(figure)
    width, height = figure.canvas.get_width_height(physical=True)
    found = []
    for _, artist, box in texts:
        sides = [side for side, out in (("left", box.x0 < -_TOLERANCE_PX), ("right", box.x1 > width + _TOLERANCE_PX),
                                        ("bottom", box.y0 < -_TOLERANCE_PX), ("top", box.y1 > height + _TOLERANCE_PX)) if out]
        if sides:
            found.append(f"{artist.get_text()!r} ({', '.join(sides)})")
    return found


def _ink(figure: Any, artist: Any, box: Any) -> np.ndarray:
    """Which pixels of ``box`` (window coordinates) ``artist`` inks, drawn alone."""
    from matplotlib.backends.backend_agg import RendererAgg

    width, height = (int(np.ceil(v)) for v in figure.canvas.get_width_height(physical=True))
    renderer = RendererAgg(width, height, figure.dpi)
    artist.draw(renderer)
    alpha = np.asarray(renderer.buffer_rgba())[..., 3]
    # Window coordinates grow upwards, the buffer's rows downwards.
    x0, x1 = max(int(box.x0), 0), min(int(np.ceil(box.x1)) + 1, width)
    y0, y1 = max(height - int(np.ceil(box.y1)) - 1, 0), min(height - int(box.y0), height)
    return alpha[y0:y1, x0:x1] > 64


def overlapping_texts(figure: Any) -> list[str]:
    """Pairs of text artists of one axes (tick labels, axis labels, titles, annotations) whose
    glyphs overlap, drawn alone and compared pixel by pixel where their boxes meet (slanted labels
    have overlapping boxes without touching): ``"'a' / 'b'"``."""
    from matplotlib.transforms import Bbox

    texts = figure_texts(figure)
    found = []
    for i, (_, first, box) in enumerate(texts):
        for _, second, other in texts[i + 1:]:
            if first.axes is not second.axes:
                continue
            meet = Bbox.intersection(box, other)
            if meet is None or meet.width <= 0 or meet.height <= 0:
                continue
            if np.any(_ink(figure, first, meet) & _ink(figure, second, meet)):
                found.append(f"{first.get_text()!r} / {second.get_text()!r}")
    return found


def points_under_legends(figure: Any) -> list[str]:
    """Plotted points (line vertices) that a legend drawn inside an axes covers:
    ``"'line label' under the legend of 'axes title'"``."""
    renderer = _drawn(figure)
    found = []
    for ax in figure.axes:
        legend = ax.get_legend()
        if legend is None or not legend.get_visible():
            continue
        box = legend.get_window_extent(renderer)
        for line in ax.get_lines():
            points = line.get_transform().transform(np.asarray(line.get_xydata(), dtype=float))
            inside = (points[:, 0] >= box.x0) & (points[:, 0] <= box.x1) & (points[:, 1] >= box.y0) & (points[:, 1] <= box.y1)
            if inside.any():
                found.append(f"{line.get_label()!r} under the legend of {ax.get_title()!r}")
    return found


def _segment_hits_box(p: np.ndarray, q: np.ndarray, box: Any) -> bool:
    """Whether the segment p-q (display coordinates) meets the rectangle ``box``."""
    # Liang-Barsky clipping of the segment against the box.
    low, high = 0.0, 1.0
    delta = q - p
    for d, start, lo, hi in ((delta[0], p[0], box.x0, box.x1), (delta[1], p[1], box.y0, box.y1)):
        if abs(d) < 1e-12:
            if start < lo or start > hi:
                return False
            continue
        t0, t1 = sorted(((lo - start) / d, (hi - start) / d))
        low, high = max(low, t0), min(high, t1)
        if low > high:
            return False
    return True


def texts_over_lines(figure: Any, *, shrink: float = 1.0) -> list[str]:
    """Texts inside the axes (annotations, labels drawn on the plot) that a plotted line crosses:
    ``"'text' over 'line label'"``. Each text's box is shrunk by ``shrink`` pixels on every side
    first, so a line grazing its corner does not count."""
    from matplotlib.transforms import Bbox

    found = []
    for kind, text, box in figure_texts(figure):
        if kind != "text":
            continue
        inner = Bbox.from_extents(box.x0 + shrink, box.y0 + shrink, box.x1 - shrink, box.y1 - shrink)
        for line in text.axes.get_lines():
            points = line.get_transform().transform(np.asarray(line.get_xydata(), dtype=float))
            points = points[np.all(np.isfinite(points), axis=1)]
            if len(points) == 1 and _segment_hits_box(points[0], points[0], inner):
                found.append(f"{text.get_text()!r} over {line.get_label()!r}")
                break
            if any(_segment_hits_box(a, b, inner) for a, b in zip(points, points[1:])):
                found.append(f"{text.get_text()!r} over {line.get_label()!r}")
                break
    return found
