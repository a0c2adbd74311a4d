"""The Dask executor: trials on a ``distributed`` cluster, an existing one or a LocalCluster.

:class:`DaskExecutor` submits to a ``distributed`` scheduler: an existing one
(``"dask://HOST:PORT"``, e.g. ``dask scheduler`` and ``dask worker`` processes on other hosts,
read by :func:`parse_dask_address`) or a :class:`distributed.LocalCluster` it starts and stops
(``"dask-local"``). Outcomes come back to the calling process, which alone writes the store.
A Dask future cancelled or lost on the cluster is not stored, and reported at the end; a lost
scheduler raises :class:`~usnet_opt.campaign.executors.base.SchedulerLostError`. Those trials run
again when the campaign is resumed.
"""

from __future__ import annotations

import logging
import os
import signal
import time
import traceback as traceback_module
import uuid
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager, nullcontext
from typing import Any

from usnet_opt.campaign.executors.base import (
    ExecutorError,
    ExecutorUnavailableError,
    SchedulerLostError,
    Task,
    TrialExecutor,
    default_workers,
)
from usnet_opt.campaign.executors.trial_execution import (
    _THREAD_VARIABLES,
    _failed_outcome,
    execute_trial,
    limit_threads,
    resolve_function,
)
from usnet_opt.campaign.interrupts import shielded_from_sigint
from usnet_opt.errors import InvalidParameterError, argument_message, parameter_message

__all__ = ["DASK_INSTALL_HINT", "DaskExecutor", "parse_dask_address", "execute_trial_on_worker"]

DASK_INSTALL_HINT = "pip install 'usnet-opt[dask]'"


def _import_distributed() -> Any:
    try:
        import distributed
    except ImportError as exc:
        raise ExecutorUnavailableError(
            "The Dask executor needs the 'distributed' package, which is not installed. "
            f"Install it with: {DASK_INSTALL_HINT}"
        ) from exc
    return distributed


def parse_dask_address(address: Any, *, parameter: str = "executor", owner: str = "run_campaign") -> str:
    """Return the scheduler address ``"tcp://HOST:PORT"`` of ``"dask://HOST:PORT"`` (or ``tcp://``).

    Parameters
    ----------
    address : str
        ``"dask://HOST:PORT"`` or ``"tcp://HOST:PORT"``; HOST is a name, an IPv4 address or a
        bracketed IPv6 address, PORT an integer in [1, 65535].
    parameter, owner : str, optional
        How to name the value in the error message (the CLI passes ``"--executor"`` and
        ``"usnet-opt report"``).

    Returns
    -------
    str
        ``"tcp://HOST:PORT"``, what :class:`distributed.Client` takes.

    Raises
    ------
    InvalidParameterError
        If ``address`` is not of that form.

    Examples
    --------
    >>> parse_dask_address("dask://10.0.0.5:8786")
    'tcp://10.0.0.5:8786'
    >>> parse_dask_address("dask://10.0.0.5")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    usnet_opt.errors.InvalidParameterError: The 'executor' parameter of run_campaign must be ... Got 'dask://10.0.0.5' instead: it has no ':PORT'.
    """
    expected = "'dask://HOST:PORT' (or 'tcp://HOST:PORT'), the address of a running Dask scheduler"

    def refuse(because: str) -> InvalidParameterError:
        return InvalidParameterError(argument_message(parameter, owner, expected, address, because=because))

    if not isinstance(address, str) or "://" not in address:
        raise refuse("it has no 'dask://' scheme")
    scheme, rest = address.split("://", 1)
    if scheme not in ("dask", "tcp"):
        raise refuse(f"the scheme {scheme!r} is not 'dask' or 'tcp'")
    host, colon, port = rest.rpartition(":")
    if not colon or not port:
        raise refuse("it has no ':PORT'")
    if not port.isdigit() or not 1 <= int(port) <= 65535:
        raise refuse(f"the port {port!r} is not an integer in [1, 65535]")
    bracketed = host.startswith("[") and host.endswith("]") and len(host) > 2
    if not host or "/" in host or ("[" in host or "]" in host or ":" in host) and not bracketed:
        raise refuse(f"the host {host!r} is not a host name, an IPv4 address or a bracketed IPv6 address")
    return f"tcp://{host}:{int(port)}"


