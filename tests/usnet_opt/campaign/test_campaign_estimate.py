"""Tests of usnet_opt.campaign.estimate and ``usnet-opt report --estimate``."""

from __future__ import annotations

import json
import math

import pytest

from usnet_opt.campaign import ResultStore, Trial, run_campaign
from usnet_opt.campaign.estimate import (
    SampleTiming,
    estimate,
    estimate_campaign,
    sample_trials,
    time_sample,
    timed_trial,
)
from usnet_opt.errors import InvalidParameterError

REGISTRY = {
    "sleepy": "usnet_opt.campaign.examples:sleepy",
    "fragile": "usnet_opt.campaign.examples:fail_when",
    "square": "usnet_opt.campaign.examples:square",
}


def campaign():
    """Three experiments: 4 strata x 10 seeds, 3 strata x 1 seed (one fails), and 1 trial."""
    return ([Trial("square", {"x": x}, seed=s) for x in range(4) for s in range(10)]
            + [Trial("fragile", {"x": x, "fail_on": [1]}, seed=0) for x in range(3)]
            + [Trial("sleepy", {"x": 0, "sleep_s": 0.05}, seed=0)])


def test_the_sample_is_seeded_spread_over_strata_and_bounded():
    trials = campaign()
    sample = sample_trials(trials + trials[:5], per_experiment=4, seed=3)  # duplicates count once
    assert sample == sample_trials(trials, per_experiment=4, seed=3)  # same seed, same sample
    by = {}
    for trial in sample:
        by.setdefault(trial.experiment, []).append(trial)
    assert [len(by[e]) for e in ("square", "fragile", "sleepy")] == [4, 3, 1]  # all of a small experiment
    assert sorted(t.parameters["x"] for t in by["square"]) == [0, 1, 2, 3]  # one per stratum of 10
    assert len({t.key for t in sample}) == len(sample)
    seeds = {tuple(t.seed for t in sample_trials(trials, per_experiment=4, seed=s) if t.experiment == "square")
             for s in range(6)}
    assert len(seeds) > 1  # the seed moves the draws within the strata
    for bad in (0, -1, 1.5, True):
        with pytest.raises(InvalidParameterError, match="'per_experiment' parameter of sample_trials"):
            sample_trials(trials, per_experiment=bad)


def test_each_method_group_is_sampled_and_priced_on_its_own():
    # 90 cheap trials of one label and 10 of an expensive one: a plain systematic sample of 2
    # would likely miss the expensive label; per group, it gets its own draws and its own price.
    trials = ([Trial("sweep", {"label": "cheap", "x": x}, seed=s) for x in range(9) for s in range(10)]
              + [Trial("sweep", {"label": "slow", "x": 0}, seed=s) for s in range(10)])
    sample = sample_trials(trials, per_experiment=2, seed=0)
    assert sorted(t.parameters["label"] for t in sample) == ["cheap", "cheap", "slow", "slow"]
    timings = [SampleTiming(t, 20.0 if t.parameters["label"] == "slow" else 0.5, "ok") for t in sample]
    result = estimate_campaign(trials, timings, workers=1, stored_ok=[trials[-1].key])
    (entry,) = result.experiments
    assert entry.cpu_hours == pytest.approx((90 * 0.5 + 10 * 20.0) / 3600)
    assert entry.mean_s == pytest.approx((90 * 0.5 + 10 * 20.0) / 100)
    assert entry.cpu_hours_to_run == pytest.approx((90 * 0.5 + 9 * 20.0) / 3600)
    groups = {group.group: group for group in entry.groups}
    assert (groups["slow"].n_trials, groups["slow"].n_to_run, groups["slow"].n_sampled) == (10, 9, 2)
    # A group with no timing is priced at the experiment's mean rather than dropped.
    partial = estimate_campaign(trials, timings[:2], workers=1)
    assert partial.experiments[0].groups[1].n_sampled == 0 and partial.cpu_hours == pytest.approx(100 * 0.5 / 3600)
    assert "heaviest method groups" in result.text_table() and "slow" in result.text_table()
    assert json.loads(json.dumps(result.to_dict()))["experiments"][0]["groups"][1]["group"] == "slow"


def _readings(*seconds):
    """A fake clock for timed_trial: the given readings, in turn."""
    return iter(seconds).__next__


