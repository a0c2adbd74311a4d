"""Leases: concurrent runs on one store compute each trial once (issue 32, point 6).

Every trial here is :func:`usnet_opt.campaign.examples.logged`, which appends a line to a side
file each time it is computed, by any process: counting its lines counts computations, never
timing. Waiting is driven by events (a gate file the test creates once it has seen what it
wants, fake clocks and fake sleeps that act as the other run), not by sleeps that assume speed.
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from usnet_opt.campaign import (
    CampaignInterrupted,
    InProcessExecutor,
    LeasePolicy,
    ResultStore,
    RunOwner,
    TrialExecutor,
    Trial,
    run_campaign,
)
from usnet_opt.campaign.executors import execute_trial
from usnet_opt.campaign.store import SCHEMA_VERSION
from usnet_opt.errors import InvalidParameterError

LOGGED = "usnet_opt.campaign.examples:logged"
needs_posix = pytest.mark.skipif(not Path("/proc/self/stat").exists() or os.name != "posix",
                                 reason="needs POSIX signals, process groups and /proc")


def logged_trials(folder, n, *, gate=None, fail_on=()):
    parameters = {"log": str(folder / "computed.jsonl"), "fail_on": list(fail_on)}
    if gate is not None:
        parameters["gate"] = str(gate)
    return [Trial("logged", {**parameters, "x": x}, seed=x) for x in range(n)]


def computed(folder):
    """How many times each trial (by x) was computed, by any process."""
    log = folder / "computed.jsonl"
    if not log.exists():
        return Counter()
    return Counter(json.loads(line)["x"] for line in log.read_text().splitlines())


def dead_pid():
    """The pid of a process that has exited and been reaped."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


class OtherRun:
    """A second run on the store, driven by the test: it holds leases and stores trials when told."""

    def __init__(self, path, trials, *, owner=None, now=None, duration_s=3600.0):
        self.store = ResultStore(path)
        self.trials = {trial.key: trial for trial in trials}
        self.run_id = self.store.begin_run(trials, owner=owner)
        claims = self.store.claim(self.run_id, list(self.trials), expected_attempts={},
                                  now=time.time() if now is None else now, duration_s=duration_s)
        assert claims.claimed == tuple(self.trials)

    def compute_and_store(self, *, release=True):
        for key, trial in self.trials.items():
            outcome = execute_trial(LOGGED, {"key": key, "parameters": trial.parameters, "seed": trial.seed})
            self.store.write(trial, outcome, run_id=self.run_id if release else None)

    def close(self):
        self.store.close()


# -- the store's claim ------------------------------------------------------------------------------
def test_a_trial_is_leased_to_one_run_at_a_time(tmp_path):
    trials = logged_trials(tmp_path, 3)
    keys = [trial.key for trial in trials]
    with ResultStore(tmp_path / "r.sqlite") as store:
        first, second = store.begin_run(trials), store.begin_run(trials)
        assert store.claim(first, keys[:2], expected_attempts={}, now=100.0, duration_s=60.0).claimed == tuple(keys[:2])
        claims = store.claim(second, keys, expected_attempts={}, now=101.0, duration_s=60.0)
        assert (claims.claimed, claims.held, claims.done) == ((keys[2],), tuple(keys[:2]), ())
        assert [(lease["key"], lease["run_id"]) for lease in store.leases()] == [
            (keys[0], first), (keys[1], first), (keys[2], second)]
        # storing a trial releases its lease in the same transaction; the other run then finds it done
        outcome = execute_trial(LOGGED, {"key": keys[0], "parameters": trials[0].parameters, "seed": 0})
        store.write(trials[0], outcome, run_id=first)
        assert keys[0] not in {lease["key"] for lease in store.leases()}
        assert store.claim(second, keys[:1], expected_attempts={}, now=102.0, duration_s=60.0).done == (keys[0],)
        # limit: examination stops at the first claimable key
        third = store.begin_run(trials)
        store.release_leases(second)
        claims = store.claim(third, keys, expected_attempts={}, now=103.0, duration_s=60.0, limit=1)
        assert (claims.done, claims.held, claims.claimed, claims.examined) == ((keys[0],), (keys[1],), (keys[2],), 3)


def test_a_lease_dies_with_its_process_at_once(tmp_path):
    trials = logged_trials(tmp_path, 2)
    keys = [trial.key for trial in trials]
    here = RunOwner.current()
    with ResultStore(tmp_path / "r.sqlite") as store:
        killed = store.begin_run(trials, owner=RunOwner(here.hostname, dead_pid(), here.pid_namespace))
        store.claim(killed, keys, expected_attempts={}, now=100.0, duration_s=3600.0)
        taker = store.begin_run(trials)
        # long before the lease would expire: the pid is gone, so the trials are taken over
        assert store.claim(taker, keys, expected_attempts={}, now=101.0, duration_s=60.0).claimed == tuple(keys)
        assert {lease["run_id"] for lease in store.leases()} == {taker}


