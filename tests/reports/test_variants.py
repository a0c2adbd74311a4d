"""The report's figures, measures and tables of the method variants (CR-MGC and CR-MGCM under the
toolkit's default, the paper's settings and the authors' code's), from the records of the real
trial functions in the session's store (conftest.py): the quick profile's own trials at 10 RUAVs
with GCNs of width 8. A renamed label, setting or metric breaks these tests."""

from __future__ import annotations

from dataclasses import replace

from reports import figures, tables
from usnet_opt.methods.registry import method_style, register_method, unregister_method
from validation.experiments import METHOD_VARIANTS, experiment_spec

from tests.reports.conftest import FIG12_LABELS, GENERAL, stored

#: Every label of the one-off comparisons (Fig. 11 runs each).
ONE_OFF = {"crmgc", "crmgc-meta", "crmgc-paper", "crmgc-reference-code", "gcn2017", "hero", "sidr", "csds", "cen", "gco",
           "mst-socp", "mdsg-apf"}


def _typed(records: list[dict], experiment: str) -> list:
    kind = experiment_spec(experiment).record
    return [kind.from_dict(r["metrics"]) for r in records if r["experiment"] == experiment and r["status"] == "ok"]


def _legend(figure) -> list[str]:
    return [text.get_text() for legend in [*figure.legends, *(ax.get_legend() for ax in figure.axes)] if legend
            for text in legend.get_texts()]


def _ticks(figure) -> list[str]:
    return [label.get_text() for ax in figure.axes for label in ax.get_xticklabels()]


def test_records_carry_the_labels(ok_records):
    one_off = {record.label: record for record in _typed(ok_records, "fig11")}
    assert set(one_off) == ONE_OFF
    assert one_off["crmgc-reference-code"].method == "crmgc" and one_off["crmgc-reference-code"].preset == "reference-code"
    assert {label for label in ONE_OFF if label.startswith("crmgc-")} == {
        label for label, record in one_off.items() if record.method == "crmgc" and label != "crmgc"}
    general = {(record.scenario, record.information, record.label) for record in _typed(ok_records, "fig15_16")}
    assert general == {(scenario, information, label) for (scenario, information), labels in GENERAL.items() for label in labels}
    (fig12,) = _typed(ok_records, "fig12")
    assert set(fig12.traces) == set(FIG12_LABELS) and fig12.traces["crmgc-meta"].method == "crmgc"


def test_figure_11_legend_and_line_styles(ok_records):
    figure = figures.figure_11(ok_records)
    legend = _legend(figure)
    assert {"CR-MGC", "CR-MGC (authors' code settings)", "CEN", "GCO (reference)"} <= set(legend)
    lines = {line.get_label(): line for line in figure.axes[0].get_lines()}
    default, variant, reference = lines["CR-MGC"], lines["CR-MGC (authors' code settings)"], lines["GCO (reference)"]
    assert default.get_linestyle() == "-" and reference.get_linestyle() == "--" and reference.get_marker() == ""
    # told apart from the default by colour and marker, and from the dashed references by its dash pattern
    assert variant.get_color() != default.get_color() and variant.get_marker() not in (default.get_marker(), "")
    assert figures._line("crmgc-reference-code")["linestyle"] not in ("-", "--")


def test_measure_11_per_setting(ok_records):
    text = figures.measure_11(ok_records)
    assert "Against GCN-2017, HERO, SIDR, CSDS, CEN: CR-MGC: lowest at" in text
    assert "Against MDSG-APF: CR-MGC: lowest at" in text
    assert "; CR-MGC (authors' code settings): lowest at" in text


def test_figure_12_traces_every_setting(ok_records):
    figure = figures.figure_12(ok_records)
    assert {"CR-MGC", "CR-MGC (meta)", "CR-MGC (authors' code settings)", "CEN", "GCO", "HERO"} <= set(_legend(figure))
    text = figures.measure_12(ok_records)
    assert "under the other settings (largest displacement, connected at): CR-MGC (meta) " in text
    assert "CR-MGC (authors' code settings)" in text


def test_general_figures_per_setting(ok_records):
    legend = _legend(figures.figure_13_14(ok_records))
    assert {"CR-MGCM", "CR-MGCM (authors' code)", "CR-MGCM$_{glob}$", "CR-MGCM$_{glob}$ (authors' code)"} <= set(legend)
    assert {"CR-MGCM (authors' code)", "CR-MGCM$_{glob}$ (authors' code)"} <= set(_ticks(figures.figure_15_16(ok_records)))
    text = figures.measure_15_16(ok_records)
    assert "J_c(CR-MGCM) / J_c^G(CR-MGCM_glob) = " in text
    assert "(toolkit default, 1 scenario), = " in text and text.endswith("(authors' code, 1 scenario).")


