"""A Dask scheduler that dies mid-campaign (issue 32): a real ``dask scheduler`` process is
SIGKILLed while ``usnet-opt report --executor dask://...`` runs; the command says in one line what
was stored and the command that resumes, and nothing lost with the scheduler is stored as failed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from usnet_opt.campaign import ResultStore, SchedulerLostError, Trial, plan_campaign, run_campaign

needs_posix = pytest.mark.skipif(not Path("/proc/self/stat").exists() or os.name != "posix",
                                 reason="needs POSIX signals, process groups and /proc")
pytestmark = [needs_posix, pytest.mark.timeout(180)]

SLEEPY = "usnet_opt.campaign.examples:sleepy"

#: ``usnet-opt report`` whose profile is replaced by TRIALS_JSON (sleepy trials), so that the
#: campaign is short and the command path is the real one: ``python -c REPORT TRIALS_JSON ARGV...``.
REPORT = textwrap.dedent(
    """
    import json, sys
    import validation.experiments as experiments
    from usnet_opt.campaign import Trial

    spec = json.loads(sys.argv[1])
    experiments.campaign_trials = lambda profile, only=None, methods=None: [
        Trial("sleepy", t["parameters"], t["seed"]) for t in spec]
    experiments.trial_registry = lambda: {"sleepy": "usnet_opt.campaign.examples:sleepy"}
    from usnet_opt.cli import main

    if __name__ == "__main__":
        sys.exit(main(sys.argv[2:]))
    """
)


def _trials(count, first_fast=3, sleep_s=2.0):
    return [Trial("sleepy", {"x": x, "sleep_s": 0.0 if x < first_fast else sleep_s}, seed=x) for x in range(count)]


def _cluster(procs, folder):
    """A scheduler and two workers of this test's own, since the test kills the scheduler."""
    folder.mkdir()
    return procs.start_cluster(folder)


def test_a_killed_scheduler_is_one_line_with_what_was_stored_and_the_command(tmp_path, procs):
    trials = _trials(24)
    spec = json.dumps([{"parameters": t.parameters, "seed": t.seed} for t in trials])
    out, store = tmp_path / "report", tmp_path / "report" / "results.sqlite"
    cluster = _cluster(procs, tmp_path / "first")
    try:
        argv = ["report", "--executor", cluster.address.replace("tcp://", "dask://"), "--out", str(out),
                "--no-pdf", "--no-progress"]
        client = subprocess.Popen([sys.executable, "-c", REPORT, spec, *argv], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True, start_new_session=True)
        try:
            procs.wait_for_rows(client, store, 3)
            os.killpg(cluster.processes[0].pid, signal.SIGKILL)  # the scheduler, not its workers
            killed = time.monotonic()
            _, err = client.communicate(timeout=60)
            stopped = time.monotonic() - killed
        finally:
            procs.kill_group(client)
    finally:
        cluster.close()
    stored = procs.count_rows(store)
    print(f"scheduler SIGKILL: exit {client.returncode} {stopped:.2f} s later, {stored} stored; stderr {err!r}")
    assert client.returncode == 2
    assert "Traceback" not in err and err.count("\n") == 1, err
    assert err.startswith("usnet-opt report: error: The Dask scheduler at 'tcp://127.0.0.1:")
    assert "stopped answering mid-campaign" in err and "Restart the scheduler and its workers" in err
    assert f"{stored} trial(s) of this run were stored in {str(store)!r}; {len(trials) - stored} were not run" in err
    assert f"The command: usnet-opt report --executor {argv[2]} --out {out} --no-pdf --no-progress" in err
    with ResultStore(store) as result_store:
        # Nothing lost with the scheduler is stored as failed: the command run again runs exactly the rest.
        assert result_store.summary()["failed"] == 0 and len(result_store) == stored
        _, to_run, skipped = plan_campaign(trials, result_store)
    assert len(to_run) == len(trials) - stored and skipped == {"ok": stored, "failed": 0}


def test_the_executor_stops_at_once_when_its_scheduler_dies(tmp_path, procs):
    """Before, the client waited for ever on futures submitted after the loss (or died with ClosedClientError)."""
    import threading

    trials = _trials(30)
    store = tmp_path / "r.sqlite"
    cluster = _cluster(procs, tmp_path / "cluster")
    outcome = {}

    def campaign():
        try:
            run_campaign(trials, SLEEPY, store, executor=cluster.address, progress=False)
        except BaseException as exc:  # reported by the main thread
            outcome["error"] = exc

    thread = threading.Thread(target=campaign, daemon=True)
    try:
        thread.start()
        procs.wait_for_rows(None, store, 3)
        os.killpg(cluster.processes[0].pid, signal.SIGKILL)
        thread.join(timeout=60)
    finally:
        cluster.close()
    assert not thread.is_alive(), "the campaign hung after its scheduler died"
    error = outcome.get("error")
    assert isinstance(error, SchedulerLostError), error
    assert error.address == cluster.address and error.n_stored == procs.count_rows(store) >= 3
    assert error.n_stored + error.n_not_stored == len(trials) and error.store_path == store