def test_timed_trial_caps_a_slow_trial_and_reports_a_failing_one():
    # The duration is the clock's (read before and after the trial); the limit is a real alarm.
    capped = timed_trial({"function": REGISTRY["sleepy"], "parameters": {"x": 1, "sleep_s": 60.0},
                          "time_limit_s": 0.2}, seed=0, clock=_readings(10.0, 10.05))
    assert capped == {"status": "capped", "seconds": 0.2, "error": None}  # never less than the limit
    late = timed_trial({"function": REGISTRY["sleepy"], "parameters": {"x": 1, "sleep_s": 60.0},
                        "time_limit_s": 0.2}, seed=0, clock=_readings(10.0, 10.5))
    assert late["status"] == "capped" and late["seconds"] == pytest.approx(0.5)  # nor less than it took
    failed = timed_trial({"function": REGISTRY["fragile"], "parameters": {"x": 1, "fail_on": [1]},
                          "time_limit_s": None}, seed=0, clock=_readings(3.0, 3.25))
    assert failed["status"] == "failed" and "asked to fail" in failed["error"] and failed["seconds"] == 0.25
    ok = timed_trial({"function": REGISTRY["sleepy"], "parameters": {"x": 1, "sleep_s": 0.0}, "time_limit_s": 5},
                     seed=0, clock=_readings(0.0, 1.5))
    assert ok == {"status": "ok", "seconds": 1.5, "error": None}


