"""Every figure of the report, drawn from the fixture store, with readable text (issue 32,
point 7): no tick labels, axis labels or annotations drawn over each other, no text on the
plot crossed by a curve, no legend inside a panel covering its points. Then the cases a reader
of the quick report met, rebuilt from the stored records: Fig. 11 with runs that did not heal,
the performance profiles over four decades, the scale figure at the quick profile's sizes and
the MDSG figure with one destroyed count."""

from __future__ import annotations

from dataclasses import replace

import pandas as pd
import pytest

from reports import benchmark_figures, figures, mdsg_figures, mdsg_tables, morphica_figures, morphica_tables, scale_figures
from reports.html import SECTION_TITLES, collect_report
from validation.experiments import experiment_spec

from tests.reports.conftest import PROFILE, stored
from tests.reports.layout import overlapping_texts, points_under_legends, texts_outside, texts_over_lines

SPECS = {spec.key: spec for spec in (*figures.FIGURES, *benchmark_figures.BENCHMARK_FIGURES, scale_figures.SCALE_FIGURE)}


def _typed(records: list[dict], experiment: str) -> list:
    kind = experiment_spec(experiment).record
    return [kind.from_dict(r["metrics"]) for r in records if r["experiment"] == experiment and r["status"] == "ok"]


def _readable(figure) -> None:
    assert overlapping_texts(figure) == []
    assert texts_over_lines(figure) == []
    assert points_under_legends(figure) == []
    assert texts_outside(figure) == []


@pytest.mark.parametrize("key", list(SPECS))
def test_every_figure_reads(ok_records, key):
    figure = SPECS[key].draw(ok_records)
    assert figure is not None, key  # the fixture store has records of every figure
    _readable(figure)


def test_the_comparison_figures_read(ok_records):
    mdsg = mdsg_tables.mdsg_comparison(ok_records)
    morphica = morphica_tables.morphica_comparison(ok_records)
    assert not mdsg.empty and not morphica.empty
    _readable(mdsg_figures.mdsg_figure(mdsg))
    _readable(morphica_figures.morphica_figure(morphica, morphica_tables.limit_summary(ok_records)))


def _one_off(base, label: str, destroyed: int, steps: int | None, seed: int) -> dict:
    healed = steps is not None
    record = replace(base, label=label, method=label, destroyed=destroyed, horizon=450, healed=healed,
                     steps_to_connect=steps, J_s_script=max(steps - 1, 0) if healed else 450,
                     J_s_m=float(steps) if healed else None)
    return stored("fig11", record, seed=seed)


def test_fig11_marks_runs_not_healed_without_text_on_the_curves(ok_records):
    """HERO never heals at 10 destroyed (its mean sits on T); CEN heals one run of two, and
    CSDS's point sits just above CEN's: a "1/2" beside CEN's point, or "T = 450" under the
    horizon line, would be crossed by a curve."""
    base = next(r for r in _typed(ok_records, "fig11") if r.healed)
    steps = {"hero": {10: (None, None), 100: (200, 220)}, "cen": {10: (60, None), 100: (120, 140)},
             "csds": {10: (270, 300), 100: (150, 160)}}
    records = [_one_off(base, label, k, s, seed) for label, by_k in steps.items() for k, runs in by_k.items()
               for seed, s in enumerate(runs)]
    figure = figures.figure_11(records)
    _readable(figure)
    labels = figure.legends[0].get_texts()
    assert any(text.get_text().startswith("T = 450") for text in labels)  # the horizon is named in the legend


def test_profiles_label_four_decades_without_collisions(ok_records):
    """Planning times a factor 10^4 apart give a time profile whose tau axis spans four decades."""
    planners = sorted({r.label for r in _typed(ok_records, "fig11") if r.plan_time_s is not None})
    assert len(planners) >= 3
    spread = {label: 1e-4 * 10 ** (4 * i / (len(planners) - 1)) for i, label in enumerate(planners)}
    records = [stored("fig11", replace(r, plan_time_s=spread[r.label]) if r.label in spread else r, seed=row["seed"])
               for row, r in ((row, _typed([row], "fig11")[0]) for row in ok_records if row["experiment"] == "fig11")]
    figure = benchmark_figures.figure_profiles_one_off(records)
    time_axis = figure.axes[2]
    assert time_axis.get_xlim()[1] > 1e4
    _readable(figure)


def test_scale_figure_at_the_quick_sizes(ok_records):
    """The quick profile's sizes, 200 to 2,000 UAVs: one decade, where the log axis' own minor
    labels (2x10^2, 3x10^2, 4x10^2, ...) collide."""
    scale = _typed(ok_records, "scale")
    smallest = min(r.n_uavs for r in scale)
    records = [stored("scale", replace(r, n_uavs=n, plan_s=r.plan_s * factor), seed=index)
               for index, r in enumerate(r for r in scale if r.n_uavs == smallest)
               for n, factor in ((200, 1), (1000, 5), (2000, 10))]
    figure = scale_figures.figure_scale(records)
    _readable(figure)
    assert [tick.get_text() for tick in figure.axes[0].get_xticklabels()] == ["200", "1,000", "2,000"]
    assert scale_figures.scale_sizes(records) == "200 to 2,000 UAVs"


def test_scale_table_says_in_words_why_the_heuristic_stopped(ok_records):
    # "time_limit" showed the solver's status string
    records = [stored("scale", replace(r, heuristic_stopped_by="time_limit"), seed=index)
               for index, r in enumerate(_typed(ok_records, "scale"))]
    table = scale_figures.scale_table(records)
    assert set(table["heuristic stopped by"]) == {"time limit"}
    assert "(time limit)" in scale_figures.measure_scale(records)


def test_scale_section_names_the_sizes_it_holds(fixture_store, ok_records):
    # The section's title promised 200 to 10,000 UAVs over data that stopped at 2,000.
    assert "10,000" not in SECTION_TITLES["scale"] and "10,000" not in scale_figures.SCALE_FIGURE.title
    context = collect_report(fixture_store, profile=PROFILE, only=["scale"])
    sizes = sorted({r.n_uavs for r in _typed(ok_records, "scale")})
    assert context["scale"]["sizes"] == f"{sizes[0]:,} to {sizes[-1]:,} UAVs"


def _mdsg_table(counts: tuple[int, ...]) -> pd.DataFrame:
    rows = [{"log_method": method, "label": label, "destroyed": k, "toolkit_capped_mean": 430.0 + i,
             "logs_capped_mean": 440.0, "logs_mean_all": 450.0, "difference": -10.0 + i}
            for method, label in (("CEN", "cen"), ("MDSG-APF", "mdsg-apf"))
            for i, k in enumerate(counts)]
    return pd.DataFrame(rows)


def test_mdsg_figure_with_one_destroyed_count():
    """One count per panel, high on the axis: a legend inside the panel covered its point."""
    figure = mdsg_figures.mdsg_figure(_mdsg_table((100,)))
    _readable(figure)
    assert all(ax.get_legend() is None for ax in figure.axes) and len(figure.legends) == 1
    notes = mdsg_tables.comparison_note(_mdsg_table((100,)))
    assert notes and all("at 100 destroyed" in note and "destroyed counts" not in note for note in notes)
    assert all("over 2 destroyed counts" in note for note in mdsg_tables.comparison_note(_mdsg_table((50, 100))))
