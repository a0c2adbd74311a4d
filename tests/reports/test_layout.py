"""The report as a reader sees it (issue 32, point 7): the printed layout of the template
(reports/templates/report.html.j2 and its sections) and the page's text.

The layout is WeasyPrint's, of the same HTML that report.pdf is printed from
(tests/reports/layout.py); the text is the page's, outside the raw-JSON ``<pre>`` blocks.
"""

from __future__ import annotations

import re
from html.parser import HTMLParser

import pytest

from tests.reports.layout import overflowing_cells, overflowing_tables, render_print_layout, split_tokens

#: Raw values and LaTeX labels that must never reach a reader: Python's None / [] / {}, NaN,
#: the paper source's equation labels ("(equ:center)", "eq. CL", "eq. (d_range)").
RAW_TEXT = {
    "None": r"\bNone\b",
    "empty list": r"\[\]",
    "empty dict": r"\{\}",
    "NaN": r"\bnan\b|\bNaN\b",
    "True/False": r"\bTrue\b|\bFalse\b",
    "LaTeX label": r"\(equ:|\\(?:ref|eqref|label)\{|\beqs?\.\s*\(?[A-Za-z_*]",
}


class _Text(HTMLParser):
    """The text a reader sees (style and raw-JSON <pre> blocks left out)."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.skip = 0
        self.parts: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.skip += tag in ("pre", "style")

    def handle_endtag(self, tag):
        self.skip -= tag in ("pre", "style")

    def handle_data(self, data):
        if not self.skip:
            self.parts.append(data)


def _reader_text(html: str) -> str:
    parser = _Text()
    parser.feed(html)
    return " ".join(" ".join(parser.parts).split())


@pytest.fixture(scope="module")
def printed(built_report):
    return render_print_layout(built_report.html)


@pytest.fixture(scope="module")
def html(built_report) -> str:
    return built_report.html.read_text(encoding="utf-8")


def test_the_checks_find_a_split_token_and_a_cell_overrun(tmp_path):
    """The layout checks can fail: a column too narrow for its words splits them when allowed to
    break anywhere, and runs them out of the cell when not."""
    page = tmp_path / "narrow.html"
    cells = "<td style='width: 40px; overflow-wrap: {}'>Algorithm 1, Sec. V-A 1.648e+04</td><td>wide enough text</td>"
    page.write_text("<html><body><table style='table-layout: fixed; width: 200px'><tr>" + cells.format("anywhere")
                    + "</tr><tr>" + cells.format("normal") + "</tr></table></body></html>", encoding="utf-8")
    document = render_print_layout(page)
    splits = split_tokens(document)
    assert "page 1: 'Algo'|'rith'" in splits and any("'1.64'|" in split for split in splits)
    assert any("'Algorithm'" in line for line in overflowing_cells(document))


def test_no_word_or_number_is_split_across_lines_in_a_table_cell(printed):
    # "Algorith|m 1", "624.|5", "1.648e|+04" in the ledger's narrow columns; function names and paths
    # in the provenance tables break only at their <wbr> points.
    assert split_tokens(printed) == []


def test_no_table_cell_runs_past_its_column_nor_a_table_past_the_page(printed):
    assert overflowing_cells(printed) == []
    # the J_c table (fourteen columns) and the per-instance tables ran off the page's right edge
    assert overflowing_tables(printed) == []


@pytest.mark.parametrize("name", list(RAW_TEXT))
def test_no_raw_values_or_latex_labels_in_the_text(html, name):
    text = _reader_text(html)
    found = [text[max(m.start() - 40, 0): m.end() + 20] for m in re.finditer(RAW_TEXT[name], text)]
    assert found == [], name


def test_the_morphica_section_reads_clean(html, printed):
    """The comparison with MORPHICA's published table is held to the same checks, and says its
    steps are the benchmark's, not the report's."""
    section = re.search(r'<section id="morphica">(.*?)</section>', html, re.S).group(1)
    text = _reader_text(section)
    assert "Per method and D" in text  # the fixture's morphica records fill its table
    assert overflowing_tables(printed) == []  # its wide tables among them
    for name, pattern in RAW_TEXT.items():
        assert not re.search(pattern, text), name
    assert "Steps in this section are the benchmark's, not the report's steps to connect" in text


def test_one_step_convention_stated_once(html):
    text = _reader_text(html)
    # stated once, at the top, and referred to elsewhere
    assert text.count("the first time step, counted after the UAVs' moves, at which the remaining UAVs form one cluster") == 1
    assert html.index('id="steps-convention"') < html.index('<section id="claims">')
    # the published script's count (steps to connect - 1) is not the report's any more
    assert "published script's convention" not in text and "steps to connect - 1" not in text
    assert 'J_s in steps to connect (<a href="#steps-convention">' in html


def test_counts_of_one_read_in_the_singular(html):
    # "over 1 destroyed counts" (the MDSG notes), "at 0 of 1 counts" (Fig. 11), "Over 1 instances"
    text = _reader_text(html)
    assert re.findall(r"\b1 (?:destroyed )?(?:counts|instances)\b", text) == []