def execute_trial_on_worker(function: str, payload: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`execute_trial` on a Dask worker: the trial's module imported and threads capped first.

    Parameters
    ----------
    function : str
        ``"module:function"`` of the trial function.
    payload : Mapping[str, object]
        As :func:`execute_trial` takes it.

    Returns
    -------
    dict
        The outcome (see :func:`execute_trial`).
    """
    limit_threads()
    try:
        resolve_function(function)  # imports torch etc. if the trial needs them, so the cap below holds
    except InvalidParameterError:
        pass  # execute_trial reports it as this trial's failure
    limit_threads()
    return execute_trial(function, payload)


def _installed_version() -> str | None:
    """This process's installed usnet-opt distribution version (what a worker's must equal)."""
    from importlib import metadata

    try:
        return metadata.version("usnet-opt")
    except metadata.PackageNotFoundError:
        return None


def _worker_versions(client: Any) -> dict[str, Any]:
    """Worker address -> its usnet-opt version, or the exception raised looking it up."""
    from importlib import metadata

    # metadata.version pickles by reference to the standard library, so it runs on a worker that
    # lacks usnet-opt (the case this check exists for) and reports PackageNotFoundError.
    return client.run(metadata.version, "usnet-opt", on_error="return")


@contextmanager
def _quiet_distributed_logs() -> Iterator[None]:
    """Silence distributed's warnings while a cluster is torn down after an interruption or error.

    Stopping workers that are mid-trial makes distributed log one warning or traceback per
    worker and comm; they say nothing the user needs after Ctrl-C.
    """
    # distributed sets levels of its own on some children ("distributed.client"): silence them too.
    families = ("distributed", "tornado", "asyncio")
    names = [name for name in list(logging.root.manager.loggerDict) if name.split(".")[0] in families]
    loggers = [logging.getLogger(name) for name in {*families, *names}]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels):
            logger.setLevel(level)


class DaskExecutor(TrialExecutor):
    """Run trials on a Dask ``distributed`` cluster.

    Parameters
    ----------
    address : str or None
        Scheduler address (``"dask://HOST:PORT"`` or ``"tcp://HOST:PORT"``) of an existing
        cluster; None starts a :class:`distributed.LocalCluster` with ``workers`` worker
        processes of one thread each and closes it afterwards.
    workers : int, optional
        Number of workers of the local cluster (ignored with an address).
    connect_timeout_s : float, optional
        How long to wait for the scheduler at ``address`` to answer, and then for it to have
        at least one worker.

    Raises
    ------
    InvalidParameterError
        If ``address`` is not of the form above.
    ExecutorUnavailableError
        If ``distributed`` is not installed (with the install hint).
    ExecutorError
        At :meth:`run`: no scheduler answers at ``address``, it has no worker, a worker lacks
        usnet-opt or has another version of it, or trials did not come back (see :meth:`run`).

    Notes
    -----
    Results travel back to this process, which alone writes the store: workers need the package
    installed, not a shared filesystem. A worker that dies mid-trial is replaced by Dask, which
    runs its trials again elsewhere; a trial that kills ``distributed.scheduler.allowed-failures``
    + 1 workers (default 4) is stored as failed (``KilledWorker``). The LocalCluster's workers
    ignore Ctrl-C (:mod:`usnet_opt.campaign.dask_worker`); on Ctrl-C this process cancels the
    pending trials, kills the LocalCluster's workers and closes it within seconds. Trials already
    running on an external cluster cannot be stopped from here: they finish on their workers and
    their results are dropped.
    """

    name = "dask"

    def __init__(
        self, address: str | None = None, *, workers: int | None = None, connect_timeout_s: float = 10.0
    ) -> None:
        if address is not None:
            address = parse_dask_address(address, parameter="address", owner="DaskExecutor")
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
            raise InvalidParameterError(parameter_message("workers", "DaskExecutor", "an integer >= 1", workers))
        if isinstance(connect_timeout_s, bool) or not isinstance(connect_timeout_s, (int, float)) or not connect_timeout_s > 0:
            raise InvalidParameterError(
                parameter_message("connect_timeout_s", "DaskExecutor", "a number of seconds > 0", connect_timeout_s)
            )
        _import_distributed()  # fail at use, with the install hint, before any store is touched
        self.address = address
        self.workers = workers
        self.connect_timeout_s = float(connect_timeout_s)

    def __repr__(self) -> str:
        where = self.address if self.address is not None else f"LocalCluster(n_workers={self.workers})"
        return f"DaskExecutor({where})"

    def _start_local_cluster(self, distributed: Any, n_tasks: int) -> tuple[Any, Any]:
        cluster = distributed.LocalCluster(
            n_workers=min(self.workers or default_workers(), n_tasks),
            processes=True,
            threads_per_worker=1,
            dashboard_address=None,
            silence_logs=logging.ERROR,
            # The workers ignore Ctrl-C and cap their threads (see dask_worker's docstring); env
            # reaches them before any library loads.
            preload=["usnet_opt.campaign.dask_worker"],
            env={**{variable: os.environ.get(variable, "1") for variable in _THREAD_VARIABLES},
                 "USNET_OPT_SOLVER_PROCESSES": os.environ.get("USNET_OPT_SOLVER_PROCESSES", "1")},
        )
        try:
            return cluster, distributed.Client(cluster)
        except BaseException:
            with _quiet_distributed_logs():
                cluster.close(timeout=10)
            raise

    def _connect(self, distributed: Any) -> Any:
        address = self.address
        try:
            client = distributed.Client(address, timeout=self.connect_timeout_s)
        except (OSError, TimeoutError) as exc:
            raise ExecutorError(
                f"No Dask scheduler answers at {address!r} within {self.connect_timeout_s:g} s "
                f"({type(exc).__name__}: {exc}). Start one with `dask scheduler` on that host, and check the "
                f"address (the scheduler prints it as 'Scheduler at: tcp://HOST:PORT') and the firewall."
            ) from exc
        try:
            try:
                client.wait_for_workers(1, timeout=self.connect_timeout_s)
            except TimeoutError as exc:
                raise ExecutorError(
                    f"The Dask scheduler at {address!r} has no worker (waited {self.connect_timeout_s:g} s). "
                    f"Start workers with: dask worker {address} --nthreads 1"
                ) from exc
            expected = _installed_version()
            problems = []
            for worker, version in sorted(_worker_versions(client).items()):
                if isinstance(version, BaseException):
                    problems.append(f"{worker} has no usnet-opt installed ({type(version).__name__})")
                elif expected is not None and version != expected:
                    problems.append(f"{worker} has usnet-opt {version}, this client {expected}")
            if problems:
                raise ExecutorError(
                    f"The workers of the Dask scheduler at {address!r} cannot run this campaign: "
                    + "; ".join(problems)
                    + ". Install the same usnet-opt on every worker (pip install -c constraints.txt -e \".[dask]\" "
                    "from the same checkout, or the same wheel)."
                )
        except BaseException:
            client.close(timeout=10)
            raise
        return client

    def run(self, tasks: Sequence[Task]) -> Iterator[dict[str, Any]]:
        """Evaluate the tasks on the cluster (see :meth:`TrialExecutor.run`).

        Outcomes are yielded as trials finish. A trial whose future ends without a result of
        its own (cancelled on the cluster, lost with the scheduler, an error in the worker's
        environment such as a module it cannot import) is not yielded, hence not stored: it runs
        again when the campaign is resumed. Once every other trial is done, :class:`ExecutorError`
        says how many there were and why.

        Raises
        ------
        ExecutorError
            If the cluster cannot be reached or used, or some trials did not come back.
        """
        distributed = _import_distributed()
        if not tasks:
            return
        cluster = None
        client = None
        futures: dict[Any, str] = {}
        finished = False
        try:
            if self.address is None:
                cluster, client = self._start_local_cluster(distributed, len(tasks))
            else:
                client = self._connect(distributed)
            run_id = uuid.uuid4().hex[:8]
            queue = iter(tasks)

            def submit_next() -> Any:
                # A campaign's task is claimed in the store here, as it is submitted.
                function, payload = next(queue)  # StopIteration: every task is submitted
                future = client.submit(
                    execute_trial_on_worker, function, dict(payload), pure=False,
                    key=f"usnet-trial-{payload['key'][:16]}-{run_id}",
                )
                futures[future] = payload["key"]
                return future

            # A bounded window of submitted trials, not the whole campaign (20,000 paper trials):
            # the scheduler holds a few per worker, and Ctrl-C has few futures to cancel, so it
            # stops in seconds. The window follows the cluster's size as workers come and go.
            completed = distributed.as_completed()
            window, checked = _window(client), time.monotonic()
            for _ in range(window):
                try:
                    completed.add(submit_next())
                except StopIteration:
                    break
            lost: list[str] = []
            for future in _finished(completed, client, self.address or "the LocalCluster"):
                key = futures.pop(future)
                if time.monotonic() - checked > 5.0:
                    window, checked = _window(client), time.monotonic()
                # Refill before yielding, so the workers stay busy while the runner writes the store.
                while len(futures) < window:
                    try:
                        completed.add(submit_next())
                    except StopIteration:
                        break
                outcome, reason = _dask_outcome(distributed, future, key)
                if outcome is not None:
                    yield outcome
                else:
                    lost.append(reason)
            finished = True
            if lost:
                raise ExecutorError(
                    f"{len(lost)} trial(s) did not come back from the Dask cluster and were not stored "
                    f"(first reason: {lost[0]}); the others are stored. Run the campaign again to run them."
                )
        finally:
            with shielded_from_sigint(), _quiet_distributed_logs() if not finished else nullcontext():
                _stop_dask(client, cluster, [future for future in futures if not future.done()], fast=not finished)


def _scheduler_lost(client: Any) -> bool:
    """True once the client has lost its scheduler: it then cancels every future (distributed's
    ``Client._reconnect``), and a task submitted meanwhile waits for ever, or raises once it closes."""
    return client.status != "running"


def _finished(completed: Any, client: Any, address: str) -> Iterator[Any]:
    """The futures of ``completed`` as they finish; :class:`SchedulerLostError` once the scheduler is lost.

    distributed's own iterator waits for ever when the scheduler dies: the futures submitted
    after the loss never finish.
    """
    while not completed.is_empty():
        if _scheduler_lost(client):
            raise SchedulerLostError(address)
        batch = completed.next_batch(block=False)
        if not batch:
            time.sleep(0.05)
        for future in batch:
            # Futures the loss cancelled hold no result: they are not the trials' outcomes.
            if _scheduler_lost(client):
                raise SchedulerLostError(address)
            yield future


def _window(client: Any) -> int:
    """How many trials to keep submitted: four per worker thread, at least 16."""
    try:
        threads = sum(client.nthreads().values())
    except Exception:  # noqa: BLE001 - the scheduler is busy or gone: keep a modest window
        threads = 4
    return max(16, 4 * threads)


def _dask_outcome(distributed: Any, future: Any, key: str) -> tuple[dict[str, Any] | None, str]:
    """The outcome a finished Dask future gives the store, or (None, why) when it gives none.

    Only what the trial itself did is stored: its own outcome (execute_trial never raises for a
    trial's error), or ``KilledWorker`` (the trial killed worker after worker). A cancelled future,
    a lost connection, or an error outside the trial (the worker cannot import the trial's module
    or unpickle the task) says nothing about the trial; storing it as failed would make the next
    run skip a trial that never ran.
    """
    status = future.status
    if status == "finished":
        try:
            return future.result(), ""
        except Exception as exc:  # noqa: BLE001 - lost between finish and fetch; KeyboardInterrupt propagates
            return None, f"its result could not be fetched ({type(exc).__name__}: {exc})"
    if status == "error":
        try:
            exc = future.exception()
            tb = future.traceback()
        except Exception as fetch_error:  # noqa: BLE001 - KeyboardInterrupt propagates
            return None, f"its error could not be fetched ({type(fetch_error).__name__}: {fetch_error})"
        killed_worker = getattr(getattr(distributed, "scheduler", None), "KilledWorker", None)
        if killed_worker is not None and isinstance(exc, killed_worker):
            text = "".join(traceback_module.format_tb(tb)) if tb is not None else None
            return _failed_outcome(key, exc, text), ""
        return None, f"{type(exc).__name__}: {exc}"
    return None, f"its future was {status} on the cluster"


def _stop_dask(client: Any, cluster: Any, pending: list[Any], *, fast: bool) -> None:
    """Cancel ``pending`` futures and close the client and, if ours, the LocalCluster.

    ``fast`` (an interruption or an error): kill the LocalCluster's worker processes first, since
    a graceful close waits for running trials, which can take minutes each.
    """
    if client is not None:
        try:
            if pending:
                client.cancel(pending, force=True)
        except Exception:  # noqa: BLE001 - the scheduler may be gone already
            pass
    if cluster is not None and fast:
        for nanny in list(getattr(cluster, "workers", {}).values()):
            process = getattr(getattr(nanny, "process", None), "pid", None)
            if process:
                try:
                    os.kill(process, signal.SIGKILL)
                except (ProcessLookupError, PermissionError):
                    pass
    if client is not None:
        try:
            client.close(timeout=10)
        except Exception:  # noqa: BLE001 - closing a client whose scheduler died
            pass
    if cluster is not None:
        try:
            cluster.close(timeout=10)
        except Exception:  # noqa: BLE001
            pass


