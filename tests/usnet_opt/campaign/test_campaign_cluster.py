"""A campaign on a real Dask cluster: ``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1.

The cluster (see ``conftest.dask_cluster``) is shared by this module; the client is this test
process, or a subprocess where a test kills or interrupts it. Each test prints its figures.
"""

from __future__ import annotations

import os
import signal
import sqlite3
import threading
import time
from pathlib import Path

import pytest

from usnet_opt.campaign import DaskExecutor, ExecutorError, ResultStore, Trial, plan_campaign, run_campaign
from usnet_opt.campaign import examples

from tests.usnet_opt.campaign.conftest import HANG_GUARD_S, HOUR_S

needs_posix = pytest.mark.skipif(not Path("/proc/self/stat").exists() or os.name != "posix",
                                 reason="needs POSIX signals, process groups and /proc")
pytestmark = [needs_posix, pytest.mark.timeout(600)]

FAIL = "usnet_opt.campaign.examples:fail_when"
SLEEPY = "usnet_opt.campaign.examples:sleepy"


def comparable(path):
    """What two runs of deterministic trials must agree on: everything but provenance."""
    with ResultStore(path) as store:
        return {
            r["key"]: (r["experiment"], r["parameters"], r["seed"], r["version"], r["status"], r["metrics"], r["error"])
            for r in store.records(status=None)
        }


def counts(path):
    connection = sqlite3.connect(path)
    try:
        return connection.execute("SELECT COUNT(*), COUNT(DISTINCT key) FROM trials").fetchone()
    finally:
        connection.close()


def test_cluster_store_equals_a_local_run(tmp_path, dask_cluster, dask_address):
    trials = [Trial("fragile", {"x": x, "fail_on": [3]}, seed=50 + x) for x in range(10)]
    start = time.perf_counter()
    result = run_campaign(trials, FAIL, tmp_path / "cluster.sqlite", executor=dask_address, progress=False)
    elapsed = time.perf_counter() - start
    local = run_campaign(trials, FAIL, tmp_path / "local.sqlite", workers=1, progress=False)
    print(f"dask:// campaign: {result.n_ok} ok, {result.n_failed} failed in {elapsed:.2f} s; local: {local.n_ok} ok")
    assert (result.n_ok, result.n_failed) == (9, 1) and dask_cluster.address in result.executor
    cluster, reference = comparable(tmp_path / "cluster.sqlite"), comparable(tmp_path / "local.sqlite")
    assert set(cluster) == set(reference) == {t.key for t in trials}
    assert cluster == reference  # same values: the trials are deterministic
    with ResultStore(tmp_path / "cluster.sqlite") as store:
        records = store.records(status=None)
        (failed,) = [r for r in records if r["status"] == "failed"]
        # A trial that raises is stored as failed with its traceback, taken on the worker.
        assert failed["error"] == "ValueError: fail_when was asked to fail for x=3"
        assert "Traceback" in failed["traceback"] and "fail_when" in failed["traceback"]
        # The workers ran the trials (their host names are recorded) and the client stored them.
        assert all(r["hostname"] and r["wall_time_s"] is not None for r in records)
    # The store is the client's alone: the workers' scratch folders hold no store.
    assert not list(dask_cluster.folder.rglob("*.sqlite"))


def test_cluster_workers_run_trials_single_threaded(tmp_path, dask_address):
    trials = [Trial("threads", {"torch": True}, seed=s) for s in range(4)]
    run_campaign(trials, "usnet_opt.campaign.examples:thread_report", tmp_path / "r.sqlite", executor=dask_address,
                 progress=False)
    with ResultStore(tmp_path / "r.sqlite") as store:
        reports = [r["metrics"] for r in store.records()]
    print("worker thread reports:", sorted({(m["pid"], m["torch_threads"], m["env"]["OMP_NUM_THREADS"]) for m in reports}))
    assert len(reports) == 4
    assert all(m["torch_threads"] == 1 and m["env"]["OMP_NUM_THREADS"] == "1" for m in reports)
    assert all(m["solver_processes"] == "1" for m in reports)
    assert all(not m["sigint_ignored"] for m in reports)  # a user's `dask worker` still stops on Ctrl-C


