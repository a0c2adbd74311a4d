"""The per-instance tables next to index.html (issue 19): one CSV and one Parquet file per
experiment, read back equal, holding what the typed records of the fixture store hold."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from reports.instances import ITEM_FIELDS, instance_frame, write_instance_tables
from reports.manifest import write_report_data
from tests.reports.conftest import PROFILE, stored
from validation.experiments import record_type


@pytest.fixture(scope="module")
def data(fixture_store, tmp_path_factory):
    out = tmp_path_factory.mktemp("data")
    return out, write_report_data(fixture_store, out, profile=PROFILE)


def _normalised(frame: pd.DataFrame) -> pd.DataFrame:
    # CSV reads a missing value as NaN where Parquet keeps None: the same cell either way.
    frame = frame.astype(object)
    return frame.where(frame.notna(), None)


def test_every_experiment_with_ok_trials_has_both_files_and_they_read_back_equal(data, ok_records):
    out, summary = data
    experiments = {r["experiment"] for r in ok_records}
    assert {t["experiment"] for t in summary["tables"]} == experiments
    for table in summary["tables"]:
        assert table["error"] is None
        csv = pd.read_csv(out / table["csv"])
        parquet = pd.read_parquet(out / table["parquet"])
        assert len(csv) == len(parquet) == table["rows"] > 0
        pd.testing.assert_frame_equal(_normalised(csv), _normalised(parquet), check_dtype=False)


def test_one_row_per_trial_with_the_records_values(data, ok_records):
    out, _ = data
    fig11 = pd.read_parquet(out / "instances" / "fig11.parquet")
    stored_fig11 = {r["key"]: r for r in ok_records if r["experiment"] == "fig11"}
    assert sorted(fig11["key"]) == sorted(stored_fig11)
    for row in fig11.itertuples():
        record = stored_fig11[row.key]
        assert row.seed == record["seed"] and row.label == record["metrics"]["label"]
        assert row.J_s_script == record["metrics"]["J_s_script"]
        assert json.loads(row.parameters) == record["parameters"]


def test_gap_study_has_one_row_per_planner_and_instance(data, ok_records):
    out, _ = data
    gaps = pd.read_csv(out / "instances" / "gaps.csv")
    records = [r for r in ok_records if r["experiment"] == "gaps"]
    expected = sorted((r["key"], row["planner"]) for r in records for row in r["metrics"]["rows"])
    assert sorted(zip(gaps["key"], gaps["planner"])) == expected
    assert {"destroyed", "n_remaining", "J_s_m", "lower_bound_m", "gap_to_best"} <= set(gaps.columns)
    assert "rows" not in gaps.columns  # exploded, not a JSON column


def test_fig12_has_one_row_per_method_without_the_positions(data, ok_records):
    out, _ = data
    fig12 = pd.read_parquet(out / "instances" / "fig12.parquet")
    (record,) = [r for r in ok_records if r["experiment"] == "fig12"]
    assert sorted(fig12["label"]) == sorted(record["metrics"]["traces"])
    assert not {"remaining", "gco_positions", "traces"} & set(fig12.columns)


def test_lists_are_json_text(data, ok_records):
    out, _ = data
    fig6 = pd.read_csv(out / "instances" / "fig6.csv")
    first = next(r for r in ok_records if r["experiment"] == "fig6" and r["key"] == fig6["key"][0])
    assert json.loads(fig6["clusters"][0]) == first["metrics"]["clusters"]


def test_a_record_of_another_schema_gives_an_error_and_no_file(tmp_path, ok_records):
    good = next(r for r in ok_records if r["experiment"] == "fig6")
    bad = {**stored("fig11", record_type("fig6").from_dict(good["metrics"])), "key": "k"}
    written = write_instance_tables([good, bad], tmp_path)
    assert "fig11" in written and "missing" in written["fig11"]["error"]
    assert not (tmp_path / "instances" / "fig11.csv").exists()
    assert written["fig6"]["rows"] == 1 and written["fig6"]["csv"].is_file()


def test_items_of_every_item_experiment_are_records_fields():
    for experiment, (field, _) in ITEM_FIELDS.items():
        assert field in record_type(experiment).__dataclass_fields__
    assert instance_frame([], "gaps").empty
