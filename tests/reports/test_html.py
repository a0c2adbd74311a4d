"""The HTML report (reports/html.py), its figures (reports/figures.py) and tables
(reports/tables.py), rendered from a small real result store (see conftest.py)."""

from __future__ import annotations

import base64
import json
import re
from html.parser import HTMLParser

import numpy as np
import pytest
from markupsafe import escape
from matplotlib.figure import Figure

from reports import figures, tables
from reports.html import SECTION_TITLES, build_report, collect_report
from usnet_opt.campaign import ResultStore, Trial
from usnet_opt.errors import DataFileError, InvalidParameterError

from tests.reports.conftest import FAILED_ERROR, _outcome

_VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}


class _Page(HTMLParser):
    """Collects what the tests look at, and checks that every element is closed in order."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.ids: set[str] = set()
        self.attributes: list[tuple[str, str, str]] = []  # (tag, name, value)
        self.images: dict[str, str] = {}  # enclosing figure id -> src
        self.h2: list[str] = []
        self.styles: list[str] = []
        self.text: list[str] = []
        self._figure: str | None = None
        self._capture: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        for name, value in attrs.items():
            self.attributes.append((tag, name, value or ""))
        if "id" in attrs:
            if attrs["id"] in self.ids:
                self.errors.append(f"duplicate id {attrs['id']}")
            self.ids.add(attrs["id"])
        if "figure" in (attrs.get("class") or "").split():
            self._figure = attrs.get("id")
        if tag == "img":
            self.images[self._figure or "?"] = attrs.get("src", "")
        if tag in ("h2", "style"):
            self._capture = []
        if tag not in _VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if tag in _VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1] if self.stack else 'nothing'}")
            return
        self.stack.pop()
        if tag == "h2" and self._capture is not None:
            self.h2.append("".join(self._capture).strip())
            self._capture = None
        if tag == "style" and self._capture is not None:
            self.styles.append("".join(self._capture))
            self._capture = None

    def handle_data(self, data):
        self.text.append(data)
        if self._capture is not None:
            self._capture.append(data)


@pytest.fixture(scope="module")
def page(built_report) -> tuple[str, _Page]:
    text = built_report.html.read_text(encoding="utf-8")
    parser = _Page()
    parser.feed(text)
    parser.close()
    return text, parser


def _section(text: str, anchor: str) -> str:
    """The HTML of one <section id=anchor>."""
    match = re.search(rf'<section id="{anchor}">(.*?)</section>', text, flags=re.S)
    assert match, anchor
    return match.group(1)


def test_report_files_written(built_report):
    assert built_report.html.name == "index.html" and built_report.html.stat().st_size > 10_000
    assert built_report.pdf is not None and built_report.pdf.name == "report.pdf"
    assert built_report.as_dict()["html"] == str(built_report.html)
    # the CLI reads it as a dict
    assert isinstance(built_report, dict) and built_report["html"] == built_report.html


def test_html_parses_and_is_well_nested(page):
    _, parser = page
    assert parser.errors == []
    assert parser.stack == []  # everything opened was closed


def test_every_section_title_present(page):
    _, parser = page
    for anchor, title in SECTION_TITLES.items():
        assert anchor in parser.ids
        assert title in parser.h2
    assert parser.h2[0] == "Contents"


def test_every_figure_inlined_as_png(page):
    _, parser = page
    for spec in figures.FIGURES:
        assert spec.key in parser.ids, spec.key
        src = parser.images.get(spec.key, "")
        assert src.startswith("data:image/png;base64,"), spec.key
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"


def test_no_external_urls(page):
    text, parser = page
    for tag, name, value in parser.attributes:
        if name in ("src", "href", "srcset", "action", "data", "poster"):
            assert value.startswith(("#", "data:")), (tag, name, value[:80])
            assert "http://" not in value and "https://" not in value
    assert not any(tag in ("script", "link", "iframe", "object") for tag, _, _ in parser.attributes)
    for css in parser.styles:
        assert "@import" not in css and "url(" not in css and "@font-face" not in css
    assert "http://" not in text and "https://" not in text  # nothing in the fixture brings one


def test_summary_counts_and_versions(page, fixture_records):
    text, _ = page
    summary = _section(text, "summary")
    ok = sum(r["status"] == "ok" for r in fixture_records)
    assert f"<strong>{ok} ok</strong>" in summary and "<strong>1 failed</strong>" in summary
    assert "usnet-opt 0.1.0" in summary and "0123456789ab" in summary and "results.sqlite" in summary


def test_claims_ledger_verdicts_coloured(page):
    text, _ = page
    claims = _section(text, "claims")
    for verdict in tables.VERDICTS:
        css = "v-" + "-".join(verdict.split())
        assert f'<span class="verdict {css}">{verdict}</span>' in claims
    assert "The standard Rician form gives 114.7 m." in claims  # corrected statement
    assert "printed_range_m: 0.861" in claims  # dict evidence flattened
    assert "quick profile: 2 runs per count" in claims  # size note
    assert all(f"<td>C{i}</td>" in claims for i in range(1, 6))


def test_failed_trial_listed_with_error(page):
    text, _ = page
    failed = _section(text, "failed")
    assert FAILED_ERROR in failed and "1 trial failed" in failed and "Traceback" in failed
    # and it is counted next to Fig. 11, never silently dropped
    fig11 = re.search(r'<div class="figure" id="fig11">(.*?)<div class="provenance">(.*?)</div>', text, re.S).group(2)
    assert "+1 failed" in fig11


def test_paper_and_measured_notes(page, fixture_records):
    from validation.experiments.specs import experiment_specs

    text, _ = page
    specs = {spec.name: spec for spec in experiment_specs("quick")}
    for spec in figures.FIGURES:
        block = re.search(rf'<div class="figure" id="{spec.key}">(.*?)<div class="provenance">', text, re.S).group(1)
        assert "The paper reports" in block and "We measured" in block
        assert str(escape(specs[spec.spec_name].paper_says)) in block, spec.key
    # the J_c ratio of Figs. 15-16, recomputed here from the records
    general = [r["metrics"] for r in fixture_records if r["experiment"] == "fig15_16"]
    for suffix, setting in (("", "toolkit default"), ("-paper", "paper settings"), ("-published", "authors&#39; code")):
        glob = np.mean([m["J_c"] for m in general if m["label"] == "crmgcm-glob" + suffix])
        mon = np.mean([m["J_c"] for m in general if m["label"] == "crmgcm" + suffix and m["information"] == "monitoring"])
        assert f"= {mon:.3f} / {glob:.3f} = {100 * mon / glob:.1f}% ({setting})" in text
    # per setting; the fixture's CR-MGC (paper settings) is slower than SIDR and HERO everywhere
    assert "CR-MGC: lowest at every count" in text and "CR-MGC (meta): lowest at every count" in text
    assert "CR-MGC (paper settings): lowest at 0 of 5 counts (not at 10, 50, 100, 150, 190)" in text


def test_provenance_of_every_figure(page):
    text, _ = page
    provenance = _section(text, "provenance")
    for spec in figures.FIGURES:
        assert f'href="#{spec.key}"' in provenance
    block = re.search(r'<div class="figure" id="fig11">.*?<div class="provenance">(.*?)</div>', text, re.S).group(1)
    assert "seeds: 0-1" in block and "profile: quick" in block and "git 0123456789ab" in block
    assert "one_off_trial" in block and "results.sqlite" in block


def test_figures_none_without_records_and_figure_with():
    for spec in figures.FIGURES:
        assert spec.draw([]) is None
        assert spec.measure([]) == "No records."


def test_figure_functions_return_figures(fixture_records):
    ok = [r for r in fixture_records if r["status"] == "ok"]
    for spec in figures.FIGURES:
        figure = spec.draw(ok)
        assert isinstance(figure, Figure), spec.key
        assert figure.axes, spec.key


def test_js_summary_counts_unhealed_as_horizon(fixture_records):
    frame = tables.js_summary(fixture_records)
    row = frame[(frame["method"] == "cen") & (frame["destroyed"] == 190)].iloc[0]
    healed = [r["metrics"] for r in fixture_records if r["experiment"] == "fig11" and r["status"] == "ok"
              and r["metrics"]["method"] == "cen" and r["metrics"]["destroyed"] == 190 and r["metrics"]["healed"]]
    assert row["runs"] == 2 and row["healed"] == 1
    assert row["mean_J_s_steps"] == pytest.approx((450 + healed[0]["J_s_script"]) / 2)
    assert row["mean_J_s_m"] == pytest.approx(healed[0]["max_displacement_m"])  # healed runs only
    # the failed csds trial is not a run
    assert frame[(frame["method"] == "csds") & (frame["destroyed"] == 150)].iloc[0]["runs"] == 1


def test_gap_summary_uses_connected_plans(fixture_records):
    summary = tables.gap_summary(fixture_records).set_index("planner")
    assert summary.loc["gcn2017", "connected_share"] == 0
    assert np.isnan(summary.loc["gcn2017", "median_ratio_to_bound"])
    assert summary.loc["misocp", "median_ratio_to_bound"] == pytest.approx(140 / 120)
    assert list(summary.index)[:4] == ["crmgc", "crmgc-reference-code", "gcn2017", "cen"]


def test_tables_of_times_and_jc(fixture_records):
    times = tables.online_times(fixture_records)
    crmgc = times[(times["method"] == "crmgc") & (times["source"] == "fig11")].iloc[0]
    assert crmgc["mean_online_time_per_step_s"] == pytest.approx(2e-3 * 1.05)
    jc = tables.jc_summary(fixture_records)
    assert set(jc["information"]) == {"global", "monitoring"} and (jc["scenarios"] == 3).all()


def test_format_seeds():
    assert tables.format_seeds([3, 0, 1, 2, 7, None, 9, 8]) == "0-3, 7-9"
    assert tables.format_seeds([]) == "none"


def test_missing_store_is_an_error(tmp_path):
    with pytest.raises(DataFileError, match="does not exist"):
        build_report(tmp_path / "nope.sqlite", tmp_path / "out", profile="quick", pdf=False)
    with pytest.raises(InvalidParameterError):
        collect_report(tmp_path / "nope.sqlite", profile="")


def test_empty_store_renders_empty_sections(tmp_path):
    store = tmp_path / "empty.sqlite"
    ResultStore(store).close()
    paths = build_report(store, tmp_path / "out", profile="quick", pdf=False)
    text = paths.html.read_text(encoding="utf-8")
    assert paths.pdf is None
    assert text.count("No records of") == len(figures.FIGURES)
    assert "No trial failed." in text and 'The store holds no records of the experiment "claims"' in text


def test_other_profiles_are_left_out(tmp_path):
    store = tmp_path / "mixed.sqlite"
    metrics = {"c_values": [0.0, 1.0], "clusters": [4, 1], "d_min_m": 150.0, "n_remaining": 190}
    with ResultStore(store) as writer:
        for profile in ("quick", "paper"):
            trial = Trial("fig6", {"n_uavs": 200, "swarm_seed": 0, "profile": profile, "destroyed": 10,
                                   "c_values": [0.0, 1.0]}, seed=0)
            writer.write(trial, _outcome(metrics))
    context = collect_report(store, profile="paper")
    assert context["summary"]["ok"] == 1 and context["summary"]["other_profiles"] == 1
    assert json.dumps(collect_report(store, profile=None)["summary"]["ok"]) == "2"


def test_only_renders_the_chosen_experiments(fixture_store, tmp_path):
    paths = build_report(fixture_store, tmp_path / "out", profile="quick", only=["fig11", "claims"])
    text = paths.html.read_text(encoding="utf-8")
    parser = _Page()
    parser.feed(text)
    shown = {spec.key for spec in figures.FIGURES if spec.key in parser.ids}
    assert shown == {"fig11", "fig17"}  # Fig. 17 reads the Fig. 11 records
    assert "only fig11, claims" in text and "<td>C3</td>" in text
    assert FAILED_ERROR in _section(text, "failed")
    with pytest.raises(InvalidParameterError):
        collect_report(fixture_store, profile="quick", only="fig11")


def test_figures_13_14_mark_the_destruction_events():
    general = {"experiment": "fig15_16", "status": "ok", "parameters": {}, "seed": 0,
               "metrics": {"method": "cen", "scenario": "general-01", "information": "monitoring",
                           "clusters": [1] * 12 + [4] * 3 + [1] * 20}}
    # general-01 as the paper's Fig. 13/14 text gives it, plus the shipped file's last event.
    expected = [(10, 50), (90, 8), (100, 9), (131, 7), (230, 20), (310, 1)]
    assert figures.scenario_events("general-01") == expected
    assert figures.scenario_events("my-own-scenario") == []
    figure = figures.figure_13_14([general])
    for ax in figure.axes:
        marked = sorted(int(line.get_xdata()[0]) for line in ax.lines if line.get_linestyle() == ":")
        assert marked == [step for step, _ in expected]
    assert "Destructions: 50 at step 10, 8 at step 90" in figures.measure_13_14([general])


def test_variant_labels_read_as_the_settings():
    assert figures.method_label("crmgc") == "CR-MGC"
    assert figures.method_label("crmgc-meta") == "CR-MGC (meta)"
    assert figures.method_label("crmgc-paper") == "CR-MGC (paper settings)"
    assert figures.method_label("crmgc-reference-code") == "CR-MGC (authors' code settings)"
    assert figures.method_label("crmgcm-paper") == "CR-MGCM (paper settings)"
    assert figures.method_label("crmgcm-published") == "CR-MGCM (authors' code)"
    assert figures.method_label("crmgcm-glob-published") == "CR-MGCM_glob (authors' code)"
    assert figures.split_label("crmgcm-glob") == ("crmgcm-glob", None)
    assert figures.method_label("something-published") == "something-published"


def test_figures_tolerate_none_values():
    """None (not healed, not converged, a missing step) never breaks a figure."""
    general = {"experiment": "fig15_16", "status": "ok", "parameters": {}, "seed": 0,
               "metrics": {"method": "cen", "scenario": "general-01", "information": "global", "J_c": None,
                           "clusters": [3, None, 1], "online_time_per_step_s": None}}
    sweep = {"experiment": "fig8", "status": "ok", "parameters": {"destroyed": 10}, "seed": 0,
             "metrics": {"epsilon_values": [1.0, 2.0], "k_star": [None, None], "L_max_m": [None, None],
                         "reason": ["max_iterations", "diverged"]}}
    one_off = {"experiment": "fig11", "status": "ok", "parameters": {"destroyed": 50}, "seed": 0,
               "metrics": {"method": "crmgc", "healed": False, "steps_to_connect": None, "J_s_script": None,
                           "max_displacement_m": None, "online_time_per_step_s": 0.01}}
    assert isinstance(figures.figure_13_14([general]), Figure)
    assert figures.figure_15_16([general]) is None  # no finite J_c to draw
    assert isinstance(figures.figure_8([sweep]), Figure)
    assert "2 of 2 runs did not converge" in figures.measure_8([sweep])
    assert "divergence seen at epsilon = 2" in figures.measure_8([sweep])
    assert isinstance(figures.figure_11([one_off]), Figure)
    assert "mean_J_s_steps" in tables.js_summary([one_off])
    assert tables.js_summary([one_off])["mean_J_s_steps"].iloc[0] == 450  # not healed counts as T
