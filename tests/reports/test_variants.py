"""The report's figures, measures and tables of the method variants (CR-MGC and CR-MGCM under the
toolkit's default, the paper's settings and the authors' code's), from records of the real trial
functions: the quick profile's own trials, shrunk to 10 RUAVs (190 of 200 destroyed) and GCNs of
width 8 with a few episodes. A renamed label, setting or metric breaks these tests."""

from __future__ import annotations

import importlib

import pytest

from reports import figures, tables
from reports.html import build_report
from usnet_opt.campaign import ResultStore, Trial
from validation.experiments import campaign_trials, trial_registry

from tests.reports.conftest import _outcome

TINY = {"width": 8, "episodes": 3}
#: The one-off labels run here (the meta labels run in the last test).
ONE_OFF = ("crmgc", "crmgc-reference-code", "cen", "gco")
GENERAL = ("crmgcm", "crmgcm-published", "crmgcm-glob", "crmgcm-glob-published", "cen")


def _tiny(options: dict) -> dict:
    # The shipped store fixes the network's width: a meta label keeps it and only trains less.
    return {**options, "episodes": TINY["episodes"]} if "meta_store" in options else {**options, **TINY}


def _shrunk(trial: Trial) -> Trial | None:
    """The quick profile's trial at a test's size, or None when the test does not run it."""
    p = dict(trial.parameters)
    if trial.experiment == "fig11":
        if p["destroyed"] != 190 or p["label"] not in ONE_OFF:
            return None
        if p["method"] == "crmgc":
            p["options"] = _tiny(p["options"])
    elif trial.experiment == "fig9":
        if p["n"] != 20:
            return None
        p.update(n=10, episodes=3, gcn={**p["gcn"], "width": 8})
    elif trial.experiment == "fig10":
        if trial.seed != 0:
            return None
        p.update(destroyed=190, meta_episodes=2, gcn={"episodes": 4} if "meta_store" in p else {"width": 8, "episodes": 4})
    elif trial.experiment == "fig12":
        p.update(destroyed=190, methods={label: _tiny(o) if label.startswith("crmgc") else o
                                         for label, o in p["methods"].items() if label in ONE_OFF})
    elif trial.experiment == "fig15_16":
        if p["scenario"] != "general-01" or p["label"] not in GENERAL:
            return None
        if p["method"].startswith("crmgcm"):
            p["options"] = _tiny(p["options"])
    elif trial.experiment == "gaps":
        if trial.seed != 0 or p["destroyed"] != 190:
            return None
        p["planners"] = {label: _tiny(o) if label.startswith("crmgc") else o
                         for label, o in p["planners"].items() if label in ("cen", "crmgc", "crmgc-reference-code", "mst-socp")}
    else:
        return None
    return Trial(trial.experiment, p, seed=trial.seed, version=trial.version)


def _run(trials: list[Trial], path) -> list[dict]:
    functions = trial_registry()
    with ResultStore(path) as store:
        for trial in trials:
            module, name = functions[trial.experiment].split(":")
            metrics = getattr(importlib.import_module(module), name)(dict(trial.parameters), trial.seed)
            store.write(trial, _outcome(metrics), function=functions[trial.experiment])
        return store.records(status=None)


@pytest.fixture(scope="module")
def variant_store(tmp_path_factory):
    trials = [t for t in (_shrunk(trial) for trial in campaign_trials("quick")) if t is not None]
    path = tmp_path_factory.mktemp("variants") / "results.sqlite"
    return path, _run(trials, path)


@pytest.fixture(scope="module")
def records(variant_store):
    return variant_store[1]


def _legend(figure) -> list[str]:
    return [text.get_text() for legend in [*figure.legends, *(ax.get_legend() for ax in figure.axes)] if legend
            for text in legend.get_texts()]


def _ticks(figure) -> list[str]:
    return [label.get_text() for ax in figure.axes for label in ax.get_xticklabels()]


def test_records_carry_the_labels(records):
    one_off = {r["metrics"]["label"]: r["metrics"] for r in records if r["experiment"] == "fig11" and r["seed"] == 0}
    assert set(one_off) == set(ONE_OFF)
    assert one_off["crmgc-reference-code"]["method"] == "crmgc" and one_off["crmgc-reference-code"]["preset"] == "reference-code"
    general = {r["metrics"]["label"] for r in records if r["experiment"] == "fig15_16"}
    assert general == set(GENERAL)


def test_figure_11_legend_and_line_styles(records):
    figure = figures.figure_11(records)
    legend = _legend(figure)
    assert {"CR-MGC", "CR-MGC (authors' code settings)", "CEN", "GCO (reference)"} <= set(legend)
    lines = {line.get_label(): line for line in figure.axes[0].get_lines()}
    default, variant, reference = lines["CR-MGC"], lines["CR-MGC (authors' code settings)"], lines["GCO (reference)"]
    assert default.get_linestyle() == "-" and reference.get_linestyle() == "--" and reference.get_marker() == ""
    # told apart from the default by colour and marker, and from the dashed references by its dash pattern
    assert variant.get_color() != default.get_color() and variant.get_marker() not in (default.get_marker(), "")
    assert figures._line("crmgc-reference-code")["linestyle"] not in ("-", "--")


def test_measure_11_per_setting(records):
    text = figures.measure_11(records)
    assert "Against CEN: CR-MGC: lowest at" in text and "; CR-MGC (authors' code settings): lowest at" in text


