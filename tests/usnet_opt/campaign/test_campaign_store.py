"""Tests of usnet_opt.campaign.store: schema, upsert rules, reading, pandas/Parquet export."""

from __future__ import annotations

import json
import math
import socket
import sqlite3
import subprocess
from datetime import datetime
from importlib import metadata
from pathlib import Path

import pandas as pd
import pytest

import usnet_opt
from usnet_opt.campaign.executors import execute_trial
from usnet_opt.campaign.store import SCHEMA_VERSION, ResultStore
from usnet_opt.campaign.trial import Trial
from usnet_opt.errors import DataFileError, InvalidParameterError

SQUARE = "usnet_opt.campaign.examples:square"
FAIL = "usnet_opt.campaign.examples:fail_when"


def ok_outcome(trial: Trial, metrics: dict) -> dict:
    return {"key": trial.key, "status": "ok", "metrics_json": json.dumps(metrics), "wall_time_s": 0.5,
            "hostname": "h", "started_at": "s", "finished_at": "f", "package_version": "p", "git_commit": None}


def failed_outcome(trial: Trial, error: str = "ValueError: boom") -> dict:
    return {"key": trial.key, "status": "failed", "error": error, "traceback": "Traceback ...", "wall_time_s": 0.1}


@pytest.fixture
def store(tmp_path):
    with ResultStore(tmp_path / "results.sqlite") as opened:
        yield opened


def test_new_store_has_schema_version_and_wal(tmp_path):
    path = tmp_path / "sub" / "results.sqlite"
    ResultStore(path).close()
    connection = sqlite3.connect(path)
    assert connection.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert connection.execute("SELECT version FROM schema_version").fetchall() == [(SCHEMA_VERSION,)]
    connection.close()
    with ResultStore(path) as reopened:  # reopening an existing store works and keeps it
        assert len(reopened) == 0


def test_unknown_schema_version_is_refused(tmp_path):
    path = tmp_path / "results.sqlite"
    ResultStore(path).close()
    connection = sqlite3.connect(path)
    connection.execute("UPDATE schema_version SET version = 99")
    connection.commit()
    connection.close()
    with pytest.raises(DataFileError, match=f"schema version 99.*reads schema version {SCHEMA_VERSION}"):
        ResultStore(path)


def test_schema_1_store_is_refused_with_the_reason(tmp_path):
    path = tmp_path / "old.sqlite"
    connection = sqlite3.connect(path)
    connection.execute("CREATE TABLE schema_version (version INTEGER NOT NULL)")
    connection.execute("INSERT INTO schema_version VALUES (1)")
    connection.commit()
    connection.close()
    with pytest.raises(DataFileError, match="schema version 1, where the profile was part of every trial's key.*Start a new store"):
        ResultStore(path)


def test_foreign_files_are_refused(tmp_path):
    other = tmp_path / "other.sqlite"
    connection = sqlite3.connect(other)
    connection.execute("CREATE TABLE things (x)")
    connection.commit()
    connection.close()
    with pytest.raises(DataFileError, match="not a usnet-opt result store"):
        ResultStore(other)
    garbage = tmp_path / "garbage.sqlite"
    garbage.write_bytes(b"this is not a database at all" * 100)
    with pytest.raises(DataFileError, match="not a usnet-opt result store"):
        ResultStore(garbage)
    with pytest.raises(DataFileError, match="is a folder"):
        ResultStore(tmp_path)
    assert isinstance(DataFileError("x"), OSError)


def test_ok_record_is_never_overwritten(store):
    trial = Trial("e", {"x": 1}, seed=0)
    assert store.write(trial, ok_outcome(trial, {"v": 1}), function=SQUARE)
    assert not store.write(trial, ok_outcome(trial, {"v": 2}), function=SQUARE)
    assert not store.write(trial, failed_outcome(trial), function=SQUARE)
    record = store.get(trial.key)
    assert record["metrics"] == {"v": 1} and record["status"] == "ok" and record["attempts"] == 1
    assert len(store) == 1


def test_failed_record_is_replaced_by_a_retry(store):
    trial = Trial("e", {"x": 1}, seed=0)
    store.write(trial, failed_outcome(trial), function=FAIL)
    record = store.get(trial.key)
    assert (record["status"], record["error"], record["metrics"]) == ("failed", "ValueError: boom", None)
    store.write(trial, failed_outcome(trial, "ValueError: again"), function=FAIL)
    assert store.get(trial.key)["attempts"] == 2
    assert store.get(trial.key)["error"] == "ValueError: again"
    store.write(trial, ok_outcome(trial, {"v": 3}), function=SQUARE)
    record = store.get(trial.key)
    assert (record["status"], record["metrics"], record["error"], record["traceback"]) == ("ok", {"v": 3}, None, None)
    assert record["attempts"] == 3 and record["function"] == SQUARE
    assert len(store) == 1