@pytest.mark.parametrize("workers", [1, 2])
@pytest.mark.timeout(60)
def test_time_sample_runs_for_real_and_stores_nothing(tmp_path, workers, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # The quick trial ends 0.9 s before the limit; the slow one would sleep 30 s past it.
    sample = [Trial("sleepy", {"x": 0, "sleep_s": 0.1}, seed=0), Trial("sleepy", {"x": 1, "sleep_s": 30.0}, seed=0),
              Trial("fragile", {"x": 1, "fail_on": [1]}, seed=0)]
    timings = {t.trial.parameters["x"] if t.trial.experiment == "sleepy" else "f": t
               for t in time_sample(sample, REGISTRY, workers=workers, time_limit_s=1.0, progress=False)}
    # Bounds that hold on any machine: a sleep lasts at least its time, a capped trial counts the limit.
    assert timings[0].status == "ok" and timings[0].seconds >= 0.1
    assert timings[1].status == "capped" and timings[1].seconds >= 1.0
    assert timings["f"].status == "failed" and "asked to fail" in timings["f"].error
    assert list(tmp_path.iterdir()) == []  # no store, no file
    with pytest.raises(InvalidParameterError, match="'registry' parameter of time_sample"):
        time_sample(sample, {"sleepy": REGISTRY["sleepy"]}, progress=False)


def test_estimate_extrapolates_the_sample():
    trials = campaign()
    square = [t for t in trials if t.experiment == "square"]
    fragile = [t for t in trials if t.experiment == "fragile"]
    timings = [SampleTiming(square[0], 1.0, "ok"), SampleTiming(square[15], 3.0, "ok"),
               SampleTiming(fragile[0], 7200.0, "capped")]
    result = estimate_campaign(trials, timings, workers=2, stored_ok=[square[0].key, square[1].key], seed=5)
    entries = {entry.experiment: entry for entry in result.experiments}
    assert [e.experiment for e in result.experiments] == ["square", "fragile", "sleepy"]
    assert (entries["square"].n_trials, entries["square"].n_to_run, entries["square"].n_sampled) == (40, 38, 2)
    assert entries["square"].median_s == 2.0 and entries["square"].cpu_hours == pytest.approx(40 * 2.0 / 3600)
    assert entries["square"].cpu_hours_to_run == pytest.approx(38 * 2.0 / 3600)
    assert entries["fragile"].lower_bound and entries["fragile"].n_capped == 1 and result.lower_bound
    assert entries["fragile"].cpu_hours == pytest.approx(3 * 2.0)
    assert math.isnan(entries["sleepy"].mean_s) and entries["sleepy"].n_sampled == 0
    assert result.cpu_hours == pytest.approx(80 / 3600 + 6.0)
    assert result.wall_hours == pytest.approx(result.cpu_hours / 2)
    # One trial runs on one worker: the wall time is never below the longest sampled trial.
    lone = estimate_campaign(fragile[:1], [SampleTiming(fragile[0], 7200.0, "ok")], workers=8)
    assert lone.wall_hours == pytest.approx(2.0)
    payload = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert payload["n_trials"] == 44 and payload["sample"]["seed"] == 5 and payload["experiments"][2]["mean_s"] is None
    table = result.text_table()
    assert "square" in table and ">=6.00" in table and "1 capped" in table and "wall time at 2 worker(s)" in table
    with pytest.raises(InvalidParameterError, match="'workers' parameter of estimate_campaign"):
        estimate_campaign(trials, timings, workers=0)
    with pytest.raises(InvalidParameterError, match="'status' parameter of SampleTiming"):
        SampleTiming(square[0], 1.0, "slow")


@pytest.mark.timeout(60)
def test_estimate_counts_the_stored_trials_and_leaves_the_store_alone(tmp_path):
    trials = campaign()
    path = tmp_path / "r.sqlite"
    run_campaign(trials[:10], REGISTRY, path, workers=1, progress=False)
    before = path.stat().st_mtime_ns
    result = estimate(trials, REGISTRY, workers=2, sample_workers=1, per_experiment=1, store=path, progress=False)
    assert result.n_to_run == len(trials) - 10 and len(result.timings) == 3
    with ResultStore(path) as store:
        assert len(store) == 10
    assert path.stat().st_mtime_ns == before
    missing = tmp_path / "missing.sqlite"
    estimate(trials[:2], REGISTRY, workers=1, per_experiment=1, store=missing, progress=False)
    assert not missing.exists()


@pytest.fixture
def tiny_catalogue(monkeypatch):
    """``usnet-opt report`` over the example campaign instead of the paper's experiments."""
    import validation.experiments as experiments

    monkeypatch.setattr(experiments, "campaign_trials", lambda profile, only=None, methods=None: campaign())
    monkeypatch.setattr(experiments, "trial_registry", lambda: dict(REGISTRY))


@pytest.mark.timeout(60)
def test_report_estimate_prints_json_and_runs_nothing(tmp_path, capsys, tiny_catalogue):
    from usnet_opt.cli import main

    out = tmp_path / "out"
    status = main(["report", "--profile", "paper", "--estimate", "--workers", "4", "--sample-per-experiment", "1",
                   "--sample-time-limit", "5", "--json", "--no-progress", "--out", str(out)])
    assert status == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["workers"] == 4 and payload["n_trials"] == 44 and payload["sample"]["per_experiment"] == 1
    assert [e["experiment"] for e in payload["experiments"]] == ["square", "fragile", "sleepy"]
    assert not (out / "results.sqlite").exists()
    assert main(["report", "--estimate", "--no-progress", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "median s" in text and "CPU-h" in text and "wall time at" in text


@pytest.mark.parametrize("argv, message", [
    (["--executor", "dask://nohost"], "The '--executor' option of usnet-opt report must be 'dask://HOST:PORT'"),
    (["--executor", "dask://h:70000"], "the port '70000' is not an integer in [1, 65535]"),
    (["--executor", "threads"], "The '--executor' option of usnet-opt report must be 'local'"),
    (["--workers", "0"], "The '--workers' option of usnet-opt report must be an integer >= 1"),
    (["--sample-per-experiment", "2"], "'--sample-per-experiment' option of usnet-opt report must be given together with --estimate"),
    (["--estimate", "--sample-per-experiment", "0"], "'--sample-per-experiment' option of usnet-opt report must be an integer >= 1"),
    (["--estimate", "--sample-time-limit", "-1"], "'--sample-time-limit' option of usnet-opt report must be a number of seconds > 0"),
])
def test_report_refuses_bad_options_with_exit_status_2(tmp_path, capsys, argv, message):
    from usnet_opt.cli import main

    assert main(["report", *argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_stored_wall_times_price_their_group_beside_the_sample():
    trials = [Trial("sweep", {"label": "slow", "x": 0}, seed=s) for s in range(10)]
    sample = [SampleTiming(trials[5], 10.0, "ok")]
    stored = {trials[0].key: 2.0, trials[1].key: 3.0, trials[2].key: None}  # None: time unknown
    result = estimate_campaign(trials, sample, workers=1, stored_ok=stored)
    (group,) = result.experiments[0].groups
    assert group.n_sampled == 3 and group.mean_s == pytest.approx(5.0) and group.n_to_run == 7
    assert result.cpu_hours == pytest.approx(10 * 5.0 / 3600) and result.cpu_hours_to_run == pytest.approx(7 * 5.0 / 3600)
    # A plain list of keys counts them as done without timing them.
    assert estimate_campaign(trials, sample, workers=1, stored_ok=list(stored)).experiments[0].groups[0].mean_s == 10.0
