"""The N = 1,000 benchmark's experiments: trials, records, and the report's tables read from them."""

from __future__ import annotations

import pytest

from reports.morphica_tables import best_over_limit, limit_summary, morphica_comparison, reproduction_notes
from usnet_opt.hashing import positions_sha256
from usnet_opt.sim.instance_sets import instance_set
from validation.experiments.morphica_n1000 import (
    LABELS,
    LimitRecord,
    Record,
    benchmark_options,
    build_trials,
    limit_trial,
    method_trial,
)


def test_paper_profile_runs_every_case_for_every_label_and_every_limit():
    trials = build_trials("paper")
    methods = [t for t in trials if t.experiment == "morphica"]
    limits = [t for t in trials if t.experiment == "limits"]
    assert len(methods) == len(LABELS) * 19 * 50 and len(limits) == 950
    assert {t.parameters["time_limit"] for t in limits} == {60.0}
    sidr = next(t for t in methods if t.parameters["label"] == "sidr")
    assert sidr.parameters["options"]["area"] == [2250.0, 2250.0, 100.0]
    assert len({t.key for t in trials}) == len(trials)


def test_a_method_run_stores_the_benchmark_step_hashes_and_the_published_row():
    record = Record.from_dict(method_trial({"method": "cen", "label": "cen", "options": {}, "destroyed": 900}, 0))
    benchmark = instance_set("morphica-n1000")
    case = benchmark.case(900, 0)
    assert (record.seed_index, record.destroyed_sha256) == (case.seed_index, case.destroyed_sha256)
    assert record.positions_sha256 == positions_sha256(benchmark.remaining(case))
    assert record.healed and record.benchmark_steps == record.steps_to_connect - 1
    assert record.published_method == "CEN" and record.published_rmst_steps == 1696.5
    # No run can beat the physical limit: J_s >= the certified bound, and steps >= J_s / (1 m per step).
    assert record.J_s_m >= record.lower_bound_m - 1e-6
    assert record.steps_to_connect >= record.J_s_m - 1e-6


def test_a_limit_brackets_the_flown_plan_and_the_report_reads_it():
    # 500 destroyed, case 0: the heuristic's plan reaches the a-priori bound and the solve stops
    # there, given the time (a quarter of the limit); with 10 s a loaded machine left it short,
    # and the tree search, the merges and SCIP then ran on 500 UAVs for 100-540 s.
    limit = LimitRecord.from_dict(limit_trial({"destroyed": 500, "time_limit": 600.0}, 0))
    assert limit.lower_bound_m <= limit.plan_J_s_m and limit.flown_within_bracket
    assert limit.earliest_benchmark_step == limit.earliest_step - 1
    method = Record.from_dict(method_trial({"method": "cen", "label": "cen", "options": {}, "destroyed": 500}, 0))
    stored = [{"experiment": "limits", "status": "ok", "metrics": limit.to_dict()},
              {"experiment": "morphica", "status": "ok", "metrics": method.to_dict()}]
    table = morphica_comparison(stored)
    (row,) = table.to_dict(orient="records")
    assert row["limit_cases"] == 1 and row["limit_low"] == limit.earliest_benchmark_step
    assert row["rmst"] == method.benchmark_steps  # one healed run: its own step
    assert row["over_limit_low"] == pytest.approx(method.benchmark_steps / limit.latest_benchmark_step)
    # One case is too few to judge against the published 50-case interval.
    assert row["within_ci"] is None
    summary = limit_summary(stored).to_dict(orient="records")[0]
    assert summary["cases"] == 1 and summary["flown_inside"] == "1/1"
    assert best_over_limit(table)["best_label"].tolist() == ["cen"]
    assert reproduction_notes(table)[0].startswith("CEN (published as CEN): too few cases to compare")
    # Ten cases get a verdict: the published CEN row at D = 500 is RMST 918.0 [828.5, 1016.7].
    ten = [{**stored[1], "metrics": {**method.to_dict(), "case": case}} for case in range(10)]
    (row,) = morphica_comparison(ten).to_dict(orient="records")
    assert row["cases"] == 10 and row["within_ci"] is (828.5 <= method.benchmark_steps <= 1016.7)
    assert reproduction_notes(morphica_comparison(ten))[0].startswith("CEN (published as CEN): the toolkit's RMST lies inside")


def test_benchmark_options_give_the_area_to_the_methods_that_take_one():
    from usnet_opt.methods.registry import get_method

    for method in ("sidr", "morphica", "crmgc", "demd"):
        options = benchmark_options(method, (2250.0, 2250.0, 100.0))
        assert options == {"area": [2250.0, 2250.0, 100.0]}
        get_method(method, **options)  # the method accepts it
    # CEN and HERO take the benchmark's own rules instead (no area).
    for method, options in (("cen", {"variant": "morphica"}), ("hero", {"centering": "morphica"})):
        assert benchmark_options(method, (2250.0, 2250.0, 100.0)) == options
        described = get_method(method, **options).describe()
        assert all(described[key] == value for key, value in options.items())
    assert benchmark_options("gco", (2250.0, 2250.0, 100.0)) == {}
