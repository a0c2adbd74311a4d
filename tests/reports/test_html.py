"""The HTML report (reports/html.py), its figures (reports/figures.py) and tables
(reports/tables.py), rendered from a small result store of the real trial functions (see
conftest.py). Expected values are computed from the stored records, never written by hand."""

from __future__ import annotations

import base64
import re
from dataclasses import replace
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from markupsafe import escape
from html import unescape
from matplotlib.figure import Figure

from reports import figures, tables
from reports.evidence import raw_evidence, readable_evidence
from reports.html import SECTION_TITLES, build_report, collect_report, report_steps
from usnet_opt.campaign import ResultStore, Trial
from usnet_opt.errors import DataFileError, InvalidParameterError
from validation.experiments import EXPERIMENTS, RecordSchemaError, experiment_names, experiment_spec
from validation.experiments import general_ued, gco_sweep, one_off

from tests.reports.conftest import FAILING_OPTIONS, PROFILE, outcome, stored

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


def _typed(records: list[dict], experiment: str) -> list:
    """The typed records of one experiment's ok trials."""
    kind = experiment_spec(experiment).record
    return [kind.from_dict(r["metrics"]) for r in records if r["experiment"] == experiment and r["status"] == "ok"]


def _failed(records: list[dict]) -> dict:
    (failed,) = [r for r in records if r["status"] == "failed"]
    return failed


def test_report_files_written(built_report):
    assert built_report.html.name == "index.html" and built_report.html.stat().st_size > 10_000
    assert built_report.pdf is not None and built_report.pdf.name == "report.pdf"
    assert built_report.as_dict()["html"] == str(built_report.html)
    # the CLI reads it as a dict
    assert isinstance(built_report, dict) and built_report["html"] == built_report.html


def test_the_rendering_reports_each_step_once_in_order(report_build):
    paths, calls = report_build
    steps = report_steps(pdf=True)
    # one call per step, counted from 1 to the total the first call announced, the PDF last
    assert [step for step, _, _ in calls] == steps
    assert [done for _, done, _ in calls] == list(range(1, len(steps) + 1))
    assert {total for _, _, total in calls} == {len(steps)}
    # a step per figure of the page and per section, the PDF written by the time its step is reported
    assert {spec.key for spec in figures.FIGURES} | {"benchmark tables", "scale", "tables", "mdsg", "morphica"} <= set(steps)
    assert steps[-3:] == ["data", "html", "pdf"] and paths.pdf.is_file()
    # --only leaves out the other experiments' figures; without the PDF there is no PDF step
    assert report_steps(only=["fig11"]) == ["records", "fig11", "fig17", "profiles-one-off", "benchmark tables", "scale",
                                            "tables", "mdsg", "morphica", "data", "html"]
    with pytest.raises(InvalidParameterError, match="'only' parameter of report_steps"):
        report_steps(only=["nosuch"])


def test_html_parses_and_is_well_nested(page):
    _, parser = page
    assert parser.errors == []
    assert parser.stack == []  # everything opened was closed


def test_every_section_title_present(page):
    _, parser = page
    for anchor, title in SECTION_TITLES.items():
        assert anchor in parser.ids
        assert title in parser.h2
    # The summary opens the page; the contents follow it.
    assert parser.h2[:2] == [SECTION_TITLES["summary"], "Contents"]


def test_every_figure_inlined_as_png(page):
    text, parser = page
    assert "could not be drawn" not in text  # no figure failed on the stored records
    for spec in figures.FIGURES:
        assert spec.key in parser.ids, spec.key
        src = parser.images.get(spec.key, "")
        assert src.startswith("data:image/png;base64,"), spec.key
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"


def test_no_external_urls(page):
    text, parser = page
    for tag, name, value in parser.attributes:
        if name in ("src", "href", "srcset", "action", "data", "poster"):
            # Besides anchors and inlined images, only links to the report's own data files (issue 19).
            local = tag == "a" and name == "href" and (value == "manifest.json" or value.startswith("instances/"))
            assert value.startswith(("#", "data:")) or local, (tag, name, value[:80])
            assert "http://" not in value and "https://" not in value
    assert not any(tag in ("script", "link", "iframe", "object") for tag, _, _ in parser.attributes)
    for css in parser.styles:
        assert "@import" not in css and "url(" not in css and "@font-face" not in css
    assert "http://" not in text and "https://" not in text  # nothing in the records brings one


