"""Tests of usnet_opt.campaign.runner (run_campaign) with the in-process and local executors."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from usnet_opt.campaign import (
    CampaignResult,
    ExecutorError,
    InProcessExecutor,
    LocalProcessExecutor,
    ResultStore,
    Trial,
    TrialExecutor,
    get_executor,
    run_campaign,
)
from usnet_opt.campaign import examples
from usnet_opt.errors import InvalidParameterError
from tests.usnet_opt.campaign.conftest import (
    HANG_GUARD_S, HOUR_S, count_rows, live_group_members, wait_for_rows, wait_group_gone,
)

SQUARE = "usnet_opt.campaign.examples:square"
SLEEPY = "usnet_opt.campaign.examples:sleepy"
FAIL = "usnet_opt.campaign.examples:fail_when"


def comparable(records):
    """What must agree between two runs: everything but provenance (times, host)."""
    return {
        r["key"]: (r["experiment"], r["parameters"], r["seed"], r["version"], r["status"], r["metrics"], r["error"])
        for r in records
    }


def stored(path, status="ok"):
    with ResultStore(path) as store:
        return store.records(status=status)


def test_in_process_records_equal_direct_calls(tmp_path):
    trials = [Trial("square", {"x": x, "preset": "paper"}, seed=10 + x) for x in range(4)]
    result = run_campaign(trials, SQUARE, tmp_path / "r.sqlite", workers=1, progress=False)
    assert isinstance(result, CampaignResult)
    assert (result.n_trials, result.n_ok, result.n_failed, result.n_skipped, result.n_run) == (4, 4, 0, 0, 4)
    assert result.keys == tuple(t.key for t in trials) and "InProcessExecutor" in result.executor
    records = {r["key"]: r for r in stored(tmp_path / "r.sqlite")}
    for trial in trials:
        record = records[trial.key]
        assert record["metrics"] == examples.square(trial.parameters, trial.seed)  # the runner passes the seed
        assert record["metrics"]["seed"] == trial.seed
        assert record["function"] == SQUARE and record["preset"] == "paper" and record["attempts"] == 1
    assert result.to_dict()["n_ok"] == 4


def test_local_pool_equals_in_process_and_keys_ignore_run_options(tmp_path, capsys):
    trials = [Trial("square", {"x": x}, seed=x) for x in range(6)]
    run_campaign(trials, SQUARE, tmp_path / "a.sqlite", workers=1, progress=False)
    result = run_campaign(trials, examples.square, str(tmp_path / "other" / "b.sqlite"), executor="local",
                          workers=2, progress=True)
    assert "LocalProcessExecutor(workers=2" in result.executor
    a, b = stored(tmp_path / "a.sqlite"), stored(tmp_path / "other" / "b.sqlite")
    assert comparable(a) == comparable(b) and len(a) == 6
    assert {r["function"] for r in b} == {SQUARE}  # a module-level function is addressed by name


def test_rerun_skips_finished_trials_and_deduplicates(tmp_path):
    path = tmp_path / "r.sqlite"
    trials = [Trial("square", {"x": x}, seed=0) for x in range(3)]
    run_campaign(trials + trials[:1], SQUARE, path, workers=1, progress=False)
    assert len(stored(path)) == 3
    more = trials + [Trial("square", {"x": 7}, seed=0)]
    result = run_campaign(more + more, SQUARE, path, workers=2, progress=False)
    assert (result.n_trials, result.n_skipped, result.n_ok) == (4, 3, 1)
    records = stored(path)
    assert len(records) == 4 and {r["attempts"] for r in records} == {1}
    # A new version of the experiment function is a new trial: it runs again.
    versioned = [Trial("square", {"x": x}, seed=0, version="2") for x in range(3)]
    assert run_campaign(versioned, SQUARE, path, workers=1, progress=False).n_ok == 3
    assert len(stored(path)) == 7


def test_failures_are_stored_and_retried_only_when_asked(tmp_path):
    path = tmp_path / "r.sqlite"
    trials = [Trial("fragile", {"x": x, "fail_on": [1]}, seed=0) for x in range(3)]
    result = run_campaign(trials, FAIL, path, workers=2, progress=False)
    assert (result.n_ok, result.n_failed) == (2, 1) and result.failed_keys == (trials[1].key,)
    (failed,) = stored(path, status="failed")
    assert failed["key"] == trials[1].key and failed["metrics"] is None
    assert failed["error"] == "ValueError: fail_when was asked to fail for x=1"
    assert "Traceback" in failed["traceback"] and "fail_when" in failed["traceback"]

    again = run_campaign(trials, FAIL, path, workers=1, progress=False)
    assert (again.n_run, again.n_skipped, again.n_skipped_failed) == (0, 2, 1)
    with ResultStore(path) as store:
        assert store.get(trials[1].key)["attempts"] == 1

    retried = run_campaign(trials, FAIL, path, workers=1, retry_failed=True, progress=False)
    assert (retried.n_run, retried.n_failed, retried.n_skipped) == (1, 1, 2)
    with ResultStore(path) as store:
        assert store.get(trials[1].key)["attempts"] == 2

    # The experiment's function fixed (through the registry): a retry now succeeds, in place.
    fixed = run_campaign(trials, {"fragile": SQUARE}, path, workers=1, retry_failed=True, progress=False)
    assert (fixed.n_ok, fixed.n_failed) == (1, 0)
    with ResultStore(path) as store:
        record = store.get(trials[1].key)
        assert record["status"] == "ok" and record["attempts"] == 3 and record["error"] is None
        assert record["metrics"] == examples.square(trials[1].parameters, 0)
        assert store.summary()["total"] == 3


@pytest.mark.parametrize("kind, message", [("list", "must return a dict of metrics. Got a list"),
                                           ("object", "not JSON serializable")])
def test_bad_return_values_become_failed_records(tmp_path, kind, message):
    trials = [Trial("bad", {"kind": kind}, seed=0), Trial("square", {"x": 2}, seed=0)]
    registry = {"bad": "usnet_opt.campaign.examples:bad_metrics", "square": SQUARE}
    result = run_campaign(trials, registry, tmp_path / "r.sqlite", workers=1, progress=False)
    assert (result.n_ok, result.n_failed) == (1, 1)
    (failed,) = stored(tmp_path / "r.sqlite", status="failed")
    assert message in failed["error"]


def test_bad_arguments_fail_before_anything_runs(tmp_path):
    path = tmp_path / "r.sqlite"
    trials = [Trial("square", {"x": 1}, seed=0), Trial("other", {"x": 1}, seed=0)]
    with pytest.raises(InvalidParameterError, match="no trial function for experiment 'other'"):
        run_campaign(trials, {"square": SQUARE}, path, workers=1, progress=False)
    assert len(stored(path, status=None)) == 0
    with pytest.raises(InvalidParameterError, match="cannot be imported: module 'no_such_module'"):
        run_campaign(trials, "no_such_module:f", path, progress=False)
    with pytest.raises(InvalidParameterError, match="has no attribute 'nope'"):
        run_campaign(trials, "usnet_opt.campaign.examples:nope", path, progress=False)
    with pytest.raises(InvalidParameterError, match="'module:function' string"):
        run_campaign(trials, "usnet_opt.campaign.examples", path, progress=False)
    with pytest.raises(InvalidParameterError, match="module-level function"):
        run_campaign(trials, lambda parameters, seed: {}, path, progress=False)
    with pytest.raises(InvalidParameterError, match="'executor' parameter of run_campaign"):
        run_campaign(trials, SQUARE, path, executor="threads", progress=False)
    with pytest.raises(InvalidParameterError, match="'workers' parameter of run_campaign"):
        run_campaign(trials, SQUARE, path, workers=0, progress=False)
    with pytest.raises(InvalidParameterError, match="'trials' parameter of run_campaign"):
        run_campaign([("square", {}, 0)], SQUARE, path, progress=False)
    with pytest.raises(InvalidParameterError, match="'store' parameter of run_campaign"):
        run_campaign(trials, SQUARE, 42, progress=False)


def test_dict_trials_and_executor_selection(tmp_path):
    result = run_campaign([{"experiment": "square", "parameters": {"x": 5}, "seed": 1}], SQUARE,
                          tmp_path / "r.sqlite", executor="in-process", progress=False)
    assert result.keys == (Trial("square", {"x": 5}, 1).key,)
    assert isinstance(get_executor("local", workers=1), InProcessExecutor)
    assert isinstance(get_executor("local", workers=3), LocalProcessExecutor)
    custom = InProcessExecutor()
    assert get_executor(custom) is custom


@pytest.mark.skipif("forkserver" not in __import__("multiprocessing").get_all_start_methods(),
                    reason="no forkserver start method on this platform")
def test_forkserver_pool_gives_the_same_records(tmp_path):
    trials = [Trial("square", {"x": x}, seed=x) for x in range(3)]
    run_campaign(trials, SQUARE, tmp_path / "a.sqlite", workers=1, progress=False)
    executor = LocalProcessExecutor(2, start_method="forkserver")
    run_campaign(trials, SQUARE, tmp_path / "b.sqlite", executor=executor, progress=False)
    assert comparable(stored(tmp_path / "a.sqlite")) == comparable(stored(tmp_path / "b.sqlite"))
    with pytest.raises(InvalidParameterError, match="'start_method' parameter of LocalProcessExecutor"):
        LocalProcessExecutor(2, start_method="fork")
    with pytest.raises(InvalidParameterError, match="'workers' parameter of LocalProcessExecutor"):
        LocalProcessExecutor(0)


def test_progress_bar_reports_failed_and_skipped(tmp_path, capsys):
    path = tmp_path / "r.sqlite"
    trials = [Trial("fragile", {"x": x, "fail_on": [4]}, seed=0) for x in range(5)]
    run_campaign(trials[:2], FAIL, path, workers=1, progress=False)
    assert capsys.readouterr().err == ""
    run_campaign(trials, FAIL, path, workers=1, progress=True)
    err = capsys.readouterr().err
    assert "3/3" in err and "failed=1" in err and "skipped=2" in err


class InterruptingExecutor(TrialExecutor):
    """Runs trials in-process and simulates Ctrl-C after ``after`` of them."""

    def __init__(self, after):
        self.after = after
        self.closed = False

    def run(self, tasks):
        inner = InProcessExecutor()
        try:
            for index, outcome in enumerate(inner.run(tasks)):
                if index == self.after:
                    raise KeyboardInterrupt
                yield outcome
        finally:
            self.closed = True


def test_keyboard_interrupt_keeps_store_consistent_and_propagates(tmp_path):
    path = tmp_path / "r.sqlite"
    trials = [Trial("square", {"x": x}, seed=0) for x in range(5)]
    executor = InterruptingExecutor(after=2)
    with pytest.raises(KeyboardInterrupt):
        run_campaign(trials, SQUARE, path, executor=executor, progress=False)
    assert executor.closed
    assert len(stored(path)) == 2
    result = run_campaign(trials, SQUARE, path, workers=1, progress=False)
    assert (result.n_skipped, result.n_ok) == (2, 3) and len(stored(path)) == 5


def test_crashing_worker_stops_campaign_without_blaming_trials(tmp_path):
    path = tmp_path / "r.sqlite"
    crash = [Trial("crash", {"x": 0, "exit_on": [0], "sleep_s": 0.5}, seed=0)]
    quick = [Trial("crash", {"x": x, "exit_on": [0]}, seed=0) for x in range(1, 4)]
    with pytest.raises(ExecutorError, match="worker process of the local pool died"):
        run_campaign(quick + crash + quick, "usnet_opt.campaign.examples:exit_when", path, workers=2, progress=False)
    records = stored(path, status=None)
    assert all(r["status"] == "ok" for r in records)  # nothing recorded as failed
    assert crash[0].key not in {r["key"] for r in records}


# -- interrupted campaigns in a subprocess --------------------------------------------------
CAMPAIGN_SCRIPT = textwrap.dedent(
    """
    import signal, sys
    # Python's Ctrl-C handler even where the test runner was started with SIGINT ignored.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    from usnet_opt.campaign import Trial, run_campaign
    n, sleep_s = int(sys.argv[2]), [float(s) for s in sys.argv[3].split(",")]
    trials = [Trial("sleepy", {"x": x, "sleep_s": sleep_s[x % len(sleep_s)]}, seed=x) for x in range(n)]
    run_campaign(trials, "usnet_opt.campaign.examples:sleepy", sys.argv[1], workers=2, progress=False)
    """
)


def start_campaign(path, n, sleeps):
    return subprocess.Popen(
        [sys.executable, "-c", CAMPAIGN_SCRIPT, str(path), str(n), ",".join(map(str, sleeps))],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )


def kill_group(pgid):
    try:
        os.killpg(pgid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def integrity(path):
    connection = sqlite3.connect(path)
    try:
        return connection.execute("PRAGMA integrity_check").fetchone()[0]
    finally:
        connection.close()


needs_proc = pytest.mark.skipif(not Path("/proc/self/stat").exists() or os.name != "posix",
                                reason="needs POSIX signals and /proc")


@needs_proc
def test_sigkill_mid_campaign_resumes_to_the_uninterrupted_records(tmp_path):
    n, sleeps = 12, [0.2]
    path = tmp_path / "killed.sqlite"
    process = start_campaign(path, n, sleeps)
    try:
        wait_for_rows(process, path, 3)
        os.kill(process.pid, signal.SIGKILL)
        process.wait(timeout=HANG_GUARD_S)
        # Workers notice their parent is gone and exit instead of lingering.
        assert wait_group_gone(process.pid), live_group_members(process.pid)
    finally:
        kill_group(process.pid)
        process.communicate()
    assert integrity(path) == "ok"
    done = count_rows(path)
    assert 3 <= done < n

    trials = [Trial("sleepy", {"x": x, "sleep_s": sleeps[0]}, seed=x) for x in range(n)]
    resumed = run_campaign(trials, SLEEPY, path, workers=2, progress=False)
    assert (resumed.n_skipped, resumed.n_ok, resumed.n_failed) == (done, n - done, 0)
    reference = tmp_path / "reference.sqlite"
    run_campaign(trials, SLEEPY, reference, workers=2, progress=False)
    assert comparable(stored(path, status=None)) == comparable(stored(reference, status=None))
    connection = sqlite3.connect(path)
    assert connection.execute("SELECT COUNT(*), COUNT(DISTINCT key) FROM trials").fetchone() == (n, n)
    connection.close()


@needs_proc
def test_ctrl_c_cancels_pending_trials_and_stops_workers(tmp_path):
    path = tmp_path / "interrupted.sqlite"
    # x = 0, 1 finish at once; every other trial sleeps an hour, far past the wait below: that
    # the client exits at all shows that running trials were stopped, not awaited.
    process = start_campaign(path, 6, [0.0, 0.0] + [HOUR_S] * 4)
    try:
        wait_for_rows(process, path, 2)
        time.sleep(0.3)  # let the long trials start in both workers
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=HANG_GUARD_S)
        # Uncaught, the runner's CampaignInterrupted (a KeyboardInterrupt) says what was stored.
        assert process.returncode != 0 and "CampaignInterrupted: stopped by Ctrl-C: 2 trial(s)" in err
        assert wait_group_gone(process.pid), live_group_members(process.pid)
    finally:
        kill_group(process.pid)
    assert integrity(path) == "ok"
    assert [r["parameters"]["x"] for r in sorted(stored(path, status=None), key=lambda r: r["seed"])] == [0, 1]


def test_a_tagged_run_plans_its_trials_and_reuses_another_tags(tmp_path):
    path = tmp_path / "r.sqlite"
    trials = [Trial("square", {"x": x}, seed=0) for x in range(3)]
    first = run_campaign(trials, SQUARE, path, workers=1, progress=False, tag="quick")
    assert (first.tag, first.n_ok) == ("quick", 3) and first.to_dict()["tag"] == "quick"
    # the other profile plans two of them and one more: only the new one runs
    second = run_campaign([*trials[1:], Trial("square", {"x": 7}, seed=0)], SQUARE, path, workers=1, progress=False, tag="paper")
    assert (second.n_skipped, second.n_ok, second.run_id) == (2, 1, first.run_id + 1)
    with ResultStore(path) as store:
        assert len(store) == 4
        assert {r["parameters"]["x"]: r["tags"] for r in store.records(tag="paper")} == {
            1: ["paper", "quick"], 2: ["paper", "quick"], 7: ["paper"]}
        runs = store.runs()
        assert [(run["tag"], run["planned"], run["n_ok"], run["n_skipped"]) for run in runs] == [
            ("quick", {"square": 3}, 3, 0), ("paper", {"square": 3}, 1, 2)]
        assert all(run["finished_at"] for run in runs)