def test_a_lease_whose_pid_cannot_be_tested_lives_until_its_heartbeat_expires(tmp_path):
    trials = logged_trials(tmp_path, 1)
    key = trials[0].key
    with ResultStore(tmp_path / "r.sqlite") as store:
        # another host: its pid says nothing here, so only the heartbeat tells
        remote = store.begin_run(trials, owner=RunOwner("another-host", os.getpid(), None))
        store.claim(remote, [key], expected_attempts={}, now=1000.0, duration_s=10.0)
        local = store.begin_run(trials)
        assert store.claim(local, [key], expected_attempts={}, now=1009.0, duration_s=10.0).held == (key,)
        store.renew_leases(remote, now=1008.0, duration_s=10.0)  # a heartbeat: now until 1018
        assert store.claim(local, [key], expected_attempts={}, now=1017.0, duration_s=10.0).held == (key,)
        assert store.claim(local, [key], expected_attempts={}, now=1018.0, duration_s=10.0).claimed == (key,)


def test_a_finished_run_holds_no_lease(tmp_path):
    trials = logged_trials(tmp_path, 1)
    key = trials[0].key
    with ResultStore(tmp_path / "r.sqlite") as store:
        run = store.begin_run(trials)
        store.claim(run, [key], expected_attempts={}, now=100.0, duration_s=60.0)
        store.finish_run(run, n_ok=0, n_failed=0, n_skipped=0, n_elsewhere=0)
        assert store.leases() == []
        store.renew_leases(run, now=200.0, duration_s=60.0)  # a late heartbeat does not revive it
        assert store.runs()[-1]["lease_expires_at"] is None


def test_done_means_stored_since_the_run_planned_it(tmp_path):
    trials = logged_trials(tmp_path, 2, fail_on=[1])
    ok_key, failed_key = (trial.key for trial in trials)
    with ResultStore(tmp_path / "r.sqlite") as store:
        for trial in trials:
            store.write(trial, execute_trial(LOGGED, {"key": trial.key, "parameters": trial.parameters,
                                                      "seed": trial.seed}))
        run = store.begin_run(trials)
        # an ok trial is never run again, whatever the run expected
        assert store.claim(run, [ok_key], expected_attempts={ok_key: 0}, now=1.0, duration_s=9.0).done == (ok_key,)
        # a failure the run planned to retry (1 attempt seen) is claimed; one it did not know of is done
        assert store.claim(run, [failed_key], expected_attempts={}, now=1.0, duration_s=9.0).done == (failed_key,)
        assert store.claim(run, [failed_key], expected_attempts={failed_key: 1}, now=1.0,
                           duration_s=9.0).claimed == (failed_key,)


def test_a_version_2_store_is_migrated_in_place(tmp_path):
    path = tmp_path / "r.sqlite"
    trial = logged_trials(tmp_path, 1)[0]
    with ResultStore(path) as store:
        store.write(trial, execute_trial(LOGGED, {"key": trial.key, "parameters": trial.parameters, "seed": 0}))
        store.finish_run(store.begin_run([trial]), n_ok=1, n_failed=0, n_skipped=0)
    # what usnet-opt wrote before leases: no leases table, runs without the lease columns, version 2
    connection = sqlite3.connect(path)
    connection.execute("DROP TABLE leases")
    for column in ("n_elsewhere", "hostname", "pid", "pid_namespace", "lease_expires_at"):
        connection.execute(f"ALTER TABLE runs DROP COLUMN {column}")
    connection.execute("UPDATE schema_version SET version = 2")
    connection.commit()
    connection.close()
    with ResultStore(path) as store:
        assert store.connection.execute("SELECT version FROM schema_version").fetchall() == [(SCHEMA_VERSION,)]
        assert SCHEMA_VERSION == 3 and len(store) == 1 and store.leases() == []
        assert store.runs()[0]["n_ok"] == 1 and store.runs()[0]["n_elsewhere"] is None
    result = run_campaign(logged_trials(tmp_path, 2), LOGGED, path, workers=1, progress=False)
    assert (result.n_skipped, result.n_ok) == (1, 1) and computed(tmp_path) == {0: 1, 1: 1}