def test_unique_key_constraint_in_the_database(store):
    trial = Trial("e", {"x": 1}, seed=0)
    store.write(trial, ok_outcome(trial, {"v": 1}))
    with pytest.raises(sqlite3.IntegrityError):
        store.connection.execute(
            "INSERT INTO trials (key, experiment, parameters, seed, status) VALUES (?, 'e', '{}', 0, 'ok')",
            (trial.key,),
        )
    with pytest.raises(sqlite3.IntegrityError):  # statuses are constrained too
        store.connection.execute(
            "INSERT INTO trials (key, experiment, parameters, seed, status) VALUES ('k', 'e', '{}', 0, 'done')"
        )


def test_write_validates_outcome(store):
    trial = Trial("e", {}, seed=0)
    with pytest.raises(InvalidParameterError, match="'status' parameter of ResultStore.write"):
        store.write(trial, {"status": "done"})
    with pytest.raises(InvalidParameterError, match="'metrics_json'"):
        store.write(trial, {"status": "ok", "metrics_json": {"a": 1}})
    assert len(store) == 0


def _head_commit() -> str | None:
    """The checkout's commit as git itself gives it (None outside a git checkout)."""
    try:
        completed = subprocess.run(["git", "-C", str(Path(usnet_opt.__file__).parent), "rev-parse", "HEAD"],
                                   capture_output=True, text=True, timeout=10)
    except OSError:
        return None
    return completed.stdout.strip() if completed.returncode == 0 else None


def test_provenance_of_an_executed_trial(store):
    trial = Trial("e", {"x": 4, "preset": "paper"}, seed=3)
    outcome = execute_trial(SQUARE, {"key": trial.key, "parameters": trial.parameters, "seed": 3})
    store.write(trial, outcome, function=SQUARE)
    record = store.get(trial.key)
    assert record["metrics"]["square"] == 16 and record["metrics"]["seed"] == 3
    assert record["preset"] == "paper"
    assert record["package_version"] == metadata.version("usnet-opt")
    assert record["git_commit"] == _head_commit()
    assert record["hostname"] == socket.gethostname()
    # the worker's own measurements, stored as measured: a positive time within its timestamps
    started, finished = (datetime.fromisoformat(record[name]) for name in ("started_at", "finished_at"))
    assert record["wall_time_s"] == outcome["wall_time_s"] and 0 < record["wall_time_s"] <= (finished - started).total_seconds() + 1e-3
    assert record["started_at"] <= record["finished_at"] and record["finished_at"].endswith("+00:00")
    assert record["parameters"] == {"x": 4, "preset": "paper"}


def test_records_filters_and_summary(store):
    trials = [Trial("a", {"x": x}, seed=0) for x in range(3)] + [Trial("b", {"x": 9}, seed=0)]
    for trial in trials[:2]:
        store.write(trial, ok_outcome(trial, {"v": trial.parameters["x"]}))
    store.write(trials[2], failed_outcome(trials[2]))
    store.write(trials[3], ok_outcome(trials[3], {"v": 9}))
    assert sorted(r["metrics"]["v"] for r in store.records()) == [0, 1, 9]
    assert [r["metrics"]["v"] for r in store.records("b")] == [9]
    assert [r["key"] for r in store.records("a", status="failed")] == [trials[2].key]
    assert len(store.records(status=None)) == 4
    with pytest.raises(InvalidParameterError, match="'status' parameter of ResultStore.records"):
        store.records(status="done")
    assert store.summary() == {
        "total": 4, "ok": 3, "failed": 1,
        "by_experiment": {"a": {"total": 3, "ok": 2, "failed": 1}, "b": {"total": 1, "ok": 1, "failed": 0}},
    }
    assert store.statuses([trials[2].key, "missing"]) == {trials[2].key: "failed"}
    assert trials[0].key in store and "missing" not in store
    assert store.delete([trials[0].key, "missing"]) == 1 and trials[0].key not in store


def test_non_finite_metrics_round_trip(store):
    trial = Trial("e", {}, seed=0)
    store.write(trial, ok_outcome(trial, {"gap": math.inf, "objective": math.nan}))
    metrics = store.get(trial.key)["metrics"]
    assert metrics["gap"] == math.inf and math.isnan(metrics["objective"])


