"""The executors on this machine: in the calling process, and a local pool of spawned processes.

- :class:`InProcessExecutor` runs trials one by one in the calling process (``workers=1``).
- :class:`LocalProcessExecutor` uses :class:`concurrent.futures.ProcessPoolExecutor` with the
  ``spawn`` start method (``fork`` is unsafe once torch or BLAS threads exist in the parent).
  Workers ignore SIGINT (the parent owns Ctrl-C), cap BLAS/OpenMP threads at one unless the
  environment says otherwise (N workers x N threads would oversubscribe the cores), and exit by
  themselves if the parent dies (``kill -9``) instead of lingering as orphans. A worker process
  that died raises :class:`~usnet_opt.campaign.executors.base.ExecutorError` and blames no
  trial: the unfinished ones run again when the campaign is resumed.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

from usnet_opt.campaign.executors.base import ExecutorError, Task, TrialExecutor
from usnet_opt.campaign.executors.trial_execution import _THREAD_VARIABLES, _failed_outcome, execute_trial
from usnet_opt.campaign.interrupts import shielded_from_sigint
from usnet_opt.errors import InvalidParameterError, parameter_message

__all__ = ["InProcessExecutor", "LocalProcessExecutor"]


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

