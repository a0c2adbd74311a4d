"""Executors that evaluate campaign trials: in-process, local process pool, Dask distributed.

Every executor does the same thing: given ``(function_path, payload)`` tasks, it evaluates
:func:`execute_trial` for each and yields the outcomes (plain dicts) *as they complete*, so the
campaign runner can store each one at once. Trial functions are addressed by an importable
``"module:function"`` string, which spawned workers and Dask workers import themselves; no
closure ever needs pickling.

- :class:`InProcessExecutor` runs trials one by one in the calling process (``workers=1``).
- :class:`LocalProcessExecutor` uses :class:`concurrent.futures.ProcessPoolExecutor` with the
  ``spawn`` start method (``fork`` is unsafe once torch or BLAS threads exist in the parent).
  Workers ignore SIGINT (the parent owns Ctrl-C), cap BLAS/OpenMP threads at one unless the
  environment says otherwise (N workers x N threads would oversubscribe the cores), and exit by
  themselves if the parent dies (``kill -9``) instead of lingering as orphans.
- :class:`DaskExecutor` submits to a ``distributed`` scheduler: an existing one
  (``"dask://HOST:PORT"``, e.g. ``dask scheduler`` and ``dask worker`` processes on other
  hosts) or a :class:`distributed.LocalCluster` it starts and stops (``"dask-local"``).
  Outcomes come back to the calling process, which alone writes the store.

Exceptions raised inside a trial, a non-dict return value, and metrics that cannot be written
as JSON are reported as ``"failed"`` outcomes with the error text and traceback; they never
stop the campaign. What is not the trial's doing is never stored as its failure: Ctrl-C
(``KeyboardInterrupt`` propagates, and workers ignore SIGINT), a local worker process that died
(:class:`ExecutorError`, nothing blamed), a Dask future cancelled or lost on the cluster (not
stored, reported at the end). Those trials run again when the campaign is resumed.
"""

from __future__ import annotations

import abc
import functools
import importlib
import json
import logging
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import traceback as traceback_module
import uuid
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager, nullcontext
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from usnet_opt.campaign.interrupts import shielded_from_sigint
from usnet_opt.errors import InvalidParameterError, UsnetError, argument_message, parameter_message
from usnet_opt.json_ready import to_json_ready

__all__ = [
    "ExecutorUnavailableError",
    "ExecutorError",
    "SchedulerLostError",
    "TrialExecutor",
    "InProcessExecutor",
    "LocalProcessExecutor",
    "DaskExecutor",
    "get_executor",
    "execute_trial",
    "execute_trial_on_worker",
    "limit_threads",
    "parse_dask_address",
    "resolve_function",
    "function_path",
    "default_workers",
    "package_version",
    "git_commit",
    "DASK_INSTALL_HINT",
]

DASK_INSTALL_HINT = "pip install 'usnet-opt[dask]'"

#: Environment variables that cap the thread pools of OpenMP, BLAS and friends in local workers.
_THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)


class ExecutorUnavailableError(UsnetError, ImportError):
    """The package an executor needs (``distributed`` for Dask) is not installed."""


class ExecutorError(UsnetError, RuntimeError):
    """An executor could not start (e.g. no Dask scheduler answers at the given address)."""


class SchedulerLostError(ExecutorError):
    """The Dask scheduler stopped answering mid-campaign; the trials in flight are lost with it.

    :func:`usnet_opt.campaign.run_campaign` raises it with what the store holds and how to
    resume (attributes ``n_stored``, ``n_not_stored``, ``store_path``, set there).

    Parameters
    ----------
    address : str
        The scheduler's address.
    message : str, optional
        The whole message (default: what the executor knows, the address).
    """

    def __init__(self, address: str, message: str | None = None) -> None:
        self.address = address
        self.n_stored: int | None = None
        self.n_not_stored: int | None = None
        self.store_path: Path | None = None
        super().__init__(message or f"The Dask scheduler at {address!r} stopped answering mid-campaign.")


