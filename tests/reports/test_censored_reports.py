"""Figs. 11 and 13-16 and their tables with censored statistics (issue 19, point 3), checked
against statistics computed directly from the fixture's records."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest
from matplotlib.container import ErrorbarContainer

from reports import figures, statistics, tables
from reports.html import collect_report
from reports.records import read_rows
from tests.reports.conftest import PROFILE


def _fig11_groups(records) -> dict[tuple[str, int], list]:
    groups: dict[tuple[str, int], list] = defaultdict(list)
    for row in read_rows(records, "fig11"):
        groups[(row.record.label, row.record.destroyed)].append(row.record)
    return groups


def _direct(group) -> statistics.CensoredSummary:
    # Straight from the records: steps to connect of healed runs (the report's one convention),
    # the rest censored at their horizon.
    times = [r.steps_to_connect if r.healed else None for r in group]
    return statistics.censored_summary(times, [r.healed for r in group], min(r.horizon for r in group), seed=0)


def test_js_summary_columns_agree_with_the_records(ok_records):
    frame = tables.js_summary(ok_records).set_index(["method", "destroyed"])
    groups = _fig11_groups(ok_records)
    assert set(frame.index) == set(groups)
    assert frame["failures"].sum() > 0  # the fixture has runs that did not heal: censoring matters
    for key, group in groups.items():
        row, direct = frame.loc[key], _direct(group)
        assert row["failures"] == sum(not r.healed for r in group) == direct.failures
        assert (row["failure_low"], row["failure_high"]) == pytest.approx(statistics.wilson_interval(direct.failures, len(group)))
        assert row["restricted_mean_J_s_steps"] == pytest.approx(direct.restricted_mean)
        assert (row["restricted_mean_low"], row["restricted_mean_high"]) == pytest.approx(direct.restricted_mean_interval, nan_ok=True)
        # pandas stores "> T" (None) as NaN.
        assert row["median_J_s_steps"] == direct.median or (direct.median is None and np.isnan(row["median_J_s_steps"]))
        # The paper's capped mean: not healed counted as T; equal to the restricted mean at a fixed T.
        capped = np.mean([r.steps_to_connect if r.healed else r.horizon for r in group])
        assert row["mean_J_s_steps"] == pytest.approx(capped) == pytest.approx(direct.capped_mean)
        assert row["restricted_mean_J_s_steps"] <= row["horizon"]


def test_js_censored_table_cells(ok_records):
    table = tables.js_censored_table(ok_records)
    columns = ["destroyed", "method", "T", "not healed k/n [Wilson 95%]", "restricted mean up to T [bootstrap 95%]",
               "median [IQR] (Kaplan-Meier)", "capped mean (not healed = T, the paper's convention)"]
    assert list(table.columns) == columns
    groups = _fig11_groups(ok_records)
    assert len(table) == len(groups)
    by_label = {(figures.method_label(label), k): group for (label, k), group in groups.items()}
    for row in table.to_dict(orient="records"):
        direct = _direct(by_label[(row["method"], row["destroyed"])])
        assert row[columns[3]] == direct.failures_text()
        assert row[columns[4]] == direct.restricted_mean_text()
        assert row[columns[5]] == direct.median_text()
        assert float(row[columns[6]]) == pytest.approx(direct.capped_mean, abs=0.05)
    # A method none of whose runs healed has no median: "> T", not T.
    never = [key for key, group in by_label.items() if not any(r.healed for r in group)]
    assert never
    for method, destroyed in never:
        cell = table[(table["method"] == method) & (table["destroyed"] == destroyed)].iloc[0][columns[5]]
        assert cell.startswith("> ")



def test_the_ledger_and_fig11_count_steps_alike(ok_records):
    """One step convention (issue 32): the Fig. 11 claim's mean steps of a method's runs equal the
    report's J_s table on the same runs (the summary said HERO 18 where the table said 16.5)."""
    from validation.claims.comparisons import _mean_js

    runs = [r["metrics"] for r in ok_records if r["experiment"] == "fig11" and r["metrics"]["label"] == r["metrics"]["method"]]
    claimed = _mean_js(runs)
    frame = tables.js_summary(ok_records).set_index(["method", "destroyed"])
    compared = [(method, k) for method, by_k in claimed.items() for k in by_k]
    assert len(compared) >= 5
    for method, k in compared:
        assert frame.loc[(method, k), "mean_J_s_steps"] == pytest.approx(claimed[method][k]), (method, k)