def test_lease_policy_is_validated():
    with pytest.raises(InvalidParameterError, match="'heartbeat_s' parameter of LeasePolicy must be less than"):
        LeasePolicy(duration_s=10.0, heartbeat_s=10.0)
    with pytest.raises(InvalidParameterError, match="'poll_s' parameter of LeasePolicy"):
        LeasePolicy(poll_s=float("nan"))
    with pytest.raises(InvalidParameterError, match="'clock' parameter of LeasePolicy must be a callable"):
        LeasePolicy(clock=3.0)
    with pytest.raises(InvalidParameterError, match="'lease' parameter of run_campaign"):
        run_campaign([], LOGGED, "unused.sqlite", lease=30.0, progress=False)


# -- a run beside another run -------------------------------------------------------------------------
def never_sleep(seconds):
    raise AssertionError("the run waited, but no trial was held by a live run")


@pytest.mark.parametrize("executor,workers", [("in-process", None), ("local", 2), ("dask-local", 1)])
def test_a_run_skips_what_a_live_run_holds_and_reads_its_results(tmp_path, executor, workers, capsys):
    if executor == "dask-local":
        pytest.importorskip("distributed")
    path = tmp_path / "r.sqlite"
    trials = logged_trials(tmp_path, 6, fail_on=[1])
    other = OtherRun(path, trials[:2])  # a live run (this process) computing trials 0 and 1
    looks = []

    def other_run_finishes(seconds):
        # Called only once this run has run all it could and waits: the other run stores its two.
        looks.append(seconds)
        if len(looks) == 1:
            other.compute_and_store()

    try:
        result = run_campaign(trials, LOGGED, path, executor=executor, workers=workers, progress=True,
                              lease=LeasePolicy(sleep=other_run_finishes))
    finally:
        other.close()
    # every trial computed exactly once across both runs; trial 1 failed in the other run and stays failed
    assert computed(tmp_path) == {x: 1 for x in range(6)}
    assert (result.n_ok, result.n_failed, result.n_elsewhere, result.n_skipped) == (4, 0, 2, 0)
    assert result.to_dict()["n_elsewhere"] == 2 and len(looks) == 1
    with ResultStore(path) as store:
        assert store.statuses() == {t.key: "failed" if t.parameters["x"] == 1 else "ok" for t in trials}
        assert store.leases() == []
        assert store.runs()[-1]["n_elsewhere"] == 2 and store.runs()[-1]["id"] == result.run_id
    assert "elsewhere=2" in capsys.readouterr().err


def test_an_expired_lease_is_taken_over_when_it_expires(tmp_path, capsys):
    path = tmp_path / "r.sqlite"
    trials = logged_trials(tmp_path, 3)
    clock = [1000.0]
    looks = []

    def sleep(seconds):
        looks.append(clock[0])
        clock[0] += seconds

    # a run elsewhere (its pid cannot be tested here) holds trial 0 until 1010, and stopped beating
    other = OtherRun(path, trials[:1], owner=RunOwner("another-host", 1, None), now=1000.0, duration_s=10.0)
    other.close()
    result = run_campaign(trials, LOGGED, path, workers=1, progress=True,
                          lease=LeasePolicy(duration_s=10.0, heartbeat_s=5.0, poll_s=1.0, clock=lambda: clock[0],
                                            sleep=sleep))
    # it ran 1 and 2, then looked once a second until the lease had expired, and took trial 0 over
    assert looks == [1000.0 + k for k in range(10)]
    assert "waiting=1" in capsys.readouterr().err  # the bar says what it waits for
    assert (result.n_ok, result.n_elsewhere) == (3, 0) and computed(tmp_path) == {0: 1, 1: 1, 2: 1}


def test_a_finished_trial_is_never_run_again(tmp_path):
    path = tmp_path / "r.sqlite"
    trials = logged_trials(tmp_path, 3, fail_on=[2])
    first = run_campaign(trials, LOGGED, path, workers=1, progress=False, lease=LeasePolicy(sleep=never_sleep))
    assert (first.n_ok, first.n_failed) == (2, 1)
    # a failed trial is kept as today: skipped, and run again only with retry_failed
    again = run_campaign(trials, LOGGED, path, workers=1, progress=False, lease=LeasePolicy(sleep=never_sleep))
    assert (again.n_run, again.n_skipped, again.n_skipped_failed) == (0, 2, 1)
    retried = run_campaign(trials, LOGGED, path, workers=1, retry_failed=True, progress=False)
    assert (retried.n_run, retried.n_failed, retried.n_skipped) == (1, 1, 2)
    assert computed(tmp_path) == {0: 1, 1: 1, 2: 2}
    # a run that stored a trial and was killed before releasing its lease: stored means done
    more = logged_trials(tmp_path, 5)[3:]
    other = OtherRun(path, more[:1])

    def other_run_stores_then_dies(seconds):
        other.compute_and_store(release=False)
        other.store.connection.execute("UPDATE runs SET pid = ? WHERE id = ?", (dead_pid(), other.run_id))

    try:
        result = run_campaign(more, LOGGED, path, workers=1, progress=False,
                              lease=LeasePolicy(sleep=other_run_stores_then_dies))
    finally:
        other.close()
    assert (result.n_ok, result.n_elsewhere) == (1, 1) and computed(tmp_path)[3] == 1


