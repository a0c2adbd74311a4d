"""Fixtures of the campaign tests: real Dask schedulers and workers, and campaign clients, as subprocesses.

Every process is started in a session of its own (``start_new_session``), so that a test can
signal a whole process tree (a worker and its nanny, a client and its LocalCluster) the way a
terminal does, and every finalizer kills those process groups: no test can leave a process
behind or hang on one (each wait has a time limit).
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

DASK = str(Path(sys.executable).with_name("dask"))

#: A trial that sleeps this long is never awaited by a test: only a campaign that stops it ends,
#: so that a client exits at all shows that its running trials were stopped.
HOUR_S = 3600.0
#: How long a test waits for an event that must come (a process ends, rows appear, workers go):
#: a guard against a hang, far below HOUR_S, never a measure of speed.
HANG_GUARD_S = 120.0

#: A campaign client: ``python -c CLIENT STORE EXECUTOR WORKERS TRIALS_JSON``. It behaves like the
#: CLI on Ctrl-C: it prints the runner's message and exits 130. SIGINT gets Python's handler
#: explicitly, because a test runner started as a background job passes SIGINT on as ignored.
CLIENT = textwrap.dedent(
    """
    import json, signal, sys
    signal.signal(signal.SIGINT, signal.default_int_handler)
    from usnet_opt.campaign import CampaignInterrupted, Trial, run_campaign

    if __name__ == "__main__":
        store, executor, workers, spec = sys.argv[1], sys.argv[2], int(sys.argv[3]), json.loads(sys.argv[4])
        trials = [Trial(t["experiment"], t["parameters"], t["seed"]) for t in spec["trials"]]
        try:
            result = run_campaign(trials, spec["function"], store, executor=executor, workers=workers, progress=False)
        except CampaignInterrupted as stop:
            print(f"campaign: {stop}", file=sys.stderr, flush=True)
            sys.exit(130)
        print(json.dumps(result.to_dict()), flush=True)
    """
)


def start_client(store, executor, trials, function, *, workers=2):
    """Start a campaign client in a new session; returns the Popen (text pipes)."""
    spec = {"function": function, "trials": [{"experiment": t.experiment, "parameters": t.parameters, "seed": t.seed}
                                             for t in trials]}
    return subprocess.Popen(
        [sys.executable, "-c", CLIENT, str(store), executor, str(workers), json.dumps(spec)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )


def count_rows(path, where=""):
    """Rows of the store's trials table (0 while the store does not exist yet)."""
    try:
        connection = sqlite3.connect(path, timeout=5)
        try:
            return connection.execute(f"SELECT COUNT(*) FROM trials {where}").fetchone()[0]
        finally:
            connection.close()
    except sqlite3.OperationalError:  # not created yet
        return 0


def wait_for_rows(process, path, count, timeout=HANG_GUARD_S):
    """Wait until the store holds ``count`` rows; fail if the client ends first or time runs out."""
    deadline = time.monotonic() + timeout
    while count_rows(path) < count:
        if process is not None and process.poll() is not None:
            raise AssertionError(f"campaign ended early: {process.communicate()}")
        if time.monotonic() > deadline:
            raise AssertionError(f"campaign made no progress in {timeout} s ({count_rows(path)} rows)")
        time.sleep(0.02)


def live_group_members(pgid):
    """PIDs of non-zombie processes in process group ``pgid`` (Linux /proc)."""
    members = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            members.append(int(entry.name))
    return members


def wait_group_gone(pgid, timeout=HANG_GUARD_S):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not live_group_members(pgid):
            return True
        time.sleep(0.05)
    return False


def kill_group(process):
    """SIGKILL the process group of ``process`` (idempotent) and reap it."""
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    try:
        process.communicate(timeout=10)
    except (subprocess.TimeoutExpired, ValueError):
        pass


needs_posix = pytest.mark.skipif(not Path("/proc/self/stat").exists() or os.name != "posix",
                                 reason="needs POSIX signals, process groups and /proc")


class DaskProcesses:
    """A Dask scheduler and workers as subprocesses on 127.0.0.1 (``dask scheduler``, ``dask worker``)."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.processes: list[subprocess.Popen] = []
        self.workers: dict[str, subprocess.Popen] = {}
        self.address: str | None = None

    def _start(self, argv, log_name):
        log = open(self.folder / log_name, "w")
        process = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, start_new_session=True, cwd=self.folder)
        log.close()
        self.processes.append(process)
        return process

    def start_scheduler(self, timeout=60.0) -> str:
        """Start ``dask scheduler`` on a free port; return its ``tcp://127.0.0.1:PORT``."""
        scheduler_file = self.folder / "scheduler.json"
        process = self._start([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(scheduler_file)], "scheduler.log")
        deadline = time.monotonic() + timeout
        while True:
            if scheduler_file.is_file():
                try:
                    self.address = json.loads(scheduler_file.read_text())["address"]
                    return self.address
                except (ValueError, KeyError):  # half written
                    pass
            if process.poll() is not None or time.monotonic() > deadline:
                raise AssertionError(f"dask scheduler did not start: {(self.folder / 'scheduler.log').read_text()}")
            time.sleep(0.05)

    def start_worker(self, name: str) -> subprocess.Popen:
        """Start ``dask worker ADDRESS --nthreads 1`` (with its nanny) named ``name``."""
        process = self._start([DASK, "worker", self.address, "--nthreads", "1", "--no-dashboard", "--name", name,
                               "--local-directory", str(self.folder / f"{name}-scratch")], f"{name}.log")
        self.workers[name] = process
        return process

    def client(self):
        import distributed

        return distributed.Client(self.address, timeout=30)

    def wait_for_workers(self, count: int, timeout=90.0) -> None:
        with self.client() as client:
            client.wait_for_workers(count, timeout=timeout)

    def worker_addresses(self) -> dict[str, str]:
        """Worker name -> its address, as the scheduler knows them."""
        with self.client() as client:
            return {info["name"]: address for address, info in client.scheduler_info()["workers"].items()}

    def close(self) -> None:
        """SIGKILL every process group started (tests need no graceful shutdown) and reap them."""
        for process in reversed(self.processes):
            kill_group(process)


def start_cluster(folder: Path) -> DaskProcesses:
    """A real scheduler and two single-threaded workers in ``folder`` (the caller closes them)."""
    pytest.importorskip("distributed")
    if not os.path.exists(DASK):
        pytest.skip("the dask command is not installed next to this Python")
    cluster = DaskProcesses(folder)
    try:
        cluster.start_scheduler()
        cluster.start_worker("w1")
        cluster.start_worker("w2")
        cluster.wait_for_workers(2)
    except BaseException:
        cluster.close()
        raise
    return cluster


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """A real scheduler and two single-threaded workers, shared by a test module (torn down after it)."""
    cluster = start_cluster(tmp_path_factory.mktemp("dask-cluster"))
    yield cluster
    cluster.close()


@pytest.fixture
def dask_address(dask_cluster):
    """The shared cluster's address as the report takes it (``dask://127.0.0.1:PORT``)."""
    return dask_cluster.address.replace("tcp://", "dask://")


@pytest.fixture(scope="session")
def procs():
    """The helpers above for test modules (which cannot import this conftest under importlib mode)."""
    import types

    return types.SimpleNamespace(
        start_client=start_client, count_rows=count_rows, wait_for_rows=wait_for_rows,
        live_group_members=live_group_members, wait_group_gone=wait_group_gone, kill_group=kill_group,
        DaskProcesses=DaskProcesses, start_cluster=start_cluster,
    )