def test_summary_counts_planned_and_versions(page, fixture_records):
    text, _ = page
    summary = _section(text, "summary").replace("<wbr>", "")  # the store's path may wrap at its parts
    ok = sum(r["status"] == "ok" for r in fixture_records)
    assert f"<strong>{ok} ok</strong>" in summary and "<strong>1 failed</strong>" in summary
    # the planned count is the one the run stored: every planned trial ran, none is missing
    assert f"{len(fixture_records)} trials stored for this profile" in summary
    assert f"The latest run planned {len(fixture_records)}; 0 of them are missing from the store." in summary
    rows = re.findall(r"<tr><td>(\w+)</td><td>[^<]*</td><td class=\"num\">(\d+)</td><td class=\"num\">(\d+)</td>\s*"
                      r"<td class=\"num\">(\d+)</td><td class=\"num\">(\d+)</td><td class=\"num\">(\d+)</td></tr>", summary)
    assert {name for name, *_ in rows} == set(experiment_names())
    for name, planned, ok_count, failed, missing, unplanned in rows:
        mine = [r for r in fixture_records if r["experiment"] == name]
        assert (int(ok_count) + int(failed), int(planned), int(missing), int(unplanned)) == (len(mine), len(mine), 0, 0)
    record = fixture_records[0]
    assert f"usnet-opt {record['package_version']}" in summary and "results.sqlite" in summary
    assert (record["git_commit"] or "none recorded")[:12] in summary


def test_claims_ledger_verdicts_coloured(page, ok_records):
    text, _ = page
    claims = _section(text, "claims")
    ledger = _typed(ok_records, "claims")
    assert len({claim.verdict for claim in ledger}) >= 3  # the fixture's claims differ in verdict
    for claim in ledger:
        css = "v-" + "-".join(claim.verdict.split())
        # each claim in its own section, headed by its id and verdict
        article = re.search(rf'<article class="claim" id="claim-{re.escape(claim.id)}">(.*?)</article>', claims,
                            re.S).group(1)
        assert f'<h3>{claim.id} <span class="verdict {css}">{claim.verdict}</span></h3>' in article
        assert str(escape(claim.source)) in article and str(escape(claim.statement)) in article
        if claim.corrected_statement:
            assert str(escape(claim.corrected_statement)) in article
        if claim.size_note:
            assert str(escape(claim.size_note)) in article
        # the readable evidence in its section, the raw JSON behind a details element
        first = readable_evidence(claim.evidence)[0]
        assert str(escape(first["items"][0] if first["kind"] == "bullets" else first["title"])) in article
        raw = f'<details class="raw-evidence"><summary>raw JSON</summary><pre>{escape(raw_evidence(claim.evidence))}</pre>'
        assert raw in article
    for verdict in tables.VERDICTS:  # every verdict has its colour, stored or not
        assert ".v-" + "-".join(verdict.split()) in text


def test_raw_evidence_in_the_print_appendix(page, ok_records):
    text, parser = page
    appendix = re.search(r'<section id="appendix-evidence" class="appendix print-only">(.*?)</section>', text, re.S).group(1)
    for claim in _typed(ok_records, "claims"):
        assert f"raw-{claim.id}" in parser.ids
        assert str(escape(raw_evidence(claim.evidence))) in appendix
    css = "".join(parser.styles)
    # on screen the appendix is hidden and the details element shown; in print the reverse
    assert ".print-only { display: none; }" in css and "details.raw-evidence { display: none; }" in css