class TakeThreeThenInterrupt(TrialExecutor):
    """Takes (claims) three tasks, returns the first one's outcome, then Ctrl-C."""

    def run(self, tasks):
        queue = iter(tasks)
        taken = [next(queue) for _ in range(3)]
        yield execute_trial(*taken[0])
        raise KeyboardInterrupt


def test_ctrl_c_releases_the_leases_of_claimed_trials(tmp_path):
    path = tmp_path / "r.sqlite"
    trials = logged_trials(tmp_path, 5)
    with pytest.raises(CampaignInterrupted) as stop:
        run_campaign(trials, LOGGED, path, executor=TakeThreeThenInterrupt(), progress=False)
    assert (stop.value.n_stored, stop.value.n_not_stored) == (1, 4)
    with ResultStore(path) as store:
        assert store.leases() == [] and len(store) == 1
    # nothing held: the next run runs the four at once, without waiting for anyone
    result = run_campaign(trials, LOGGED, path, workers=1, progress=False, lease=LeasePolicy(sleep=never_sleep))
    assert (result.n_skipped, result.n_ok) == (1, 4) and computed(tmp_path) == {x: 1 for x in range(5)}


def test_ctrl_c_while_waiting_stops_and_leaves_the_other_runs_leases(tmp_path):
    path = tmp_path / "r.sqlite"
    trials = logged_trials(tmp_path, 2)
    other = OtherRun(path, trials[:1])

    def ctrl_c(seconds):
        raise KeyboardInterrupt

    try:
        with pytest.raises(CampaignInterrupted) as stop:
            run_campaign(trials, LOGGED, path, executor=InProcessExecutor(), progress=False,
                         lease=LeasePolicy(sleep=ctrl_c))
        assert (stop.value.n_stored, stop.value.n_not_stored) == (1, 1)
        assert [(lease["key"], lease["run_id"]) for lease in other.store.leases()] == [(trials[0].key, other.run_id)]
    finally:
        other.close()


# -- real processes -----------------------------------------------------------------------------------
def lease_holders(path):
    """The distinct runs holding leases in the store (empty while it does not exist yet)."""
    try:
        connection = sqlite3.connect(path, timeout=5)
        try:
            return {row[0] for row in connection.execute("SELECT DISTINCT run_id FROM leases")}
        finally:
            connection.close()
    except sqlite3.OperationalError:  # not created yet
        return set()


def gated_campaign(folder, n):
    """A store path, a gate file (not there yet) and ``n`` trials that wait for it."""
    gate = folder / "gate"
    return folder / "r.sqlite", gate, logged_trials(folder, n, gate=gate)


def wait_until(condition, processes, what, timeout=120.0):
    deadline = time.monotonic() + timeout
    while not condition():
        for process in processes:
            if process.poll() is not None:
                raise AssertionError(f"a campaign ended before {what}: {process.communicate()}")
        if time.monotonic() > deadline:
            raise AssertionError(f"no {what} within {timeout} s")
        time.sleep(0.05)


@needs_posix
@pytest.mark.timeout(300)
def test_two_processes_on_one_store_compute_every_trial_once(tmp_path, procs):
    path, gate, trials = gated_campaign(tmp_path, 16)
    pool = procs.start_client(path, "local", trials, LOGGED, workers=2)
    single = procs.start_client(path, "in-process", trials, LOGGED, workers=1)
    try:
        # Every trial waits for the gate, so neither run can finish the campaign before the other
        # has started: open it once both hold leases.
        wait_until(lambda: len(lease_holders(path)) == 2, [pool, single], "two runs holding leases")
        gate.touch()
        results = []
        for client in (pool, single):
            out, err = client.communicate(timeout=240)
            assert client.returncode == 0, err
            results.append(json.loads(out.strip().splitlines()[-1]))
    finally:
        procs.kill_group(pool)
        procs.kill_group(single)
    print("two runs:", [{k: r[k] for k in ("executor", "n_ok", "n_elsewhere", "n_skipped")} for r in results])
    assert computed(tmp_path) == {x: 1 for x in range(16)}  # none computed twice
    assert sum(r["n_ok"] for r in results) == 16 and all(r["n_ok"] >= 1 for r in results)
    assert all(r["n_ok"] + r["n_elsewhere"] + r["n_skipped"] == 16 and r["n_failed"] == 0 for r in results)
    with ResultStore(path) as store:
        assert store.summary()["ok"] == 16 and store.leases() == []
        assert sorted(run["n_elsewhere"] for run in store.runs()) == sorted(r["n_elsewhere"] for r in results)