def test_figure_11_draws_restricted_means_with_intervals(ok_records):
    figure = figures.figure_11(ok_records)
    ax_steps = figure.axes[0]
    assert not ax_steps.collections or all(type(c).__name__ != "FillBetweenPolyCollection" for c in ax_steps.collections)
    bars = [c for c in ax_steps.containers if isinstance(c, ErrorbarContainer)]
    groups = _fig11_groups(ok_records)
    methods = {label for label, _ in groups}
    assert len(bars) == len(methods)
    lines = {line.get_label(): line for line in ax_steps.get_lines() if not line.get_label().startswith("_")}
    for (label, destroyed), group in groups.items():
        shown = lines[figures._plot_label(label) + (" (reference)" if label in figures.REFERENCE_METHODS else "")]
        assert shown.get_ydata()[0] == pytest.approx(_direct(group).restricted_mean)
    # Every group with runs not healed is marked by a hollow marker on its point; none other is.
    # No text sits on the plot (its k/n is in the censored table), so none covers a curve.
    hollow = sorted(round(float(y), 6) for line in ax_steps.get_lines() if line.get_markerfacecolor() == "white"
                    and line.get_label() == "_nolegend_" for y in line.get_ydata())
    expected = sorted(round(d.restricted_mean, 6) for d in map(_direct, groups.values()) if d.failures)
    assert hollow == expected and expected
    assert not ax_steps.texts
    assert "restricted mean" in ax_steps.get_ylabel()


def test_fig11_caption_and_measure_state_the_convention(ok_records):
    (spec,) = [s for s in figures.FIGURES if s.key == "fig11"]
    assert "censored at T" in spec.caption and "bootstrap 95% interval" in spec.caption
    assert "the paper's convention" in spec.caption and "min-max" not in spec.caption
    text = figures.measure_11(ok_records)
    assert "Restricted mean J_s up to T [steps] with its bootstrap 95% interval" in text
    crmgc = _direct(_fig11_groups(ok_records)[("crmgc", 190)])
    assert f"CR-MGC {figures._fmt(crmgc.restricted_mean)} [" in text
    assert f"({crmgc.failures}/{crmgc.n} not healed)" in text


def test_figures_13_14_legends_below_the_axes(ok_records):
    figure = figures.figure_13_14(ok_records)
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    for ax in figure.axes[:2]:
        legend = ax.get_legend()
        assert legend is not None
        # Entirely below the plotting area: it covers no curve.
        assert legend.get_window_extent(renderer).y1 <= ax.get_window_extent(renderer).y0


def _episodes_by_hand(record) -> list[tuple[int, bool]]:
    """Times to reconnect, written out independently of reports.figures."""
    clusters = list(record.clusters)
    steps = sorted(step for step, _ in record.events)
    out = []
    for i, s in enumerate(steps):
        if s >= len(clusters) or clusters[s] is None or clusters[s] <= 1:
            continue
        end = steps[i + 1] - 1 if i + 1 < len(steps) else len(clusters) - 1
        if end <= s:
            continue
        t = next((t for t in range(s + 1, end + 1) if clusters[t] == 1), None)
        out.append((t - s, True) if t is not None else (end - s, False))
    return out


def test_jc_summary_time_to_reconnect_agrees_with_the_records(ok_records):
    frame = tables.jc_summary(ok_records).set_index(["information", "method"])
    groups: dict[tuple[str, str], list] = defaultdict(list)
    for row in read_rows(ok_records, "fig15_16"):
        groups[(row.record.information, row.record.label)].append(row.record)
    seen_censored = False
    for key, group in groups.items():
        episodes = [e for record in group for e in _episodes_by_hand(record)]
        row = frame.loc[key]
        assert row["disconnections"] == len(episodes)
        if not episodes:
            assert row["not reconnected k/n [Wilson 95%]"] == "\u2013"
            continue
        times, healed = zip(*episodes)
        longest = _longest_window(group)
        direct = statistics.censored_summary(times, healed, longest, seed=0)
        seen_censored |= not all(healed)
        assert row["not reconnected k/n [Wilson 95%]"] == direct.failures_text()
        assert row["restricted mean time to reconnect [bootstrap 95%]"] == direct.restricted_mean_text()
        assert row["median time to reconnect [IQR]"] == direct.median_text()
        assert direct.restricted_mean <= longest
    assert seen_censored


def _windows(record) -> list[int]:
    clusters = list(record.clusters)
    steps = sorted(step for step, _ in record.events)
    return [(steps[i + 1] - 1 if i + 1 < len(steps) else len(clusters) - 1) - s
            for i, s in enumerate(steps) if s < len(clusters) and clusters[s] is not None and clusters[s] > 1]


def _longest_window(group) -> int:
    return max(w for record in group for w in _windows(record) if w >= 1)


def test_measure_15_16_reports_censored_reconnection(ok_records):
    text = figures.measure_15_16(ok_records)
    assert "restricted mean time to reconnect after a disconnecting destruction" in text
    assert "not reconnected)" in text


def test_report_prints_the_censored_table(fixture_store):
    context = collect_report(fixture_store, profile=PROFILE, only=["fig11"])
    table = context["tables"]["js_censored"]
    assert table is not None and any("the paper's convention" in column for column in table["columns"])