def test_to_pandas_flattens_and_parquet_round_trips(store, tmp_path):
    t1 = Trial("e", {"n": 1, "box": [1, 2], "preset": "paper"}, seed=0)
    t2 = Trial("e", {"n": 2, "box": [3, 4], "preset": "paper"}, seed=1)
    t3 = Trial("e", {"n": 3, "box": [5, 6], "preset": "paper"}, seed=2)
    store.write(t1, ok_outcome(t1, {"js": 1.5, "k": 3, "trace": [1, 2], "mixed": "a", "ok": True}))
    store.write(t2, ok_outcome(t2, {"js": 2.5, "k": 4, "trace": [3], "mixed": 7, "ok": False}))
    store.write(t3, failed_outcome(t3))
    frame = store.to_pandas()
    assert len(frame) == 3
    by_n = frame.set_index("param.n")
    assert by_n.loc[1, "metric.js"] == 1.5 and by_n.loc[2, "metric.k"] == 4
    assert str(frame["metric.k"].dtype) == "Int64" and pd.isna(by_n.loc[3, "metric.k"])  # gaps keep ints
    assert by_n.loc[1, "metric.trace"] == "[1, 2]"  # containers become JSON text
    assert by_n.loc[1, "param.box"] == "[1, 2]"
    assert by_n.loc[1, "metric.mixed"] == '"a"' and by_n.loc[2, "metric.mixed"] == "7"  # str/number mix -> JSON
    assert bool(by_n.loc[1, "metric.ok"]) is True
    assert json.loads(by_n.loc[2, "metrics"])["trace"] == [3]
    assert by_n.loc[3, "status"] == "failed" and by_n.loc[3, "error"] == "ValueError: boom"
    assert set(store.to_pandas(status="ok")["param.n"]) == {1, 2}

    path = store.export_parquet(tmp_path / "out" / "results.parquet")
    back = pd.read_parquet(path)
    assert list(back.columns) == list(frame.columns)
    assert sorted(back["metric.js"].dropna()) == [1.5, 2.5]
    assert sorted(back["key"]) == sorted([t1.key, t2.key, t3.key])
    assert back.loc[back["param.n"] == 1, "metric.trace"].item() == "[1, 2]"


def test_empty_store_exports(store, tmp_path):
    frame = store.to_pandas()
    assert len(frame) == 0 and "key" in frame.columns and "metrics" in frame.columns
    assert pd.read_parquet(store.export_parquet(tmp_path / "empty.parquet")).shape[0] == 0


def test_closed_store_raises(tmp_path):
    store = ResultStore(tmp_path / "r.sqlite")
    store.close()
    store.close()
    with pytest.raises(DataFileError, match="is closed"):
        store.summary()


def test_tagged_runs_plan_their_trials(store):
    a, b, c = (Trial("e", {"x": x}, seed=0) for x in range(3))
    d = Trial("f", {"x": 9}, seed=0)
    first = store.begin_run([a, b, d], tag="quick", executor="InProcessExecutor()")
    second = store.begin_run([b, c], tag="paper")
    assert second > first
    assert store.plan("quick") == {"e": [a.key, b.key], "f": [d.key]} and store.plan("paper") == {"e": [b.key, c.key]}
    assert store.plan("nosuch") == {} and store.tags() == ["paper", "quick"]
    for trial in (a, b, c, d):
        store.write(trial, ok_outcome(trial, {"v": trial.parameters["x"]}))
    # one stored trial, tagged by both profiles that plan it
    assert len(store) == 4
    assert {r["key"] for r in store.records(tag="quick")} == {a.key, b.key, d.key}
    assert {r["key"]: r["tags"] for r in store.records(tag="paper")} == {b.key: ["paper", "quick"], c.key: ["paper"]}
    assert store.get(d.key)["tags"] == ["quick"] and len(store.records()) == 4
    # a new plan of one experiment replaces that experiment's only; an unchanged plan adds no rows
    store.begin_run([a], tag="quick")
    assert store.plan("quick") == {"e": [a.key], "f": [d.key]}
    assert store.plan("quick", current=False) == {"e": [a.key, b.key], "f": [d.key]}
    rows = store.connection.execute("SELECT COUNT(*) FROM plans").fetchone()[0]
    store.begin_run([a], tag="quick")
    assert store.connection.execute("SELECT COUNT(*) FROM plans").fetchone()[0] == rows
    assert {r["key"] for r in store.records(tag="quick")} == {a.key, d.key}
    # an untagged run is recorded, and plans nothing
    untagged = store.begin_run([c])
    store.finish_run(untagged, n_ok=0, n_failed=0, n_skipped=1)
    assert store.connection.execute("SELECT COUNT(*) FROM plans").fetchone()[0] == rows
    runs = store.runs()
    assert [run["tag"] for run in runs] == ["quick", "paper", "quick", "quick", None]
    assert runs[0]["planned"] == {"e": 2, "f": 1} and runs[0]["executor"] == "InProcessExecutor()"
    assert runs[0]["finished_at"] is None  # never finished: an interrupted run
    assert (runs[-1]["n_ok"], runs[-1]["n_failed"], runs[-1]["n_skipped"]) == (0, 0, 1)
    assert runs[-1]["started_at"] <= runs[-1]["finished_at"] and [r["id"] for r in store.runs("paper")] == [second]
    # b left the quick plan: its tags follow the current plans
    tags = store.to_pandas().set_index("key")["tags"].map(json.loads)
    assert (tags[a.key], tags[b.key], tags[c.key], tags[d.key]) == (["quick"], ["paper"], ["paper"], ["quick"])
    with pytest.raises(InvalidParameterError, match="'tag' parameter of ResultStore.begin_run"):
        store.begin_run([a], tag="")
