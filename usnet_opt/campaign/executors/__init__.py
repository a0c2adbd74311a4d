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

The modules: :mod:`~usnet_opt.campaign.executors.base` (the interface and its errors),
:mod:`~usnet_opt.campaign.executors.trial_execution` (what every executor runs for one trial),
:mod:`~usnet_opt.campaign.executors.local` (in-process and the local pool),
:mod:`~usnet_opt.campaign.executors.dask` (Dask distributed) and
:mod:`~usnet_opt.campaign.executors.resolution` (the executor named by a string). Every name
stays importable from ``usnet_opt.campaign.executors``.
"""

from __future__ import annotations

from usnet_opt.campaign.executors.base import (
    ExecutorError,
    ExecutorUnavailableError,
    SchedulerLostError,
    Task,
    TrialExecutor,
    default_workers,
)
from usnet_opt.campaign.executors.dask import (
    DASK_INSTALL_HINT,
    DaskExecutor,
    execute_trial_on_worker,
    parse_dask_address,
)
from usnet_opt.campaign.executors.local import InProcessExecutor, LocalProcessExecutor
from usnet_opt.campaign.executors.resolution import get_executor
# _THREAD_VARIABLES and _failed_outcome are private, re-exported for code that imported them from
# the single module this package replaced.
from usnet_opt.campaign.executors.trial_execution import (
    _THREAD_VARIABLES,
    _failed_outcome,
    execute_trial,
    function_path,
    git_commit,
    limit_threads,
    package_version,
    resolve_function,
)

__all__ = [
    "ExecutorUnavailableError",
    "ExecutorError",
    "SchedulerLostError",
    "TrialExecutor",
    "Task",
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