def test_sigkill_of_a_worker_mid_campaign(tmp_path, dask_cluster, dask_address, procs):
    """A third worker joins, is SIGKILLed (with its nanny) while it runs trials; the campaign completes."""
    victim = dask_cluster.start_worker("victim")
    try:
        dask_cluster.wait_for_workers(3)
        victim_address = dask_cluster.worker_addresses()["victim"]
        path = tmp_path / "r.sqlite"
        trials = [Trial("sleepy", {"x": x, "sleep_s": 0.4}, seed=x) for x in range(15)]
        outcome = {}

        def campaign():
            try:
                outcome["result"] = run_campaign(trials, SLEEPY, path, executor=dask_address, progress=False)
            except BaseException as exc:  # reported by the main thread
                outcome["error"] = exc

        thread = threading.Thread(target=campaign, daemon=True)
        start = time.perf_counter()
        thread.start()
        with dask_cluster.client() as client:
            deadline = time.monotonic() + HANG_GUARD_S
            while not client.processing().get(victim_address):
                assert time.monotonic() < deadline, "the victim never got a trial"
                time.sleep(0.02)
            stored_before = procs.count_rows(path)
            os.killpg(victim.pid, signal.SIGKILL)  # the worker and its nanny: a lost host
            killed_at = time.perf_counter() - start
        thread.join(timeout=HANG_GUARD_S)
        assert not thread.is_alive(), "the campaign did not complete after the worker died"
        elapsed = time.perf_counter() - start
    finally:
        procs.kill_group(victim)
    assert "error" not in outcome, outcome.get("error")
    result = outcome["result"]
    rows, distinct = counts(path)
    print(f"worker SIGKILL: killed at {killed_at:.2f} s with {stored_before} of {len(trials)} trials stored; "
          f"campaign completed in {elapsed:.2f} s: {result.n_ok} ok, {result.n_failed} failed; "
          f"store rows {rows}, distinct keys {distinct}")
    assert (result.n_ok, result.n_failed) == (len(trials), 0)
    assert (rows, distinct) == (len(trials), len(trials))  # every trial exactly once
    with ResultStore(path) as store:
        records = store.records(status=None)
        assert {r["key"] for r in records} == {t.key for t in trials} and {r["attempts"] for r in records} == {1}
        for r in records:
            assert r["metrics"] == examples.square(r["parameters"], r["seed"])


def test_sigkill_of_the_client_then_resume(tmp_path, dask_address, procs):
    path = tmp_path / "r.sqlite"
    trials = [Trial("sleepy", {"x": x, "sleep_s": 0.3}, seed=x) for x in range(14)]
    client = procs.start_client(path, dask_address, trials, SLEEPY)
    try:
        procs.wait_for_rows(client, path, 3)
        os.kill(client.pid, signal.SIGKILL)
        client.wait(timeout=HANG_GUARD_S)
    finally:
        procs.kill_group(client)
    done = procs.count_rows(path)
    assert 3 <= done < len(trials)
    start = time.perf_counter()
    resumed = run_campaign(trials, SLEEPY, path, executor=dask_address, progress=False)
    rows, distinct = counts(path)
    print(f"client SIGKILL: {done} of {len(trials)} stored when killed; resumed in {time.perf_counter() - start:.2f} s: "
          f"{resumed.n_skipped} skipped, {resumed.n_ok} run; store rows {rows}, distinct keys {distinct}")
    assert (resumed.n_skipped, resumed.n_ok, resumed.n_failed) == (done, len(trials) - done, 0)
    assert (rows, distinct) == (len(trials), len(trials))
    with ResultStore(path) as store:
        assert {r["attempts"] for r in store.records(status=None)} == {1}


def test_ctrl_c_of_a_cluster_client(tmp_path, dask_cluster, dask_address, procs):
    """SIGINT stops a dask:// client, says so, and stores no interrupted trial.

    The long trials sleep an hour: the client ends only if it leaves them rather than awaiting them.
    """
    path = tmp_path / "r.sqlite"
    trials = [Trial("sleepy", {"x": x, "sleep_s": 0.0 if x < 2 else HOUR_S}, seed=x) for x in range(6)]
    client = procs.start_client(path, dask_address, trials, SLEEPY)
    try:
        procs.wait_for_rows(client, path, 2)
        time.sleep(0.5)  # the long trials are running on both workers
        client.send_signal(signal.SIGINT)
        _, err = client.communicate(timeout=HANG_GUARD_S)
    finally:
        procs.kill_group(client)
        # Dask cannot stop a running trial from the client; restart the workers so that the
        # long trials do not hold the shared cluster.
        with dask_cluster.client() as admin:
            admin.restart(timeout=HANG_GUARD_S)
    print(f"dask:// Ctrl-C: exit {client.returncode}; stderr: {err.strip()!r}")
    assert client.returncode == 130
    assert "stopped by Ctrl-C: 2 trial(s)" in err and "Traceback" not in err
    assert not procs.live_group_members(client.pid)
    with ResultStore(path) as store:
        assert store.summary()["failed"] == 0 and len(store) == 2
        # The interrupted trials run on the next run, without retry_failed.
        _, to_run, skipped = plan_campaign(trials, store)
    assert len(to_run) == 4 and skipped == {"ok": 2, "failed": 0}


def test_a_scheduler_without_workers_is_refused(tmp_path, procs):
    """A scheduler with no worker gives a clear error after the connect timeout, and stores nothing."""
    lonely = procs.DaskProcesses(tmp_path)
    try:
        address = lonely.start_scheduler()
        executor = DaskExecutor(address, connect_timeout_s=1.0)
        with pytest.raises(ExecutorError, match=r"has no worker .* dask worker tcp://127\.0\.0\.1:\d+ --nthreads 1"):
            run_campaign([Trial("square", {"x": 1}, seed=0)], "usnet_opt.campaign.examples:square",
                         tmp_path / "r.sqlite", executor=executor, progress=False)
    finally:
        lonely.close()
    assert procs.count_rows(tmp_path / "r.sqlite") == 0
