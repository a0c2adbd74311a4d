"""The PDF of the report, printed by WeasyPrint from the same self-contained HTML.

The page's ``@media print`` stylesheet (in ``templates/report.html.j2``) sets A4 pages with
page numbers (``counter(page)`` / ``counter(pages)`` in the ``@page`` margin boxes), starts the
long sections on a new page (the short ones follow on, so no page is left nearly empty), keeps
each figure's title, image and caption together, and turns the table of contents into page
references (``target-counter(attr(href), page)``). Print shows what the screen hides and the
other way round: the ledger's raw evidence is behind a ``<details>`` element on screen and in
an appendix in print (``.print-only``). WeasyPrint also writes the h1-h3 headings as PDF
bookmarks. Only ``data:`` URLs are fetched while printing, so making the PDF needs no network
and cannot pick up anything outside the page.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from usnet_opt.errors import DataFileError

__all__ = ["build_pdf"]


def _offline_fetcher() -> Any:
    """A WeasyPrint URL fetcher that resolves ``data:`` URLs only (the report has no others) and
    stops the rendering on any other URL instead of leaving a hole in the PDF."""
    try:  # WeasyPrint >= 68: a URLFetcher class with a protocol allow-list
        from weasyprint.urls import URLFetcher
    except ImportError:  # pragma: no cover - older WeasyPrint: a plain function
        from weasyprint import default_url_fetcher

        def fetch(url: str, *args: Any, **kwargs: Any) -> dict[str, Any]:
            if url.startswith("data:"):
                return default_url_fetcher(url, *args, **kwargs)
            raise DataFileError(f"The report refers to {url!r}, but it must be self-contained (data: URLs only).")

        return fetch
    return URLFetcher(allowed_protocols=("data",), fail_on_errors=True)


def build_pdf(html_path: str | os.PathLike[str], pdf_path: str | os.PathLike[str] | None = None) -> Path:
    """Print the HTML report to PDF with WeasyPrint.

    Parameters
    ----------
    html_path : str or os.PathLike
        The ``index.html`` written by :func:`reports.html.build_report`.
    pdf_path : str or os.PathLike, optional
        Where to write; ``report.pdf`` beside the HTML by default.

    Returns
    -------
    pathlib.Path
        The PDF written.

    Raises
    ------
    DataFileError
        If the HTML file does not exist, or refers to anything but ``data:`` URLs.
    """
    import logging

    from weasyprint import HTML

    source = Path(html_path)
    if not source.is_file():
        raise DataFileError(f"The HTML report {str(source)!r} does not exist.")
    target = Path(pdf_path) if pdf_path is not None else source.with_name("report.pdf")
    target.parent.mkdir(parents=True, exist_ok=True)
    # WeasyPrint logs every screen-only CSS rule it ignores (e.g. grid in @media screen); those
    # are expected, so only errors are shown.
    logger = logging.getLogger("weasyprint")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        document = HTML(filename=str(source), url_fetcher=_offline_fetcher(), media_type="print")
        document.write_pdf(str(target))
    except BaseException as exc:  # FatalURLFetchingError is not an Exception subclass
        # WeasyPrint stops on a URL the offline fetcher refuses; say which rule the page broke.
        if type(exc).__name__ == "FatalURLFetchingError":
            raise DataFileError(
                f"The HTML report {str(source)!r} refers to a resource outside the page ({exc}); "
                f"a report must be self-contained (data: URLs only)."
            ) from exc
        raise
    finally:
        logger.setLevel(level)
    return target