def test_summary_opens_with_verdict_counts_and_a_row_per_claim(page, ok_records):
    text, _ = page
    summary = _section(text, "summary")
    ledger = _typed(ok_records, "claims")
    counts = {verdict: sum(claim.verdict == verdict for claim in ledger) for verdict in tables.VERDICTS}
    opening = summary.split("<h3>What was run</h3>")[0]  # before the metadata
    assert f"Of the {len(ledger)} claims of the paper checked" in opening
    for verdict, count in counts.items():
        assert f'<span class="verdict v-{"-".join(verdict.split())}">{verdict}: {count}</span>' in opening
    # the page opens with the table: nothing but the title and the verdict counts before it
    assert text.index('<table class="claim-summary">') < text.index('<nav class="toc"') < text.index('<section id="claims">')
    body = re.search(r'<table class="claim-summary">.*?<tbody>(.*?)</tbody>', opening, re.S).group(1)
    rows = re.findall(r'<tr><td class="claim-id"><a href="#claim-([\w.-]+)">\1</a></td>\s*<td><span class="verdict '
                      r'v-[\w-]+">([^<]+)</span></td>\s*<td>(.*?)</td></tr>', body, re.S)
    assert sorted(claim_id for claim_id, _, _ in rows) == sorted(claim.id for claim in ledger)
    # failures first: verdicts never get more severe down the table
    severity = ("fails", "not reproducible", "holds with correction", "not checkable", "holds")
    order = [severity.index(verdict) for _, verdict, _ in rows]
    assert order == sorted(order)
    by_id = {claim.id: claim for claim in ledger}
    for claim_id, verdict, evidence in rows:
        assert verdict == by_id[claim_id].verdict and f'id="claim-{claim_id}"' in text  # links to its section
        # one line of evidence, the long form in the claim's section
        assert 0 < len(unescape(evidence)) <= tables.SUMMARY_EVIDENCE_CHARS and "<" not in evidence
        claim = by_id[claim_id]
        if claim.corrected_statement:
            assert unescape(evidence).rstrip("\u2026") in claim.corrected_statement


def test_a_quick_report_says_it_is_smoke_sized_and_what_it_left_out(page, fixture_store):
    from validation.claims import claim_ids
    from validation.experiments.profiles import quick_size_notes, sizes

    text, _ = page
    # under the title, before the summary: a one-line flag linking to the note in the summary
    header = text.split("</header>")[0]
    assert 'id="quick-profile-flag"' in header and "not the paper's" in header and 'href="#quick-profile-note"' in header
    summary = _section(text, "summary")
    assert 'id="quick-profile-note"' in summary
    note = summary.split('id="quick-profile-note"')[1].split("</div>")[0]
    # every size the profile shrinks, from the profiles' own sizes, and every claim it does not run
    assert all(str(escape(line)) in note for line in quick_size_notes())
    assert f"{sizes('quick').hyper_reps} seeds per destroyed count (paper profile: {sizes('paper').hyper_reps})" in note
    left_out = [claim_id for claim_id in claim_ids() if claim_id not in claim_ids(quick_only=True)]
    assert left_out and f"{len(left_out)} of its checks" in note and all(claim_id in note for claim_id in left_out)
    # a run of another tag of the quick profile says it too; the paper profile and no profile do not
    assert collect_report(fixture_store, profile="quick [methods: hero]")["profile_note"]["claims_left_out"] == left_out
    assert collect_report(fixture_store, profile="paper")["profile_note"] is None
    assert collect_report(fixture_store, profile=None)["profile_note"] is None


def test_fig9_claim_and_figure_state_one_trend(ok_records, monkeypatch):
    """The ledger's fig9-meta-loss and Fig. 9's text compute the query-loss trend alike: fed the
    fixture's stored curves, the claim reports the tenths Fig. 9 states for the same n."""
    import validation.experiments.meta_learning as meta_learning
    from validation.claims import run_claim
    from validation.claims.meta_learning import loss_trend

    stored = {record.preset: record for record in _typed(ok_records, "fig9") if record.n == max(r.n for r in _typed(ok_records, "fig9"))}
    assert set(stored) == {"paper", "reference-code"}
    monkeypatch.setattr(meta_learning, "meta_training_trial",
                        lambda parameters, seed: {"query_loss": list(stored[parameters["preset"]].query_loss), "time_s": 0.0})
    evidence = run_claim("fig9-meta-loss")["evidence"]["settings"]
    text = figures.measure_9(ok_records)
    for preset, record in stored.items():
        trend = loss_trend(record.query_loss)
        assert (evidence[preset]["first_tenth_mean"], evidence[preset]["last_tenth_mean"]) == (trend.first, trend.last)
        assert evidence[preset]["decreasing"] == trend.decreasing
        change = "drops" if trend.decreasing else "does not drop"
        assert f"n = {record.n} {figures._fmt(trend.first)} -> {figures._fmt(trend.last)} ({change})" in text


