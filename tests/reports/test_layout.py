"""The report as a reader sees it (issue 32, point 7): the printed layout of the template
(reports/templates/report.html.j2 and its sections) and the page's text.

The layout is WeasyPrint's, of the same HTML that report.pdf is printed from
(tests/reports/layout.py); the text is the page's, outside the raw-JSON ``<pre>`` blocks.
"""

from __future__ import annotations

import re
from html.parser import HTMLParser

import pandas as pd
import pytest

from markupsafe import escape

from reports import tables
from tests.reports.layout import overflowing_cells, overflowing_tables, pages_holding, render_print_layout, split_tokens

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
    # "over 1 destroyed counts" (the MDSG notes), "at 0 of 1 counts" (Fig. 11), "Over 1 instances",
    # "over the 1 cases both healed" (the meta effect), "1 scenarios" (Fig. 15), "1 more rows"
    text = _reader_text(html)
    plural = r"\b1 (?:more |destroyed )?(?:counts|instances|cases|runs|scenarios|rows)\b"
    assert [text[max(m.start() - 30, 0): m.end()] for m in re.finditer(plural, text)] == []


def _every_claim_summarised() -> str:
    """The summary table's rows for every claim the ledger registers, each with the longest badge
    and an evidence line cut at its limit, as the template writes them."""
    import validation.claims  # noqa: F401 - registers the claims
    from validation.claims.ledger import claim_ids

    finding = ("At this size the fastest baseline per destroyed count (mean steps to connect) is 10: hero (17.5 steps), "
               "100: cen (120.5 steps), 190: cen (300.5 steps).")
    frame = pd.DataFrame([{"id": claim_id, "source": "Sec. V-D, Fig. 11", "verdict": "holds with correction",
                           "finding": finding} for claim_id in claim_ids()])
    rows = tables.claims_summary(frame)
    assert len(rows) == len(claim_ids()) > 20 and all(row["evidence"].endswith("\u2026") for row in rows)
    return "".join(f'<tr><td class="claim-id"><a href="#claim-{row["id"]}">{row["id"]}</a></td>'
                   f'<td><span class="verdict v-holds-with-correction">{row["verdict"]}</span></td>'
                   f'<td>{escape(row["evidence"])}</td></tr>' for row in rows)


def test_the_summary_table_is_on_the_first_page_with_every_claim(html, printed, tmp_path):
    """The report opens with a one-screen summary: with a row for each of the ledger's claims
    (the fixture store has five), the table still ends on page 1."""
    assert pages_holding(printed, "table", "claim-summary") == [1]
    # The page's opening (the report's stylesheet, title and summary section) with every claim's row.
    body = re.search(r'<table class="claim-summary">.*?<tbody>(.*?)</tbody>', html, re.S)
    end = html.index("</section>", body.end()) + len("</section>")
    page = tmp_path / "index.html"
    page.write_text(html[:body.start(1)] + _every_claim_summarised() + html[body.end(1):end] + "</body></html>",
                    encoding="utf-8")
    opening = render_print_layout(page)
    assert pages_holding(opening, "table", "claim-summary") == [1]
    assert split_tokens(opening) == [] and overflowing_cells(opening) == []  # the longest id fits its column
