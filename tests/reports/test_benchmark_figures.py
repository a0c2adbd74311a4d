"""The solver-benchmark view (issue 19, points 1-2) on the real trials of the fixture store: the
performance profiles, the summary statistics and the MISOCP's gap over time."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from matplotlib.figure import Figure

from reports import benchmark_figures as bf
from reports import benchmark_tables as bt
from reports.records import read_rows
from solvers.result import OPTIMALITY_GAP

from tests.reports.conftest import MISOCP_TIME_LIMIT, stored


def _gap_records(ok_records):
    return [row.record for row in read_rows(ok_records, "gaps")]


def _solved_share(ok_records, experiment: str, method: str) -> float:
    """The share of instances on which ``method`` connected, read straight from the records."""
    if experiment == "gaps":
        records = _gap_records(ok_records)
        return sum(any(r.planner == method and r.connected for r in record.rows) for record in records) / len(records)
    rows = read_rows(ok_records, "fig11")
    instances = {(row.record.destroyed, row.seed) for row in rows}
    healed = {(row.record.destroyed, row.seed) for row in rows if row.record.label == method and row.record.healed}
    return len(healed) / len(instances)


@pytest.mark.parametrize("experiment", ["gaps", "fig11"])
@pytest.mark.parametrize("kind", list(bf.PROFILE_KINDS))
def test_profiles_are_monotone_shares_that_reach_the_connected_share(ok_records, experiment, kind):
    instances = bf.benchmark_instances(ok_records, experiment)
    assert instances, f"the fixture store has no {experiment} records"
    ratios = bf.profile_ratios(instances, kind)
    taus, rho = bf.profile_curves(ratios)
    assert taus[0] == 1.0 and taus[-1] == bf.tau_limit(ratios) >= 2.0 and np.all(np.diff(taus) > 0)
    for method, curve in rho.items():
        assert np.all((curve >= 0) & (curve <= 1)) and np.all(np.diff(curve) >= 0), method
        if kind != "time":
            assert curve[-1] == pytest.approx(_solved_share(ok_records, experiment, method)), method
    if kind == "time" and experiment == "fig11":
        # A controller keeps no plan: the time profile has the planners only.
        assert "cen" not in rho and "mst-socp" in rho


def test_bound_profile_uses_the_stored_ratios(ok_records):
    ratios = bf.profile_ratios(bf.benchmark_instances(ok_records, "gaps"), "bound")
    (record,) = _gap_records(ok_records)  # the fixture runs one gap-study instance
    for row in record.rows:
        expected = row.ratio_to_bound if row.connected else math.inf
        expected = 1.0 if expected <= 1.0 + OPTIMALITY_GAP else expected
        assert ratios[row.planner][0] == pytest.approx(expected), row.planner
    # The MISOCP proves its plan optimal (it ends when its gap closes): it is at tau = 1.
    assert ratios["misocp"][0] == 1.0


def test_a_failure_is_within_no_tau(ok_records):
    """A one-off run that did not heal makes its method's curve end lower by 1 / instances."""
    rows = read_rows(ok_records, "fig11")
    first = next(row for row in rows if row.record.label == "mst-socp" and row.record.healed)
    broken = replace(first.record, healed=False, steps_to_connect=None, J_s_m=None)
    records = [stored("fig11", row.record if row is not first else broken, seed=row.seed) for row in rows]
    before = bf.profile_curves(bf.profile_ratios(bf.benchmark_instances(ok_records, "fig11"), "best"))[1]["mst-socp"][-1]
    after = bf.profile_curves(bf.profile_ratios(bf.benchmark_instances(records, "fig11"), "best"))[1]["mst-socp"][-1]
    instances = len({(row.record.destroyed, row.seed) for row in rows})
    assert after == pytest.approx(before - 1.0 / instances)


def test_summary_statistics_agree_with_direct_computation(ok_records):
    frame = bt.benchmark_summary(ok_records, "gaps").set_index("method")
    (record,) = _gap_records(ok_records)
    n = 1
    z = 1.959963984540054
    for row in record.rows:
        summary = frame.loc[row.planner]
        time = row.time_limit_s if row.status == "time_limit" else row.wall_time_s
        assert summary["sgm_time_s"] == pytest.approx(math.exp(math.log(time + bt.SGM_SHIFT_S)) - bt.SGM_SHIFT_S)
        gap = row.ratio_to_bound - 1.0 if row.connected else math.inf
        for column, level in (("optimal", OPTIMALITY_GAP), ("within_1pct", 0.01), ("within_5pct", 0.05)):
            k = int(abs(gap) <= level)
            assert summary[column] == k, (row.planner, column)
            # The Wilson score interval, written out.
            p = k / n
            centre, half = (p + z * z / (2 * n)) / (1 + z * z / n), z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
            assert summary[f"{column}_low"] == pytest.approx(max(0.0, centre - half) if k else 0.0, abs=1e-9)
            assert summary[f"{column}_high"] == pytest.approx(min(1.0, centre + half) if k < n else 1.0, abs=1e-9)
    assert frame.loc["misocp", "optimal"] == 1 and frame.loc["misocp", "timeouts"] == 0
    text = bt.benchmark_summary_text(frame.reset_index())
    assert f"shifted geometric mean of time [s] (shift {bt.SGM_SHIFT_S:g} s)" in text.columns
    assert text.set_index("method").loc["MISOCP", "proven optimal (Wilson 95%)"] == "1/1 [21, 100%]"