def test_failed_trial_listed_with_error(page, fixture_records):
    text, _ = page
    failed = _failed(fixture_records)
    assert failed["parameters"]["options"] == FAILING_OPTIONS
    section = _section(text, "failed")
    assert str(escape(failed["error"])) in section and "1 trial failed" in section and "Traceback" in section
    # and it is counted next to Fig. 11, never silently dropped
    fig11 = re.search(r'<div class="figure" id="fig11">(.*?)<div class="provenance">(.*?)</div>', text, re.S).group(2)
    assert "+1 failed" in fig11


def _lowest_verdict(js: dict[str, dict[int, float]], label: str) -> str:
    """What measure_11 says of ``label`` against the paper's other algorithms (test oracle)."""
    others = {m: v for m, v in js.items() if figures.split_label(m)[0] != "crmgc" and m not in figures.REFERENCE_METHODS}
    losses = [k for k in sorted(js[label]) if any(k in v and v[k] < js[label][k] for v in others.values())]
    if not losses:
        return f"{figures.method_label(label)}: lowest at every count"
    shown = len(js[label])
    counts = "count" if shown == 1 else "counts"
    return (f"{figures.method_label(label)}: lowest at {shown - len(losses)} of {shown} {counts} "
            f"(not at {', '.join(map(str, losses))}")


def test_paper_and_measured_notes(page, ok_records):
    text, _ = page
    specs = {spec.name: spec for spec in EXPERIMENTS}
    for spec in figures.FIGURES:
        block = re.search(rf'<div class="figure" id="{spec.key}">(.*?)<div class="provenance">', text, re.S).group(1)
        assert "The paper reports" in block and "We measured" in block
        assert str(escape(specs[spec.spec_name].paper_says)) in block, spec.key
    # the J_c ratio of Figs. 15-16 under each setting, recomputed here from the records
    general = _typed(ok_records, "fig15_16")
    for suffix, setting in (("", "toolkit default"), ("-paper", "paper settings"), ("-published", "authors&#39; code")):
        glob = np.mean([r.J_c for r in general if r.label == "crmgcm-glob" + suffix])
        mon = np.mean([r.J_c for r in general if r.label == "crmgcm" + suffix and r.information == "monitoring"])
        scenarios = sum(r.label == "crmgcm" + suffix and r.information == "monitoring" for r in general)
        within = "within" if abs(mon / glob - 0.311 / 0.317) <= 0.05 else "not within"
        ratio = f"{100 * mon / glob:.1f}%, {within} 5 points of the paper&#39;s 98.1%" if glob > 0 else "undefined (J_c^G = 0)"
        counted = f"{scenarios} scenario" + ("" if scenarios == 1 else "s")
        assert f"= {mon:.3f} / {glob:.3f} = {ratio} ({setting}, {counted})" in text
    # Fig. 11's verdict per CR-MGC setting, recomputed from the records
    js: dict[str, dict[int, list[float]]] = {}
    for record in _typed(ok_records, "fig11"):
        steps = record.steps_to_connect if record.healed else record.horizon
        js.setdefault(record.label, {}).setdefault(record.destroyed, []).append(float(steps))
    means = {label: {k: float(np.mean(v)) for k, v in by_k.items()} for label, by_k in js.items()}
    for label in ("crmgc", "crmgc-meta", "crmgc-paper", "crmgc-reference-code"):
        assert str(escape(_lowest_verdict(means, label))) in text, label


