"""Leases on trials, so that concurrent campaign runs on one store never compute a trial twice.

A run *claims* a trial just before it submits it to its executor: in one SQLite transaction
(``BEGIN IMMEDIATE``, so the claims of two runs are serialised) the store checks that the trial
is not stored yet and that no live run leases it, and inserts a row in its ``leases`` table
(:meth:`usnet_opt.campaign.store.ResultStore.claim`). The lease is released in the transaction
that stores the trial's outcome, and every lease a run still holds is released when it stops:
at its end, on Ctrl-C, on an executor error.

A run that is SIGKILLed releases nothing, so its leases must die with it. A lease is dead when
its run's process is gone, *or* when its run's heartbeat is older than the lease's duration:

* **process gone** (the test that usually decides): each run records its host name, its pid
  namespace and its pid (:class:`RunOwner`). A lease whose run was on this host and in this pid
  namespace, and whose pid no longer exists or is a zombie, is dead at once. SQLite's WAL mode
  (which the store requires) needs shared memory, hence a local disk, so in practice every run
  on a store is on one host: a killed run's trials are taken over as soon as another run looks.
* **heartbeat expired** (the backstop): a thread renews the run's lease every
  :attr:`LeasePolicy.heartbeat_s` seconds until ``now + duration_s``. It covers what a pid
  cannot tell: a pid reused by another process, a run in another container sharing the file,
  a run suspended with Ctrl-Z, and systems without a pid test (Windows, where ``os.kill``
  would terminate the process it asks about).

The duration is long (300 s by default) because an expired lease of a *live* run is taken over:
in-process trials (``workers=1``) can hold the GIL for minutes inside a solver (SCIP's
``optimize``), starving the heartbeat thread. A lease wrongly taken over costs one duplicate
computation, never a wrong or duplicated record (the store keys trials and never overwrites an
ok record); a lease of a killed run on the same host costs no waiting at all.

What a run does with trials another run holds: it first runs every trial it can claim, then
waits (polling every :attr:`LeasePolicy.poll_s` seconds) until each held trial is stored by its
holder -- counted as *computed elsewhere* and read from the store like any stored trial -- or
its lease is released or dead, and then claims and runs it itself. So both runs end with every
trial of their campaign in the store, and each trial is computed once. (One exception: trials
running on an external Dask cluster when their run is stopped finish there, unseen; their
leases are released with the run's, so another run may compute them again.)
"""

from __future__ import annotations

import os
import socket
import sqlite3
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from usnet_opt._validation import check_positive
from usnet_opt.errors import DataFileError, InvalidParameterError, parameter_message

if TYPE_CHECKING:  # pragma: no cover - typing only
    from usnet_opt.campaign.executors import TrialExecutor
    from usnet_opt.campaign.progress import CampaignProgress
    from usnet_opt.campaign.store import ResultStore

__all__ = ["RunOwner", "LeasePolicy", "Claims", "LeasedTasks"]

#: How many not yet examined trials one claim transaction may look at to find one it can claim.
_CLAIM_BATCH = 64


def _pid_namespace() -> str | None:
    """This process's pid namespace: the ``/proc/self/ns/pid`` link on Linux, ``"global"`` on
    other POSIX systems (they have none), None where pids cannot be tested (Windows)."""
    if os.name != "posix":
        return None
    try:
        return os.readlink("/proc/self/ns/pid")
    except OSError:
        return None if Path("/proc/self").exists() else "global"