def test_figure_17_bars_per_setting(ok_records):
    ticks = set(_ticks(figures.figure_17(ok_records)))
    assert {"CR-MGC", "CR-MGC (authors' code settings)", "CR-MGCM (authors' code)", "CR-MGCM$_{glob}$ (authors' code)"} <= ticks
    assert "CR-MGC (authors' code settings) x" in figures.measure_17(ok_records)


def test_figures_9_10_per_setting(ok_records):
    titles = [ax.get_title() for ax in figures.figure_9(ok_records).axes]
    assert "paper settings (gradient update): query set" in titles
    assert "authors' code settings (adam-delta update): query set" in titles
    text = figures.measure_9(ok_records)
    assert text.startswith("paper settings (gradient update): query loss, mean of the first and the last 1 of 3 episodes: "
                           "n = 10 ")
    assert "; n = 12 " not in text and ", n = 12 " in text  # every stored n, then their mean
    assert "authors' code settings (adam-delta update): query loss, mean of the first and the last" in text
    titles = [ax.get_title() for ax in figures.figure_10(ok_records).axes]
    assert titles == ["paper settings (meta: store shipped)",
                      "authors' code settings (meta: meta-trained in the trial (2 episodes))"]
    text = figures.measure_10(ok_records)
    assert text.count("the meta parameters against the random start: first episode ") == 2


def test_tables_per_label(ok_records):
    assert "CR-MGC (authors' code settings)" in tables.js_summary_wide(ok_records).columns
    assert {"crmgcm-published", "crmgcm-glob-published"} <= set(tables.jc_summary(ok_records)["method"])
    assert "crmgc-reference-code" in set(tables.online_times(ok_records)["method"])
    assert {"crmgc", "crmgc-reference-code"} <= set(tables.gap_summary(ok_records)["planner"])


def test_report_names_the_settings(built_report):
    text = built_report.html.read_text(encoding="utf-8")
    assert "<h3>Method settings</h3>" in text and "<td>crmgcm-published</td>" in text
    assert "CR-MGC (authors&#39; code settings)" in text
    assert "preset: fair, paper, reference-code" in text  # Fig. 11's provenance names every preset


def test_shipped_meta_effect_is_stated(ok_records):
    records = _typed(ok_records, "fig11")
    assert {r.initialisation for r in records if r.label in ("crmgc-meta", "crmgc-paper")} == {"meta"}
    assert {r.initialisation for r in records if r.label == "crmgc"} == {"random"}
    text = figures.measure_11(ok_records)
    assert "Shipped meta initialisation: CR-MGC (meta) against CR-MGC on the same 2 cases: mean J_s " in text
    assert "CR-MGC (paper settings)" in text


def test_every_spec_label_reads_as_its_setting():
    for label, variant in METHOD_VARIANTS.items():
        base, setting = figures.split_label(label)
        assert base == variant.method and (setting or "default") == variant.setting
        assert figures.method_label(label).startswith(method_style(variant.method).label)
        assert label in figures.VARIANT_COLOURS or setting is None  # each variant has its own colour


def test_a_meta_label_that_started_at_random_is_said(ok_records):
    (base,) = [r for r in _typed(ok_records, "fig11") if r.label == "crmgc-meta"][:1]

    def run(label, seed, initialisation, steps):
        record = replace(base, label=label, meta_store=None if label == "crmgc" else "shipped", initialisation=initialisation,
                         destroyed=100, healed=True, steps_to_connect=steps, J_s_script=steps - 1,
                         J_s_m=float(steps))
        return stored("fig11", record, seed=seed)

    records = [run("crmgc", 0, "random", 50), run("crmgc-meta", 0, "meta", 50), run("crmgc", 1, "random", 80),
               run("crmgc-meta", 1, "random", 60)]
    text = figures.measure_11(records)
    assert "Runs with a meta store that found no meta parameters for their n and started at random: CR-MGC (meta) 1 of 2." in text
    assert "CR-MGC (meta) against CR-MGC on the same 2 cases: mean J_s 55 versus 65 steps (lower by 15%); faster in 1, slower in 0, " \
           "equal in 1 case; " in text


def test_a_method_says_how_reports_show_it():
    from usnet_opt.methods.cen import CEN

    class Beacon(CEN):
        name = "test-beacon"
        label = "Beacon-2026"
        colour = "#123456"
        display_order = 15  # between CR-MGC (10) and CR-MGCM_glob (20)

    register_method("test-beacon", Beacon)
    try:
        figures._style.cache_clear()
        assert figures.method_label("test-beacon") == "Beacon-2026"
        assert figures._color("test-beacon") == "#123456"
        assert figures._method_order(["hero", "test-beacon", "crmgcm-glob", "crmgc", "nosuch"]) == [
            "crmgc", "test-beacon", "crmgcm-glob", "hero", "nosuch"]
    finally:
        unregister_method("test-beacon")
        figures._style.cache_clear()