def test_provenance_of_every_figure(page, fixture_records):
    text, _ = page
    provenance = _section(text, "provenance")
    for spec in figures.FIGURES:
        assert f'href="#{spec.key}"' in provenance
    block = re.search(r'<div class="figure" id="fig11">.*?<div class="provenance">(.*?)</div>', text, re.S).group(1)
    assert "seeds: 0-1" in block and f"profile: {PROFILE}" in block
    assert f"git {(fixture_records[0]['git_commit'] or 'none recorded')[:12]}" in block
    assert "one_off_trial" in block and "results.sqlite" in block
    assert f"experiment version {experiment_spec('fig11').version}" in block


def test_figures_none_without_records_and_figure_with():
    for spec in figures.FIGURES:
        assert spec.draw([]) is None
        assert spec.measure([]) == "No records."


def test_figure_functions_return_figures(ok_records):
    for spec in figures.FIGURES:
        figure = spec.draw(ok_records)
        assert isinstance(figure, Figure), spec.key
        assert figure.axes, spec.key


def test_a_renamed_metric_breaks_its_figure_loudly(ok_records, tmp_path):
    (record,) = [r for r in ok_records if r["experiment"] == "fig11"][:1]
    metrics = dict(record["metrics"])
    metrics["max_displacement_m"] = metrics.pop("J_s_m")  # rename: keep
    renamed = {**record, "metrics": metrics}
    with pytest.raises(RecordSchemaError, match=r"one_off.Record .*missing: \['J_s_m'\]; unknown: \['max_displacement_m'\]"):  # rename: keep
        figures.figure_11([renamed])
    with pytest.raises(RecordSchemaError):
        tables.js_summary([renamed])
    # a report of such a store stops with the message, rather than rendering an empty figure
    path = tmp_path / "renamed.sqlite"
    trial = Trial("fig11", record["parameters"], seed=record["seed"], version=record["version"])
    with ResultStore(path) as store:
        store.begin_run([trial], tag=PROFILE)
        store.write(trial, outcome(metrics))
    with pytest.raises(RecordSchemaError, match="run the experiment again"):
        collect_report(path, profile=PROFILE, only=["fig11"])


def test_js_summary_counts_unhealed_as_horizon(ok_records, fixture_records):
    healed = next(r for r in _typed(ok_records, "fig11") if r.healed)  # the store's order is not the test's
    unhealed = replace(healed, healed=False, steps_to_connect=None, J_s_script=healed.horizon, J_s_m=None)
    frame = tables.js_summary([stored("fig11", healed, seed=0), stored("fig11", unhealed, seed=1)])
    row = frame.iloc[0]
    assert (row["method"], row["destroyed"], row["runs"], row["healed"]) == (healed.label, healed.destroyed, 2, 1)
    assert row["mean_J_s_steps"] == pytest.approx((healed.horizon + healed.steps_to_connect) / 2)
    assert row["mean_J_s_m"] == pytest.approx(healed.J_s_m)  # healed runs only
    # the failed csds trial is not a run
    frame = tables.js_summary(fixture_records)
    assert frame[(frame["method"] == "csds") & (frame["destroyed"] == 190)].iloc[0]["runs"] == 2


def test_gap_summary_uses_connected_plans(ok_records):
    (instance,) = _typed(ok_records, "gaps")
    summary = tables.gap_summary(ok_records).set_index("planner")
    rows = {row.planner: row for row in instance.rows}
    assert set(summary.index) == set(rows) and all(row.error is None for row in rows.values())
    for planner, row in rows.items():
        assert summary.loc[planner, "connected_share"] == float(row.connected)
        if row.connected:  # the bound is certified: no connected plan beats it
            assert summary.loc[planner, "median_ratio_to_bound"] >= 1 - 1e-9
            assert row.gap_to_best >= -1e-12
    assert rows[instance.rows[0].best_known_by].gap_to_best == 0
    assert list(summary.index) == figures._method_order(rows)
    # a plan that is not connected has no ratio, and counts against the connected share
    broken = replace(instance, rows=tuple(replace(row, connected=False, ratio_to_bound=None, gap_to_best=None)
                                          if row.planner == "gcn2017" else row for row in instance.rows))
    summary = tables.gap_summary([stored("gaps", broken)]).set_index("planner")
    assert summary.loc["gcn2017", "connected_share"] == 0 and np.isnan(summary.loc["gcn2017", "median_ratio_to_bound"])