def _is_zombie(pid: int) -> bool:
    """True when ``pid`` has exited but was not reaped yet (Linux ``/proc``; False elsewhere)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state in ("Z", "X")


@dataclass(frozen=True)
class RunOwner:
    """The process that runs a campaign: where its pid can be tested, and its pid.

    Parameters
    ----------
    hostname : str
        :func:`socket.gethostname` of the process.
    pid : int
        Its process id.
    pid_namespace : str or None
        Its pid namespace (see :meth:`current`); None where its pid cannot be tested.

    Examples
    --------
    >>> RunOwner.current().is_gone()
    False
    >>> RunOwner("another-host", 1, None).is_gone()  # cannot tell: only the heartbeat can
    False
    """

    hostname: str
    pid: int
    pid_namespace: str | None

    @classmethod
    def current(cls) -> RunOwner:
        """The calling process."""
        return cls(socket.gethostname(), os.getpid(), _pid_namespace())

    def is_gone(self) -> bool:
        """True when this process is known to have exited: same host and pid namespace as the
        caller, and its pid does not exist or is a zombie. False when alive or when it cannot be
        told (another host or namespace, no pid test on this system): the lease then lives until
        its heartbeat expires."""
        here = RunOwner.current()
        if (self.pid_namespace is None or self.pid_namespace != here.pid_namespace
                or self.hostname != here.hostname or self.pid <= 0):
            return False  # pid 0 or negative would signal a whole process group
        try:
            os.kill(self.pid, 0)
        except ProcessLookupError:
            return True
        except (PermissionError, OverflowError):  # another user's process, or not a pid here
            return False
        return _is_zombie(self.pid)


@dataclass(frozen=True)
class LeasePolicy:
    """How long leases last, how often they are renewed, how often a waiting run looks again.

    Parameters
    ----------
    duration_s : float, optional
        A run's leases die this long after its last heartbeat (default 300 s; see the module
        docstring for why it is long).
    heartbeat_s : float, optional
        Interval of the heartbeat that renews the run's leases (default 15 s); less than
        ``duration_s``.
    poll_s : float, optional
        While a run waits for trials another run holds, how often it looks (default 1 s).
    clock : callable, optional
        Seconds since the epoch, shared by every run on the store (default :func:`time.time`);
        tests pass a fake clock.
    sleep : callable, optional
        Sleeps between looks while waiting (default :func:`time.sleep`); tests pass a fake one.

    Raises
    ------
    InvalidParameterError
        If a duration is not a finite number > 0, ``heartbeat_s >= duration_s``, or ``clock`` or
        ``sleep`` is not callable.

    Examples
    --------
    >>> LeasePolicy(duration_s=60.0, heartbeat_s=5.0).poll_s
    1.0
    """

    duration_s: float = 300.0
    heartbeat_s: float = 15.0
    poll_s: float = 1.0
    clock: Callable[[], float] = field(default=time.time, repr=False)
    sleep: Callable[[float], Any] = field(default=time.sleep, repr=False)

    def __post_init__(self) -> None:
        for name in ("duration_s", "heartbeat_s", "poll_s"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name, "LeasePolicy"))
        if self.heartbeat_s >= self.duration_s:
            raise InvalidParameterError(parameter_message(
                "heartbeat_s", "LeasePolicy", f"less than duration_s ({self.duration_s:g} s)", self.heartbeat_s))
        for name in ("clock", "sleep"):
            if not callable(getattr(self, name)):
                raise InvalidParameterError(parameter_message(name, "LeasePolicy", "a callable", getattr(self, name)))


@dataclass(frozen=True)
class Claims:
    """What one claim transaction found, in the order it examined the trial keys.

    Attributes
    ----------
    claimed : tuple of str
        Keys now leased to the claiming run.
    held : tuple of str
        Keys a live run (another one) leases.
    done : tuple of str
        Keys stored since the claiming run planned them (by another run): not to be run again.
    """

    claimed: tuple[str, ...] = ()
    held: tuple[str, ...] = ()
    done: tuple[str, ...] = ()

    @property
    def examined(self) -> int:
        """How many keys the transaction looked at."""
        return len(self.claimed) + len(self.held) + len(self.done)


class _Heartbeat:
    """A daemon thread renewing one run's leases on a connection of its own until stopped."""

    def __init__(self, path: Path, run_id: int, policy: LeasePolicy) -> None:
        self._path, self._run_id, self._policy = path, run_id, policy
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, name=f"usnet-lease-heartbeat-{run_id}", daemon=True)
        self._thread.start()

    def _beat(self) -> None:
        from usnet_opt.campaign.store import ResultStore

        store = None
        try:
            while not self._stop.wait(self._policy.heartbeat_s):
                try:
                    if store is None:  # SQLite connections belong to the thread that opens them
                        store = ResultStore(self._path)
                    store.renew_leases(self._run_id, now=self._policy.clock(), duration_s=self._policy.duration_s)
                except (sqlite3.Error, DataFileError):
                    # A store busy past SQLite's timeout: the next beat tries again, and a lease
                    # lasts many beats. Raising here would only end the heartbeat.
                    pass
        finally:
            if store is not None:
                store.close()

    def stop(self) -> None:
        """Stop beating (waits at most a few seconds for a beat in progress)."""
        self._stop.set()
        self._thread.join(timeout=5.0)