def test_figure_12_traces_every_setting(records):
    figure = figures.figure_12(records)
    assert {"CR-MGC", "CR-MGC (authors' code settings)", "CEN", "GCO"} <= set(_legend(figure))
    assert "under the other settings (largest displacement, connected at): CR-MGC (authors' code settings)" in figures.measure_12(records)


def test_general_figures_per_setting(records):
    legend = _legend(figures.figure_13_14(records))
    assert {"CR-MGCM", "CR-MGCM (authors' code)", "CR-MGCM$_{glob}$", "CR-MGCM$_{glob}$ (authors' code)"} <= set(legend)
    assert {"CR-MGCM (authors' code)", "CR-MGCM$_{glob}$ (authors' code)"} <= set(_ticks(figures.figure_15_16(records)))
    text = figures.measure_15_16(records)
    assert "J_c(CR-MGCM) / J_c^G(CR-MGCM_glob) = " in text
    assert "(toolkit default), = " in text and text.endswith("(authors' code).")


def test_figure_17_bars_per_setting(records):
    ticks = set(_ticks(figures.figure_17(records)))
    assert {"CR-MGC", "CR-MGC (authors' code settings)", "CR-MGCM (authors' code)", "CR-MGCM$_{glob}$ (authors' code)"} <= ticks
    assert "CR-MGC (authors' code settings) x" in figures.measure_17(records)


def test_figures_9_10_per_setting(records):
    titles = [ax.get_title() for ax in figures.figure_9(records).axes]
    assert "paper settings (gradient update): query set" in titles
    assert "authors' code settings (adam-delta update): query set" in titles
    text = figures.measure_9(records)
    assert text.startswith("paper settings (gradient update): mean query loss over n = 10")
    assert "authors' code settings (adam-delta update): mean query loss" in text
    titles = [ax.get_title() for ax in figures.figure_10(records).axes]
    assert len(titles) == 2 and titles[1] == "authors' code settings (meta: meta-trained in the trial (2 episodes))"
    text = figures.measure_10(records)
    assert text.count("the meta parameters against the random start: first episode ") == 2


def test_tables_per_label(records):
    assert "CR-MGC (authors' code settings)" in tables.js_summary_wide(records).columns
    assert {"crmgcm-published", "crmgcm-glob-published"} <= set(tables.jc_summary(records)["method"])
    assert "crmgc-reference-code" in set(tables.online_times(records)["method"])
    assert {"crmgc", "crmgc-reference-code"} <= set(tables.gap_summary(records)["planner"])


def test_report_names_the_settings(variant_store, tmp_path):
    path, _ = variant_store
    text = build_report(path, tmp_path / "out", profile="quick").html.read_text(encoding="utf-8")
    assert "<h3>Method settings</h3>" in text and "<td>crmgcm-published</td>" in text
    assert "CR-MGC (authors&#39; code settings)" in text
    assert "preset: fair, reference-code" in text  # Fig. 11's provenance names both presets


def test_shipped_meta_effect_is_stated(tmp_path):
    chosen = [t for t in campaign_trials("quick", only=["fig11"])
              if t.parameters["label"] in ("crmgc", "crmgc-meta", "crmgc-paper") and t.parameters["destroyed"] == 190]
    trials = [Trial(t.experiment, {**t.parameters, "options": _tiny(t.parameters["options"])}, seed=t.seed, version=t.version)
              for t in chosen]
    records = _run(trials, tmp_path / "meta.sqlite")
    assert {r["metrics"]["initialisation"] for r in records if r["metrics"]["label"] != "crmgc"} == {"meta"}
    text = figures.measure_11(records)
    assert "Shipped meta initialisation: CR-MGC (meta) against CR-MGC on the same 2 cases: mean J_s " in text
    assert "CR-MGC (paper settings)" in text


def test_every_spec_label_reads_as_its_setting():
    from validation.experiments.specs import METHOD_VARIANTS

    for label, variant in METHOD_VARIANTS.items():
        base, setting = figures.split_label(label)
        assert base == variant.method and (setting or "default") == variant.setting
        assert figures.method_label(label).startswith(figures.METHOD_LABELS[variant.method])
        assert label in figures._COLORS or setting is None  # each variant has its own colour


def test_a_meta_label_that_started_at_random_is_said():
    def run(label, seed, initialisation, steps):
        options = {"meta_store": "shipped"} if label != "crmgc" else {}
        return {"experiment": "fig11", "status": "ok", "seed": seed,
                "parameters": {"method": "crmgc", "label": label, "options": options, "destroyed": 100},
                "metrics": {"method": "crmgc", "label": label, "initialisation": initialisation, "destroyed": 100,
                            "healed": True, "J_s_script": steps, "max_displacement_m": float(steps)}}

    records = [run("crmgc", 0, "random", 50), run("crmgc-meta", 0, "meta", 50), run("crmgc", 1, "random", 80),
               run("crmgc-meta", 1, "random", 60)]
    text = figures.measure_11(records)
    assert "Runs with a meta store that found no meta parameters for their n and started at random: CR-MGC (meta) 1 of 2." in text
    assert "CR-MGC (meta) against CR-MGC on the same 2 cases: mean J_s 55 versus 65 steps (lower by 15%); faster in 1, slower in 0, " \
           "equal in 1 cases" in text