def test_tables_of_times_and_jc(ok_records):
    times = tables.online_times(ok_records)
    crmgc = times[(times["method"] == "crmgc") & (times["source"] == "fig11")].iloc[0]
    expected = [r.online_time_per_step_s for r in _typed(ok_records, "fig11") if r.label == "crmgc"]
    assert crmgc["runs"] == len(expected) == 2
    assert crmgc["mean_online_time_per_step_s"] == pytest.approx(np.mean(expected))
    jc = tables.jc_summary(ok_records).set_index(["information", "method"])
    assert set(jc.index.get_level_values(0)) == {"global", "monitoring"}
    assert jc.loc[("monitoring", "cen"), "scenarios"] == 2 and jc.loc[("monitoring", "crmgcm"), "scenarios"] == 1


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
    # Every paper figure, every figure of the solver-benchmark view, the scale figure and the
    # MDSG and MORPHICA sections say they have no records.
    from reports.benchmark_figures import BENCHMARK_FIGURES

    assert text.count("No records of") == len(figures.FIGURES) + len(BENCHMARK_FIGURES) + 3
    assert "No records of the mdsg experiment" in text and "No scale records." in text
    assert "No records of the morphica or limits experiments" in text
    assert "No trial failed." in text and 'The store holds no records of the experiment "claims"' in text


def test_every_record_means_every_current_record(ok_records, tmp_path):
    """Without a profile's plan the report reads every record, but not one an older version of
    its experiment wrote: stale and current runs never share a table."""
    path = tmp_path / "versions.sqlite"
    first, second = [r for r in ok_records if r["experiment"] == "fig6"][:2]
    current = Trial("fig6", first["parameters"], seed=first["seed"], version=first["version"])
    stale = Trial("fig6", second["parameters"], seed=second["seed"], version=first["version"] + "-old")
    with ResultStore(path) as store:
        store.begin_run([current, stale], tag="quick")
        store.write(current, outcome(first["metrics"]))
        store.write(stale, outcome(second["metrics"]))
    assert collect_report(path, profile=None, only=["fig6"])["summary"]["ok"] == 1


def test_profiles_are_tags_of_one_stored_trial(ok_records, tmp_path):
    """A trial both profiles plan is stored once and reported under both; a trial of an earlier
    plan is counted as not in the plan and not used."""
    path = tmp_path / "profiles.sqlite"
    fig6 = [r for r in ok_records if r["experiment"] == "fig6"][:3]
    shared, quick_only, old = (Trial("fig6", r["parameters"], seed=r["seed"], version=r["version"]) for r in fig6)
    with ResultStore(path) as store:
        store.begin_run([shared, old], tag="paper")
        store.begin_run([shared, quick_only], tag="quick")
        store.begin_run([shared], tag="paper")  # the paper profile's plan changed: `old` is no longer in it
        for trial, record in zip((shared, quick_only, old), fig6):
            store.write(trial, outcome(record["metrics"]))
        assert len(store) == 3
    paper = collect_report(path, profile="paper", only=["fig6"])
    quick = collect_report(path, profile="quick", only=["fig6"])
    assert (paper["summary"]["ok"], paper["summary"]["other_profiles"], paper["summary"]["planned"]) == (1, 2, 1)
    assert (quick["summary"]["ok"], quick["summary"]["other_profiles"], quick["summary"]["planned"]) == (2, 1, 2)
    (counts,) = paper["summary"]["counts"]
    assert (counts["planned"], counts["missing"], counts["unplanned"]) == (1, 0, 1)
    assert collect_report(path, profile=None, only=["fig6"])["summary"]["ok"] == 3
    # the figure of each profile reads only its records
    (entry,) = [e for e in paper["figures"] if e["key"] == "fig6"]
    assert entry["records"] == 1 and entry["provenance"]["profiles"] == "paper, quick"