def test_timeouts_are_scored_at_the_limit(ok_records):
    (row,) = read_rows(ok_records, "gaps")
    rows = tuple(replace(r, status="time_limit", wall_time_s=7.5) if r.planner == "misocp" else r for r in row.record.rows)
    records = [stored("gaps", replace(row.record, rows=rows), seed=row.seed)]
    frame = bt.benchmark_summary(records, "gaps").set_index("method")
    limit = next(r.time_limit_s for r in rows if r.planner == "misocp")
    assert limit == MISOCP_TIME_LIMIT and frame.loc["misocp", "timeouts"] == 1
    assert frame.loc["misocp", "sgm_time_s"] == pytest.approx(limit)
    times = bf.profile_ratios(bf.benchmark_instances(records, "gaps"), "time")
    fastest = min(r.wall_time_s for r in rows if r.planner != "misocp")
    assert times["misocp"][0] == pytest.approx(limit / fastest)


def test_one_off_records_carry_a_bound_below_every_healed_js(ok_records):
    for row in read_rows(ok_records, "fig11"):
        assert row.record.lower_bound_m > 0 and row.record.lower_bound_name
        if row.record.healed:
            assert row.record.J_s_m >= row.record.lower_bound_m * (1 - 1e-9)


def test_misocp_trace_and_its_integrals(ok_records):
    (record,) = _gap_records(ok_records)
    misocp = next(r for r in record.rows if r.planner == "misocp")
    assert misocp.trace and all(r.trace is None for r in record.rows if r.planner != "misocp")
    trace = np.asarray(misocp.trace)
    assert np.all(np.diff(trace[:, 0]) >= 0) and np.all(np.diff(trace[:, 1]) <= 0) and np.all(np.diff(trace[:, 2]) >= 0)
    assert trace[-1, 1] == pytest.approx(misocp.J_s_m) and trace[-1, 2] == pytest.approx(misocp.solver_lower_bound_m)
    (curve,) = bf.anytime_curves(ok_records)
    assert curve.horizon_s == MISOCP_TIME_LIMIT and curve.best_known_m == pytest.approx(misocp.best_known_m)
    # The integrals by brute force: the step functions sampled on a fine grid over [0, T].
    grid = np.linspace(0.0, curve.horizon_s, 200001)[:-1] + curve.horizon_s / 400000
    index = np.searchsorted(trace[:, 0], grid, side="right") - 1
    upper, lower = trace[np.maximum(index, 0), 1], trace[np.maximum(index, 0), 2]
    gap = np.where(index >= 0, (upper - lower) / upper, 1.0)
    primal = np.where(index >= 0, (upper - curve.best_known_m) / upper, 1.0)
    # The grid misplaces each event by at most one cell, each costing at most the cell's width
    # (the step functions lie in [0, 1]): a trace of many events needs that much slack.
    slack = (len(trace) + 1) * curve.horizon_s / 200000
    assert curve.gap_integral == pytest.approx(gap.mean() * curve.horizon_s, abs=slack)
    assert curve.primal_integral == pytest.approx(primal.mean() * curve.horizon_s, abs=slack)
    assert 0.0 < curve.primal_integral <= curve.gap_integral <= curve.horizon_s
    table = bt.anytime_table(ok_records)
    assert table["primal_integral_s"].tolist() == [curve.primal_integral] and table["closed_s"].iloc[0] <= curve.horizon_s


def test_figures_draw_and_measure(ok_records):
    for spec in bf.BENCHMARK_FIGURES:
        assert isinstance(spec.draw(ok_records), Figure), spec.key
        assert spec.draw([]) is None
        assert "tau" in spec.caption or "integral" in spec.caption
    assert "MISOCP 100% / 100%" in bf.measure_profiles_gaps(ok_records)
    assert "gap closed at" in bf.measure_anytime(ok_records)


def test_the_section_is_in_the_report(built_report):
    html = built_report.html.read_text(encoding="utf-8")
    assert '<section id="benchmark">' in html and 'href="#benchmark"' in html
    section = html[html.index('<section id="benchmark">'):]
    section = section[: section.index("</section>")]
    assert "Solver-benchmark view" in section and "The figure could not be drawn" not in section
    assert section.count('<img src="data:image/png;base64,') == len(bf.BENCHMARK_FIGURES)
    for heading in ("Gap study: summary statistics per planner", "One-off sweep: summary statistics per method",
                    "The MISOCP over time, per gap-study instance", "shift 1 s", "proven optimal (Wilson 95%)"):
        assert heading in section, heading
    assert "The table could not be built" not in section


def test_one_off_profiles_compare_methods_on_the_instances_every_method_ran(ok_records):
    """The paper profile runs the field's learned methods on fewer seeds: an instance a method did
    not run is left out for every method, not scored as that method's failure."""
    rows = read_rows(ok_records, "fig11")
    full = bf.benchmark_instances(ok_records, "fig11")
    dropped = next(row for row in rows if row.record.label == "cen")
    fewer = [stored("fig11", row.record, seed=row.seed) for row in rows if row is not dropped]
    instances = bf.benchmark_instances(fewer, "fig11")
    assert set(instances) == set(full) - {(int(dropped.record.destroyed), dropped.seed)}
    labels = {row.record.label for row in rows}
    assert all(set(entries) == labels for entries in instances.values())
    # cen's curve still ends at its share of the common instances (all of them healed or not, none missing).
    ratios = bf.profile_ratios(instances, "best")
    assert len(ratios["cen"]) == len(instances) and len(ratios["mst-socp"]) == len(instances)
