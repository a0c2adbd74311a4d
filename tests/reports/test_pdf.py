"""The PDF report (reports/pdf.py): WeasyPrint from the same HTML, page numbers, a table of
contents whose page references are right, bookmarks, and no fetching outside the page."""

from __future__ import annotations

import re

import pytest
from pypdf import PdfReader

from reports import figures
from reports.html import SECTION_TITLES
from reports.pdf import build_pdf
from usnet_opt.errors import DataFileError


@pytest.fixture(scope="module")
def pdf(built_report):
    reader = PdfReader(str(built_report.pdf))
    return reader, [page.extract_text() or "" for page in reader.pages]


def _squash(text: str) -> str:
    return " ".join(text.split())


def test_pdf_has_pages_and_section_titles(pdf):
    reader, pages = pdf
    assert len(reader.pages) >= len(SECTION_TITLES)
    text = _squash(" ".join(pages))
    for title in SECTION_TITLES.values():
        assert title in text
    for spec in figures.FIGURES:
        assert f"{spec.label}: {spec.title}" in text, spec.key


def test_page_numbers_in_margin(pdf):
    _, pages = pdf
    total = len(pages)
    for number, text in enumerate(pages, start=1):
        assert f"page {number} of {total}" in text


def test_table_of_contents_points_at_the_right_pages(pdf):
    _, pages = pdf
    # The contents follow the summary's table, on the first or second page.
    (toc,) = [text for text in pages[:2] if re.search(r"^Contents\s*$", text, flags=re.M)]
    checked = 0
    for title in SECTION_TITLES.values():
        match = re.search(rf"{re.escape(title)}[ .]*?(\d+)\s*$", toc, flags=re.M)
        assert match, title
        page = int(match.group(1))
        # the section's heading is on that page, as the first line of its body text
        assert title in pages[page - 1], (title, page)
        checked += 1
    assert checked == len(SECTION_TITLES)


def test_bookmarks_cover_sections(pdf):
    reader, _ = pdf

    def titles(outline):
        for item in outline:
            if isinstance(item, list):
                yield from titles(item)
            else:
                yield item.title

    found = set(titles(reader.outline))
    assert set(SECTION_TITLES.values()) <= found


def test_build_pdf_refuses_external_resources(tmp_path):
    page = tmp_path / "index.html"
    page.write_text('<html><body><p>x</p><img src="http://example.invalid/a.png"></body></html>', encoding="utf-8")
    with pytest.raises(DataFileError, match="self-contained"):
        build_pdf(page, tmp_path / "out.pdf")


def test_build_pdf_default_path_and_missing_html(tmp_path):
    page = tmp_path / "index.html"
    page.write_text("<html><body><h1>Report</h1></body></html>", encoding="utf-8")
    written = build_pdf(page)
    assert written == tmp_path / "report.pdf" and written.read_bytes()[:5] == b"%PDF-"
    with pytest.raises(DataFileError, match="does not exist"):
        build_pdf(tmp_path / "missing.html")