def test_only_renders_the_chosen_experiments(fixture_store, fixture_records, tmp_path):
    paths = build_report(fixture_store, tmp_path / "out", profile="quick", only=["fig11", "claims"])
    text = paths.html.read_text(encoding="utf-8")
    parser = _Page()
    parser.feed(text)
    shown = {spec.key for spec in figures.FIGURES if spec.key in parser.ids}
    assert shown == {"fig11", "fig17"}  # Fig. 17 reads the Fig. 11 records
    claim = _typed(fixture_records, "claims")[0]
    assert "only fig11, claims" in text and f'<article class="claim" id="claim-{claim.id}">' in text
    assert str(escape(_failed(fixture_records)["error"])) in _section(text, "failed")
    with pytest.raises(InvalidParameterError):
        collect_report(fixture_store, profile="quick", only="fig11")
    with pytest.raises(InvalidParameterError, match=r"experiment names from \['fig6', .*'claims'\]. Got \['nosuch'\]"):
        collect_report(fixture_store, profile="quick", only=["fig11", "nosuch"])


def _markers(figure: Figure) -> list[list[int]]:
    return [sorted(int(line.get_xdata()[0]) for line in ax.lines if line.get_linestyle() == ":") for ax in figure.axes
            if ax.lines]


def test_figures_13_14_mark_the_destruction_events_of_the_records(ok_records):
    general = [r for r in ok_records if r["experiment"] == "fig15_16" and r["metrics"]["scenario"] == "general-01"]
    events = [tuple(event) for event in general[0]["metrics"]["events"]]
    # general-01 as the paper's Fig. 13/14 text gives it, up to the tests' horizon of 150 steps
    assert events == [(10, 50), (90, 8), (100, 9), (131, 7)]
    assert all([tuple(e) for e in r["metrics"]["events"]] == events for r in general)
    figure = figures.figure_13_14(general)
    assert _markers(figure) == [[step for step, _ in events]] * 2
    assert "Destructions: 50 at step 10, 8 at step 90, 9 at step 100, 7 at step 131." in figures.measure_13_14(general)
    # the markers are the record's: other events, other markers
    records = [stored("fig15_16", replace(general_ued.Record.from_dict(r["metrics"]), events=((5, 3),))) for r in general]
    assert _markers(figures.figure_13_14(records)) == [[5]] * 2


def test_reports_read_only_the_store():
    """No module of the report runs a simulation, re-plans the campaign, rebuilds an instance (the
    trials stored their instances' hashes) or imports the claims ledger."""
    sources = {path.name: path.read_text(encoding="utf-8") for path in Path(figures.__file__).parent.glob("*.py")}
    for name, source in sources.items():
        for forbidden in ("usnet_opt.sim", "campaign_trials", "build_trials", "scenario_by_name", "one_off_instance",
                          "initial_swarm", "scale_instance", "mdsg_instance", "from validation.claims",
                          "import validation.claims"):
            assert forbidden not in source, (name, forbidden)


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


def test_figures_tolerate_none_values(ok_records):
    """None (not healed, not converged, a missing step) never breaks a figure."""
    general = replace(_typed(ok_records, "fig15_16")[0], information="global", J_c=None, clusters=(3, None, 1),
                      online_time_per_step_s=None)
    sweep = replace(_typed(ok_records, "fig8")[0], grid=(1.0, 2.0), k_star=(None, None), L_max_m=(None, None),
                    reason=("max_iterations", "diverged"))
    one = replace(_typed(ok_records, "fig11")[0], healed=False, steps_to_connect=None, J_s_script=None,
                  J_s_m=None)
    assert isinstance(figures.figure_13_14([stored("fig15_16", general)]), Figure)
    assert figures.figure_15_16([stored("fig15_16", general)]) is None  # no finite J_c to draw
    assert isinstance(figures.figure_8([stored("fig8", sweep)]), Figure)
    assert "2 of 2 runs did not converge" in figures.measure_8([stored("fig8", sweep)])
    assert "divergence seen at epsilon = 2" in figures.measure_8([stored("fig8", sweep)])
    assert isinstance(figures.figure_11([stored("fig11", one)]), Figure)
    frame = tables.js_summary([stored("fig11", one)])
    assert frame["mean_J_s_steps"].iloc[0] == one.horizon  # not healed counts as T
    assert isinstance(gco_sweep.Record.from_dict(sweep.to_dict()), gco_sweep.Record)
    assert one_off.Record.from_dict(one.to_dict()) == one