class LeasedTasks:
    """A run's tasks, handed to its executor one claim at a time.

    Executors iterate it as they would a list of tasks (:meth:`TrialExecutor.run`); each task
    is claimed in the store just before the executor gets it, so it submits only trials this
    run leases. Trials another run is computing are set aside, and trials another run stored
    meanwhile are dropped (counted in :attr:`elsewhere`). :meth:`outcomes` runs the executor
    over the claimable trials, then waits for the held ones (see the module docstring).

    Parameters
    ----------
    store : ResultStore
        The store (its connection is used from the calling thread only).
    run_id : int
        The run (:meth:`ResultStore.begin_run`) the leases are for.
    tasks : sequence of (str, Mapping)
        ``(function, payload)`` pairs as :func:`usnet_opt.campaign.executors.execute_trial`
        takes them, distinct by ``payload["key"]``.
    expected_attempts : Mapping[str, int]
        Attempts of each stored trial when the run planned it (a key not stored: 0): a trial
        whose attempts changed since was run by another run meanwhile (a failed trial retried).
    policy : LeasePolicy
    progress : CampaignProgress, optional
        Told of trials computed elsewhere and of how many the run waits for.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from usnet_opt.campaign import InProcessExecutor, ResultStore, Trial
    >>> store = ResultStore(pathlib.Path(tempfile.mkdtemp()) / "r.sqlite")
    >>> trial = Trial("square", {"x": 3}, seed=0)
    >>> task = ("usnet_opt.campaign.examples:square", {"key": trial.key, "parameters": {"x": 3}, "seed": 0})
    >>> leased = LeasedTasks(store, store.begin_run([trial]), [task], expected_attempts={}, policy=LeasePolicy())
    >>> [(outcome["key"] == trial.key, outcome["status"]) for outcome in leased.outcomes(InProcessExecutor())]
    [(True, 'ok')]
    >>> store.leases()  # released when the outcomes end (a campaign stores each one as it comes)
    []
    >>> store.close()
    """

    def __init__(
        self,
        store: ResultStore,
        run_id: int,
        tasks: Sequence[tuple[str, Mapping[str, Any]]],
        *,
        expected_attempts: Mapping[str, int],
        policy: LeasePolicy,
        progress: CampaignProgress | None = None,
    ) -> None:
        self._store, self._run_id, self._policy, self._progress = store, run_id, policy, progress
        self._expected = dict(expected_attempts)
        self._tasks = {payload["key"]: (function, payload) for function, payload in tasks}
        self._unexamined: deque[str] = deque(self._tasks)
        self._ready: deque[str] = deque()  # claimed, not handed to the executor yet
        self._held: dict[str, None] = {}  # ordered set: keys a live run leases
        self.elsewhere: list[str] = []
        self._heartbeat: _Heartbeat | None = None

    def __len__(self) -> int:
        """At most how many tasks the executor may still get (held trials not counted)."""
        return len(self._ready) + len(self._unexamined)

    def __iter__(self) -> Iterator[tuple[str, Mapping[str, Any]]]:
        while self._ready or self._claim_next():
            yield self._tasks[self._ready.popleft()]

    def _claim(self, keys: Sequence[str], *, limit: int | None) -> Claims:
        if self._heartbeat is None:
            self._heartbeat = _Heartbeat(self._store.path, self._run_id, self._policy)
        claims = self._store.claim(self._run_id, keys, expected_attempts=self._expected,
                                   now=self._policy.clock(), duration_s=self._policy.duration_s, limit=limit)
        for key in claims.held:
            self._held[key] = None
        for key in claims.claimed:
            self._held.pop(key, None)
            self._ready.append(key)
        for key in claims.done:
            self._held.pop(key, None)
            self.elsewhere.append(key)
            if self._progress is not None:
                self._progress.computed_elsewhere()
        return claims

    def _claim_next(self) -> bool:
        """Claim the next claimable trial not examined yet; False when none is left."""
        while not self._ready and self._unexamined:
            batch = [self._unexamined[index] for index in range(min(_CLAIM_BATCH, len(self._unexamined)))]
            for _ in range(self._claim(batch, limit=1).examined):
                self._unexamined.popleft()
        return bool(self._ready)

    def _wait(self) -> None:
        """Wait until a held trial can be claimed, or none is held (all stored elsewhere)."""
        while self._held and not self._ready:
            if self._progress is not None:
                self._progress.waiting_for(len(self._held))
            self._policy.sleep(self._policy.poll_s)
            self._claim(list(self._held), limit=None)
        if self._progress is not None:
            self._progress.waiting_for(len(self._held))

    def outcomes(self, executor: TrialExecutor) -> Iterator[dict[str, Any]]:
        """Yield the outcomes of every trial this run claims, in completion order.

        Runs ``executor`` over the claimable trials; when trials are left that another live
        run holds, waits for them and runs (in a new round of the executor) those whose leases
        were released or died. Closing the iterator, or an error, releases every lease the run
        still holds and stops the heartbeat.

        Parameters
        ----------
        executor : TrialExecutor

        Yields
        ------
        dict
            Outcomes as :func:`usnet_opt.campaign.executors.execute_trial` returns them.
        """
        try:
            while True:
                if self._ready or self._claim_next():
                    yield from executor.run(self)
                if not self._held:
                    return
                self._wait()
        finally:
            self.release()

    def release(self) -> None:
        """Stop the heartbeat and release every lease this run still holds (idempotent)."""
        if self._heartbeat is not None:
            self._heartbeat.stop()
            self._heartbeat = None
        self._store.release_leases(self._run_id)
        self._ready.clear()

