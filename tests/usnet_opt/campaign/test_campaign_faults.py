"""Ctrl-C of a campaign, as a terminal sends it (SIGINT to the whole process group), locally and on dask-local.

Each test runs a campaign client in a subprocess (see ``conftest.CLIENT``), lets two quick trials
finish while trials of an hour run, signals the client's process group, and checks that the
campaign stopped (the client ends only if it stops those trials), said so without tracebacks,
left no process behind, and stored no interrupted trial (so the next run runs them without
``retry_failed``). The figures are printed.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

from usnet_opt.campaign import ResultStore, Trial, plan_campaign

from tests.usnet_opt.campaign.conftest import HANG_GUARD_S, HOUR_S

needs_posix = pytest.mark.skipif(not Path("/proc/self/stat").exists() or os.name != "posix",
                                 reason="needs POSIX signals, process groups and /proc")
pytestmark = [needs_posix, pytest.mark.timeout(600)]

SLEEPY = "usnet_opt.campaign.examples:sleepy"


@pytest.mark.parametrize("executor", ["local", "dask-local"])
def test_ctrl_c_stops_cleanly_and_stores_no_interrupted_trial(tmp_path, executor, procs):
    if executor == "dask-local":
        pytest.importorskip("distributed")
    path = tmp_path / "r.sqlite"
    # Two trials end at once; the others sleep an hour: the client ends only if it stops them.
    trials = [Trial("sleepy", {"x": x, "sleep_s": 0.0 if x < 2 else HOUR_S}, seed=x) for x in range(6)]
    client = procs.start_client(path, executor, trials, SLEEPY, workers=2)
    try:
        procs.wait_for_rows(client, path, 2)
        time.sleep(0.5)  # the long trials are running in both workers
        os.killpg(client.pid, signal.SIGINT)  # what Ctrl-C in a terminal (or timeout -s INT) does
        _, err = client.communicate(timeout=HANG_GUARD_S)
        gone = procs.wait_group_gone(client.pid)
        left = procs.live_group_members(client.pid)
    finally:
        procs.kill_group(client)
    print(f"{executor} Ctrl-C: exit {client.returncode}, processes left: {left}; stderr: {err.strip()!r}")
    assert client.returncode == 130
    assert gone, left  # workers (pool processes, LocalCluster workers) are stopped, not orphaned
    assert "stopped by Ctrl-C: 2 trial(s)" in err and "4 were not run or were interrupted" in err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    with ResultStore(path) as store:
        summary = store.summary()
        assert (summary["ok"], summary["failed"]) == (2, 0)  # nothing stored as failed
        _, to_run, skipped = plan_campaign(trials, store)
    assert {t.parameters["x"] for t in to_run} == {2, 3, 4, 5} and skipped == {"ok": 2, "failed": 0}