# -- trial functions ----------------------------------------------------------------------------
def resolve_function(path: str) -> Callable[[dict[str, Any], int], Mapping[str, Any]]:
    """Import and return the trial function named by ``"package.module:function"``.

    Parameters
    ----------
    path : str
        ``"module:function"``; the function part may be dotted (``"module:Class.method"``).

    Returns
    -------
    callable
        The trial function (imports are cached per process).

    Raises
    ------
    InvalidParameterError
        If ``path`` is not of the form ``"module:function"``, or does not name a callable.
    """
    if not isinstance(path, str) or path.count(":") != 1 or not all(path.split(":")):
        raise InvalidParameterError(
            parameter_message("function", "resolve_function", "a 'module:function' string", path)
        )
    return _resolve_cached(path)


@functools.lru_cache(maxsize=256)
def _resolve_cached(path: str) -> Callable[[dict[str, Any], int], Mapping[str, Any]]:
    module_name, qualname = path.split(":")
    try:
        target: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise InvalidParameterError(
            f"The trial function {path!r} cannot be imported: module {module_name!r} failed to import ({exc})."
        ) from exc
    for part in qualname.split("."):
        try:
            target = getattr(target, part)
        except AttributeError as exc:
            raise InvalidParameterError(
                f"The trial function {path!r} cannot be imported: {module_name!r} has no attribute {qualname!r}."
            ) from exc
    if not callable(target):
        raise InvalidParameterError(
            f"The trial function {path!r} must be callable. Got a {type(target).__name__} instead."
        )
    return target


def function_path(function: str | Callable[..., Any]) -> str:
    """Return the ``"module:function"`` address of a trial function (a string is checked, kept).

    A callable must be importable by that address (a module-level function), because worker
    processes import it by name; lambdas and nested functions are refused.

    Parameters
    ----------
    function : str or callable
        A ``"module:function"`` string (checked by importing it) or a module-level function.

    Raises
    ------
    InvalidParameterError
        If the function cannot be addressed or imported by name.
    """
    if isinstance(function, str):
        resolve_function(function)
        return function
    if not callable(function):
        raise InvalidParameterError(
            parameter_message(
                "function_or_registry", "run_campaign", "a 'module:function' string, a function or a mapping", function
            )
        )
    module = getattr(function, "__module__", None)
    qualname = getattr(function, "__qualname__", None)
    if not module or not qualname or "<" in qualname:
        raise InvalidParameterError(
            f"The trial function {function!r} must be a module-level function that workers can import "
            f"by 'module:function'. Got {qualname!r} from module {module!r} instead."
        )
    path = f"{module}:{qualname}"
    if module == "__main__" or resolve_function(path) is not function:
        raise InvalidParameterError(
            f"The trial function {function!r} must be importable as {path!r} by worker processes "
            f"(functions defined in __main__ or replaced after definition are not)."
        )
    return path


# -- provenance -------------------------------------------------------------------------------
@functools.lru_cache(maxsize=1)
def package_version() -> str | None:
    """``usnet_opt.__version__`` if defined, else the installed distribution's version, else None."""
    import usnet_opt

    version = getattr(usnet_opt, "__version__", None)
    if version:
        return str(version)
    from importlib import metadata

    try:
        return metadata.version("usnet-opt")
    except Exception:  # noqa: BLE001 - not installed, or broken metadata: provenance is best effort
        return None


