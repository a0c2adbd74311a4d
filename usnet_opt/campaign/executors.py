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
  (``"dask://HOST:PORT"``) or a :class:`distributed.LocalCluster` it starts and stops
  (``"dask-local"``).

Exceptions raised inside a trial, a non-dict return value, metrics that cannot be written as
JSON, and a worker that died are all reported as ``"failed"`` outcomes with the error text and
traceback; they never stop the campaign.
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
import threading
import time
import traceback as traceback_module
import uuid
from collections.abc import Callable, Iterator, Mapping, Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from usnet_opt.errors import InvalidParameterError, UsnetError, parameter_message
from usnet_opt.json_ready import to_json_ready

__all__ = [
    "ExecutorUnavailableError",
    "ExecutorError",
    "TrialExecutor",
    "InProcessExecutor",
    "LocalProcessExecutor",
    "DaskExecutor",
    "get_executor",
    "execute_trial",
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
            ``(function, payload)`` pairs as :func:`execute_trial` takes them.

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
        try:
            for function, payload in tasks:
                futures[pool.submit(execute_trial, function, payload)] = payload["key"]
            for future in as_completed(futures):
                key = futures[future]
                try:
                    outcome = future.result()
                except CancelledError:
                    continue
                except BrokenProcessPool as exc:
                    # A worker died (segfault, out of memory, a failed start). The pool cannot tell
                    # which trial killed it, so no trial is blamed: the unfinished ones stay
                    # unrecorded and run again on the next call.
                    raise ExecutorError(
                        "A worker process of the local pool died abruptly (a crash or out of memory "
                        "in a trial, or a worker that could not start; scripts using the local "
                        "executor need an `if __name__ == '__main__':` guard). Finished trials are "
                        "stored; the others are not and will run when the campaign is resumed. Use "
                        "workers=1 or a Dask executor to find a crashing trial."
                    ) from exc
                except Exception as exc:  # noqa: BLE001 - e.g. the outcome could not be unpickled
                    outcome = _failed_outcome(key, exc)
                yield outcome
            finished = True
        finally:
            if finished:
                pool.shutdown(wait=True)
            else:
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


class DaskExecutor(TrialExecutor):
    """Run trials on a Dask ``distributed`` cluster.

    Parameters
    ----------
    address : str or None
        Scheduler address (``"tcp://HOST:PORT"``, or ``"dask://HOST:PORT"``) of an existing
        cluster; None starts a :class:`distributed.LocalCluster` with ``workers`` worker
        processes of one thread each and closes it afterwards.
    workers : int, optional
        Number of workers of the local cluster (ignored with an address).
    connect_timeout_s : float, optional
        How long to wait for the scheduler at ``address``.

    Raises
    ------
    ExecutorUnavailableError
        At :meth:`run`, if ``distributed`` is not installed (with the install hint).
    ExecutorError
        At :meth:`run`, if no scheduler answers at ``address``.
    """

    name = "dask"

    def __init__(
        self, address: str | None = None, *, workers: int | None = None, connect_timeout_s: float = 30.0
    ) -> None:
        if address is not None:
            if not isinstance(address, str) or "://" not in address:
                raise InvalidParameterError(
                    parameter_message("address", "DaskExecutor", "'dask://HOST:PORT' or 'tcp://HOST:PORT'", address)
                )
            if address.startswith("dask://"):
                address = "tcp://" + address[len("dask://"):]
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
            raise InvalidParameterError(parameter_message("workers", "DaskExecutor", "an integer >= 1", workers))
        _import_distributed()  # fail at use, with the install hint, before any store is touched
        self.address = address
        self.workers = workers
        self.connect_timeout_s = connect_timeout_s

    def __repr__(self) -> str:
        where = self.address if self.address is not None else f"LocalCluster(n_workers={self.workers})"
        return f"DaskExecutor({where})"

    def run(self, tasks: Sequence[Task]) -> Iterator[dict[str, Any]]:
        """Evaluate the tasks on the cluster (see :meth:`TrialExecutor.run`)."""
        distributed = _import_distributed()
        if not tasks:
            return
        cluster = None
        client = None
        futures: dict[Any, str] = {}
        try:
            if self.address is None:
                cluster = distributed.LocalCluster(
                    n_workers=min(self.workers or default_workers(), len(tasks)),
                    processes=True,
                    threads_per_worker=1,
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                )
                client = distributed.Client(cluster)
            else:
                try:
                    client = distributed.Client(self.address, timeout=self.connect_timeout_s)
                except (OSError, TimeoutError) as exc:
                    raise ExecutorError(
                        f"No Dask scheduler answers at {self.address!r} ({type(exc).__name__}: {exc})."
                    ) from exc
            run_id = uuid.uuid4().hex[:8]
            for function, payload in tasks:
                future = client.submit(
                    execute_trial, function, dict(payload), pure=False,
                    key=f"usnet-trial-{payload['key'][:16]}-{run_id}",
                )
                futures[future] = payload["key"]
            for future in distributed.as_completed(list(futures)):
                key = futures[future]
                if future.status == "finished":
                    try:
                        outcome = future.result()
                    except BaseException as exc:  # noqa: BLE001 - lost between finish and fetch
                        outcome = _failed_outcome(key, exc)
                else:  # "error" (e.g. KilledWorker after repeated worker deaths) or "cancelled"
                    try:
                        exc = future.exception()
                        tb = future.traceback()
                        text = "".join(traceback_module.format_tb(tb)) if tb is not None else None
                        outcome = _failed_outcome(key, exc, text)
                    except BaseException as exc:  # noqa: BLE001
                        outcome = _failed_outcome(key, exc)
                futures.pop(future, None)
                yield outcome
        finally:
            if client is not None:
                pending = [future for future in futures if not future.done()]
                if pending:
                    client.cancel(pending)
                client.close()
            if cluster is not None:
                cluster.close()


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
    if isinstance(executor, str) and executor.startswith(("dask://", "tcp://")) and executor.split("://", 1)[1]:
        return DaskExecutor(executor)
    raise InvalidParameterError(
        parameter_message(
            "executor", "run_campaign", "'local', 'in-process', 'dask-local' or 'dask://HOST:PORT'", executor
        )
    )