@needs_posix
@pytest.mark.timeout(300)
def test_the_lease_of_a_killed_process_is_taken_over_without_waiting(tmp_path, procs):
    path, gate, trials = gated_campaign(tmp_path, 3)
    client = procs.start_client(path, "in-process", trials, LOGGED, workers=1)
    try:
        wait_until(lambda: computed(tmp_path)[0] == 1, [client], "trial 0 computing")
    finally:
        procs.kill_group(client)  # SIGKILL mid-trial, and reaped: nothing released its lease
    with ResultStore(path) as store:
        assert [lease["key"] for lease in store.leases()] == [trials[0].key]
    gate.touch()
    result = run_campaign(trials, LOGGED, path, workers=1, progress=False, lease=LeasePolicy(sleep=never_sleep))
    assert (result.n_ok, result.n_elsewhere) == (3, 0)
    assert computed(tmp_path) == {0: 2, 1: 1, 2: 1}  # the killed computation, then this run's
    with ResultStore(path) as store:
        assert store.summary()["ok"] == 3 and store.leases() == []


@needs_posix
@pytest.mark.timeout(300)
def test_ctrl_c_of_a_real_run_releases_its_leases(tmp_path, procs):
    path, _, trials = gated_campaign(tmp_path, 6)  # the gate never opens: the trials run until Ctrl-C
    client = procs.start_client(path, "local", trials, LOGGED, workers=2)
    try:
        wait_until(lambda: sum(computed(tmp_path).values()) == 2, [client], "two trials computing")
        with ResultStore(path) as store:
            assert len(store.leases()) == 4  # two running, one queued per worker
        os.killpg(client.pid, signal.SIGINT)  # Ctrl-C in a terminal
        _, err = client.communicate(timeout=120)
    finally:
        procs.kill_group(client)
    assert client.returncode == 130, err
    with ResultStore(path) as store:
        assert store.leases() == [] and len(store) == 0
        assert store.runs()[-1]["finished_at"] is None


@needs_posix
@pytest.mark.slow
@pytest.mark.timeout(900)
def test_two_reports_on_one_store_compute_each_trial_once(tmp_path):
    """The issue's case: two ``usnet-opt report`` on one store (here fig9's 4 quick trials, one
    worker each, the second started while the first computes). Under a minute at load 15."""
    store = tmp_path / "results.sqlite"
    command = Path(sys.executable).with_name("usnet-opt")

    def report(out, *options):
        return subprocess.Popen(
            [str(command), "report", "--profile", "quick", "--only", "fig9", "--workers", "1", "--no-pdf",
             "--no-progress", *options, "--store", str(store), "--out", str(tmp_path / out)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        )

    first = report("first", "--json")
    second = None
    try:
        wait_until(lambda: len(lease_holders(store)) == 1, [first], "the first report leasing a trial", timeout=300)
        second = report("second")
        outputs = []
        for process in (first, second):
            out, err = process.communicate(timeout=800)
            assert process.returncode == 0, err
            outputs.append(out)
    finally:
        for process in (first, second):
            if process is not None and process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
                process.communicate()
    with ResultStore(store) as opened:
        runs = opened.runs()
        assert opened.summary()["ok"] == 4 and opened.leases() == []
    print("two reports:", [{k: run[k] for k in ("n_ok", "n_elsewhere", "n_skipped")} for run in runs])
    assert sum(run["n_ok"] + run["n_failed"] for run in runs) == 4  # each trial computed by one report
    assert all(run["n_ok"] + run["n_elsewhere"] + run["n_skipped"] == 4 for run in runs)
    assert json.loads(outputs[0])["campaign"]["n_elsewhere"] == runs[0]["n_elsewhere"]
    # the text summary says how many trials the other report computed
    said = f"{runs[1]['n_elsewhere']} of them were not run here because another run on this store was computing them"
    assert (said in outputs[1]) == (runs[1]["n_elsewhere"] > 0), outputs[1]
    assert (tmp_path / "first" / "index.html").is_file() and (tmp_path / "second" / "index.html").is_file()