@functools.lru_cache(maxsize=1)
def git_commit() -> str | None:
    """The git commit (``git rev-parse HEAD``) of the checkout holding usnet_opt, or None.

    None when git is missing, the package is not in a git checkout, or git does not answer in
    time; provenance is best effort and must never fail a trial.
    """
    # This module's own folder: usnet_opt.__file__ is None when usnet_opt is (mis)resolved as
    # a namespace package, e.g. shadowed by a tests/usnet_opt folder on sys.path.
    folder = Path(__file__).resolve().parent
    try:
        completed = subprocess.run(
            ["git", "-C", str(folder), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    commit = completed.stdout.strip()
    if completed.returncode != 0 or len(commit) < 7:
        return None
    return commit


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def execute_trial(function: str, payload: Mapping[str, Any]) -> dict[str, Any]:
    """Evaluate one trial and return its outcome; never raises for a failing trial.

    This is what every executor runs (in a worker process, a Dask worker, or in-process).

    Parameters
    ----------
    function : str
        ``"module:function"`` of the trial function ``f(parameters: dict, seed: int) -> dict``.
    payload : Mapping[str, object]
        ``{"key": str, "parameters": dict, "seed": int}``; the function receives a fresh copy
        of the parameters, so a function that mutates them cannot affect other trials.

    Returns
    -------
    dict
        ``key``, ``status`` (``"ok"`` / ``"failed"``), ``metrics_json`` (JSON text of the
        returned metrics, ok only), ``error`` and ``traceback`` (failed only), ``wall_time_s``,
        ``started_at``, ``finished_at`` (UTC ISO 8601), ``hostname``, ``package_version`` and
        ``git_commit``.
    """
    started_at = _now()
    start = time.perf_counter()
    outcome: dict[str, Any] = {"key": payload["key"], "status": "failed", "metrics_json": None,
                               "error": None, "traceback": None}
    try:
        trial_function = resolve_function(function)
        parameters = json.loads(json.dumps(payload["parameters"]))
        metrics = trial_function(parameters, int(payload["seed"]))
        if not isinstance(metrics, Mapping):
            raise TypeError(
                f"The trial function {function!r} must return a dict of metrics. "
                f"Got a {type(metrics).__name__} instead."
            )
        # Metrics are serialised here, in the worker, so unserialisable metrics fail this trial
        # (with a traceback pointing at it) rather than the parent process.
        outcome["metrics_json"] = json.dumps(to_json_ready(dict(metrics)), sort_keys=True)
        outcome["status"] = "ok"
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - a failing trial is data, not a crash
        outcome["error"] = f"{type(exc).__name__}: {exc}"
        outcome["traceback"] = traceback_module.format_exc()
    outcome["wall_time_s"] = time.perf_counter() - start
    outcome["started_at"] = started_at
    outcome["finished_at"] = _now()
    outcome["hostname"] = socket.gethostname()
    outcome["package_version"] = package_version()
    outcome["git_commit"] = git_commit()
    return outcome


def _failed_outcome(key: str, error: BaseException | str, tb: str | None = None) -> dict[str, Any]:
    """Outcome of a trial whose execution failed outside the trial function (dead worker...)."""
    text = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
    if tb is None and isinstance(error, BaseException):
        tb = "".join(traceback_module.format_exception(type(error), error, error.__traceback__))
    now = _now()
    return {
        "key": key,
        "status": "failed",
        "metrics_json": None,
        "error": text,
        "traceback": tb,
        "wall_time_s": None,
        "started_at": None,
        "finished_at": now,
        "hostname": None,
        "package_version": package_version(),
        "git_commit": git_commit(),
    }


# -- executors ----------------------------------------------------------------------------------
def default_workers() -> int:
    """Number of CPUs this process may use (the default worker count)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


Task = tuple[str, Mapping[str, Any]]


class TrialExecutor(abc.ABC):
    """Interface of an executor: evaluate tasks and yield their outcomes as they complete."""

    #: Short name recorded in logs and reprs.
    name: str = "executor"

    @abc.abstractmethod
    def run(self, tasks: Sequence[Task]) -> Iterator[dict[str, Any]]:
        """Yield the outcome (see :func:`execute_trial`) of every task, in completion order.

        Parameters
        ----------
        tasks : sequence of (str, Mapping)
            ``(function, payload)`` pairs as :func:`execute_trial` takes them. A campaign passes
            :class:`usnet_opt.campaign.leases.LeasedTasks`, which claims each task in the store
            as it is iterated: executors take a task from the iterator only when they are about
            to submit it, so that a concurrent run can take the others; ``len(tasks)`` is then
            an upper bound of what iterating still gives.

        Closing the iterator early (the runner does so on Ctrl-C or on a store error) cancels
        pending tasks and shuts the workers down.
        """

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class InProcessExecutor(TrialExecutor):
    """Run trials one after the other in the calling process (the ``workers=1`` executor)."""

    name = "in-process"

    def run(self, tasks: Sequence[Task]) -> Iterator[dict[str, Any]]:
        """Evaluate the tasks one by one, lazily (see :meth:`TrialExecutor.run`)."""
        for function, payload in tasks:
            yield execute_trial(function, payload)


def _initialise_worker(limit_threads: bool) -> None:
    """Initialiser of local pool workers (runs before any trial module is imported)."""
    # The parent owns Ctrl-C: it cancels and terminates workers; a worker interrupted mid-trial
    # would otherwise report a spurious failed trial.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if limit_threads:
        for variable in _THREAD_VARIABLES:
            os.environ.setdefault(variable, "1")
    # The pool already uses the cores: solvers that could start helper processes of their own
    # (solvers.misocp's side-by-side SCIP process) stay in this one.
    os.environ.setdefault("USNET_OPT_SOLVER_PROCESSES", "1")

    # The process that started this worker: the campaign itself with spawn, the fork server
    # (which exits with the campaign) with forkserver.
    parent_pid = os.getppid()

    def watch_parent() -> None:
        # After the parent is killed (kill -9) nobody will collect results; leave at once
        # instead of blocking forever on the task queue.
        while True:
            time.sleep(0.5)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch_parent, name="usnet-parent-watch", daemon=True).start()


class LocalProcessExecutor(TrialExecutor):
    """Run trials in a local pool of ``workers`` processes started with ``spawn``.

    Parameters
    ----------
    workers : int
        Number of worker processes (>= 1).
    start_method : {"spawn", "forkserver"}, optional
        Multiprocessing start method; ``fork`` is refused (unsafe with torch/BLAS threads).
    limit_threads : bool, optional
        Set ``OMP_NUM_THREADS`` and friends to 1 in workers where the environment does not set
        them (default True), so that ``workers`` processes do not oversubscribe the CPUs. It
        acts on the libraries a worker loads after it starts, i.e. those the trial function's
        module imports (torch, NumPy's BLAS), as long as ``usnet_opt`` itself does not import
        them at package import time.
    """

    name = "local"

    def __init__(self, workers: int, *, start_method: str = "spawn", limit_threads: bool = True) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise InvalidParameterError(
                parameter_message("workers", "LocalProcessExecutor", "an integer >= 1", workers)
            )
        if start_method not in ("spawn", "forkserver"):
            raise InvalidParameterError(
                parameter_message("start_method", "LocalProcessExecutor", "'spawn' or 'forkserver'", start_method)
            )
        self.workers = workers
        self.start_method = start_method
        self.limit_threads = limit_threads

    def __repr__(self) -> str:
        return f"LocalProcessExecutor(workers={self.workers}, start_method={self.start_method!r})"

    def run(self, tasks: Sequence[Task]) -> Iterator[dict[str, Any]]:
        """Evaluate the tasks in the pool (see :meth:`TrialExecutor.run`).

        Raises
        ------
        ExecutorError
            If a worker process dies; outcomes yielded before stay valid.
        """
        import multiprocessing
        from concurrent.futures import CancelledError, ProcessPoolExecutor, as_completed
        from concurrent.futures.process import BrokenProcessPool

        if not tasks:
            return
        pool = ProcessPoolExecutor(
            max_workers=min(self.workers, len(tasks)),
            mp_context=multiprocessing.get_context(self.start_method),
            initializer=_initialise_worker,
            initargs=(self.limit_threads,),
        )
        futures: dict[Any, str] = {}
        finished = False
        queue = iter(tasks)

        def submit_more() -> None:
            # Two trials per worker: one running, one queued for when it ends. A trial is taken
            # from `tasks` (for a campaign: claimed in the store) only now, not all up front, so
            # that a concurrent run can claim the others.
            while len(futures) < 2 * self.workers:
                try:
                    function, payload = next(queue)
                except StopIteration:
                    return
                futures[pool.submit(execute_trial, function, payload)] = payload["key"]

        try:
            submit_more()
            while futures:
                future = next(as_completed(futures))
                key = futures.pop(future)
                try:
                    outcome = future.result()
                except CancelledError:
                    outcome = None
                except BrokenProcessPool:
                    raise
                except Exception as exc:  # noqa: BLE001 - e.g. the outcome could not be unpickled
                    outcome = _failed_outcome(key, exc)
                if outcome is not None:
                    yield outcome
                submit_more()  # the queued trial keeps the worker busy meanwhile
            finished = True
        except BrokenProcessPool as exc:
            # A worker died (segfault, out of memory, a failed start). The pool cannot tell which
            # trial killed it, so no trial is blamed: the unfinished ones stay unrecorded and run
            # again on the next call.
            raise ExecutorError(
                "A worker process of the local pool died abruptly (a crash or out of memory "
                "in a trial, or a worker that could not start; scripts using the local "
                "executor need an `if __name__ == '__main__':` guard). Finished trials are "
                "stored; the others are not and will run when the campaign is resumed. Use "
                "workers=1 or a Dask executor to find a crashing trial."
            ) from exc
        finally:
            if finished:
                pool.shutdown(wait=True)
            else:
                with shielded_from_sigint():
                    _abort_pool(pool, futures)


def _abort_pool(pool: Any, futures: Mapping[Any, str]) -> None:
    """Cancel pending futures, terminate running workers, and shut the pool down."""
    for future in futures:
        future.cancel()
    terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
    else:
        # Python < 3.14 has no public way to stop a running trial; the pool's process table is
        # the only handle on its workers. Without this, interpreter exit would wait for every
        # running trial to finish.
        processes = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            if process.is_alive():
                process.terminate()
        for process in processes:
            process.join(timeout=10)
    pool.shutdown(wait=True, cancel_futures=True)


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


def limit_threads() -> None:
    """Cap OpenMP/BLAS threads and solver helper processes at one in this process, unless set.

    Sets ``OMP_NUM_THREADS`` and friends to 1 where the environment does not set them (acting on
    libraries loaded afterwards), sets ``USNET_OPT_SOLVER_PROCESSES=1`` likewise (a solver must
    not start helper processes beside a worker that already has a core), and, when torch is
    already imported, lowers its intra-op threads to ``OMP_NUM_THREADS``: a worker that imported
    torch before the cap would otherwise run one thread per core in every worker. Idempotent
    and cheap, so Dask trials call it before each trial.
    """
    for variable in _THREAD_VARIABLES:
        os.environ.setdefault(variable, "1")
    os.environ.setdefault("USNET_OPT_SOLVER_PROCESSES", "1")
    torch = sys.modules.get("torch")
    if torch is not None:
        try:
            wanted = max(1, int(os.environ["OMP_NUM_THREADS"]))
        except ValueError:  # an unparsable value: the safe reading
            wanted = 1
        if torch.get_num_threads() > wanted:
            torch.set_num_threads(wanted)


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


def get_executor(executor: str | TrialExecutor = "local", *, workers: int | None = None) -> TrialExecutor:
    """Return the executor named by ``executor``.

    Parameters
    ----------
    executor : str or TrialExecutor
        ``"local"`` (a spawn process pool; in-process when ``workers == 1``), ``"in-process"``,
        ``"dask-local"`` (a new Dask LocalCluster), ``"dask://HOST:PORT"`` (an existing Dask
        scheduler), or a :class:`TrialExecutor` instance (returned as is).
    workers : int, optional
        Number of worker processes; default: the CPUs available to this process.

    Raises
    ------
    InvalidParameterError
        For an unknown executor name or a bad worker count.
    """
    if isinstance(executor, TrialExecutor):
        return executor
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InvalidParameterError(parameter_message("workers", "run_campaign", "an integer >= 1 or None", workers))
    if executor == "local":
        count = workers if workers is not None else default_workers()
        return InProcessExecutor() if count == 1 else LocalProcessExecutor(count)
    if executor == "in-process":
        return InProcessExecutor()
    if executor == "dask-local":
        return DaskExecutor(None, workers=workers)
    if isinstance(executor, str) and "://" in executor:
        return DaskExecutor(parse_dask_address(executor))
    raise InvalidParameterError(
        parameter_message(
            "executor", "run_campaign", "'local', 'in-process', 'dask-local' or 'dask://HOST:PORT'", executor
        )
    )
