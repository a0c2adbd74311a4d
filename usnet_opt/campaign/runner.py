"""The one entry point of campaigns: :func:`run_campaign`.

It turns trials into stored records: deduplicate the trials by key, record the run (and, for a
tagged run such as a report's profile, its plan) in the store, skip the trials the store already
holds (ok ones always, failed ones unless ``retry_failed``), evaluate the rest on the chosen
executor, and write each outcome to the store, in the parent process and in its own
transaction, the moment it completes. A run that is interrupted (Ctrl-C, ``kill -9``, a
crashed machine) therefore loses at most the trials that were in flight, and running the same
campaign again resumes where it stopped, with no duplicates.

Runs on one store at the same time share the work: each trial is leased in the store before it
is submitted (:mod:`usnet_opt.campaign.leases`), a run skips the trials another live run leases,
and waits at its end for those to be stored (or takes them over when that run died), so each
trial is computed once and every run ends with its whole campaign stored.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from usnet_opt.campaign.executors import (
    ExecutorError,
    SchedulerLostError,
    TrialExecutor,
    function_path,
    get_executor,
)
from usnet_opt.campaign.interrupts import deferred_sigint, shielded_from_sigint
from usnet_opt.campaign.leases import LeasedTasks, LeasePolicy
from usnet_opt.campaign.progress import CampaignProgress
from usnet_opt.campaign.store import ResultStore, open_store
from usnet_opt.campaign.trial import Trial
from usnet_opt.errors import InvalidParameterError, parameter_message

__all__ = ["run_campaign", "CampaignResult", "CampaignInterrupted", "plan_campaign", "ExecutorError"]


class CampaignInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a campaign; the store holds every trial that finished before it.

    A :class:`KeyboardInterrupt` (code that catches that keeps working) whose message says what
    was stored and that running the same campaign again resumes it. Interrupted trials are not
    stored at all, in particular not as failed: the next run runs them, without ``retry_failed``.

    Parameters
    ----------
    n_stored : int
        Trials this run evaluated and stored before the interruption.
    n_not_stored : int
        Trials of this run left unevaluated or interrupted mid-way (not stored).
    store_path : pathlib.Path
        The store.
    """

    def __init__(self, n_stored: int, n_not_stored: int, store_path: Path) -> None:
        self.n_stored = n_stored
        self.n_not_stored = n_not_stored
        self.store_path = Path(store_path)
        super().__init__(
            f"stopped by Ctrl-C: {n_stored} trial(s) of this run were stored in {str(self.store_path)!r}; "
            f"{n_not_stored} were not run or were interrupted and are not stored (none as failed). "
            f"Run the same campaign again to resume."
        )

def _lost_with_counts(lost: SchedulerLostError, n_stored: int, n_not_stored: int, store_path: Path) -> SchedulerLostError:
    """The executor's :class:`SchedulerLostError` with what the store holds and how to resume."""
    error = SchedulerLostError(
        lost.address,
        f"{lost} {n_stored} trial(s) of this run were stored in {str(store_path)!r}; {n_not_stored} were not run "
        f"or were lost with the scheduler and are not stored (none as failed). Restart the scheduler and its "
        f"workers, then run the same campaign again to resume.",
    )
    error.n_stored, error.n_not_stored, error.store_path = n_stored, n_not_stored, Path(store_path)
    return error


@dataclass(frozen=True)
class CampaignResult:
    """What one :func:`run_campaign` call did.

    Attributes
    ----------
    n_trials : int
        Distinct trials requested (duplicates by key counted once).
    n_skipped : int
        Trials not run because the store already had them as ok.
    n_skipped_failed : int
        Trials not run because the store had them as failed and ``retry_failed`` was False.
    n_elsewhere : int
        Trials not run because another run on the store was computing them; it stored them
        (as ok or failed) while this call ran, so the store holds every trial either way.
    n_ok, n_failed : int
        Trials evaluated by this call that succeeded / failed.
    wall_time_s : float
        Duration of the call.
    keys : tuple of str
        Keys of the distinct trials, in request order.
    failed_keys : tuple of str
        Keys of the trials that failed in this call.
    store_path : pathlib.Path
        The store's file.
    executor : str
        Description of the executor that ran the trials.
    tag : str or None
        The run's tag (e.g. the report's profile).
    run_id : int
        The run's id in the store (:meth:`ResultStore.runs`).
    """

    n_trials: int
    n_skipped: int
    n_skipped_failed: int
    n_ok: int
    n_failed: int
    wall_time_s: float
    keys: tuple[str, ...]
    failed_keys: tuple[str, ...]
    store_path: Path
    executor: str
    tag: str | None = None
    run_id: int | None = None
    n_elsewhere: int = 0

    @property
    def n_run(self) -> int:
        """Trials evaluated by this call."""
        return self.n_ok + self.n_failed

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (for ``--json`` output)."""
        return {
            "n_trials": self.n_trials,
            "n_skipped": self.n_skipped,
            "n_skipped_failed": self.n_skipped_failed,
            "n_elsewhere": self.n_elsewhere,
            "n_run": self.n_run,
            "n_ok": self.n_ok,
            "n_failed": self.n_failed,
            "wall_time_s": self.wall_time_s,
            "failed_keys": list(self.failed_keys),
            "store_path": str(self.store_path),
            "executor": self.executor,
            "tag": self.tag,
            "run_id": self.run_id,
        }


def _as_trial(item: Any) -> Trial:
    if isinstance(item, Trial):
        return item
    if isinstance(item, Mapping) and {"experiment", "parameters", "seed"} <= set(item):
        return Trial(item["experiment"], item["parameters"], item["seed"], item.get("version"))
    raise InvalidParameterError(
        parameter_message(
            "trials", "run_campaign", "an iterable of Trial (or dicts with experiment, parameters, seed)",
            type(item).__name__,
        )
    )


def _function_resolver(function_or_registry: Any) -> Callable[[Trial], str]:
    """Return ``trial -> "module:function"``, validating every function up front."""
    if isinstance(function_or_registry, Mapping):
        registry = {name: function_path(function) for name, function in function_or_registry.items()}

        def lookup(trial: Trial) -> str:
            try:
                return registry[trial.experiment]
            except KeyError:
                raise InvalidParameterError(
                    f"The registry given to run_campaign has no trial function for experiment "
                    f"{trial.experiment!r}. Known experiments: {sorted(registry)}."
                ) from None

        return lookup
    path = function_path(function_or_registry)
    return lambda trial: path


def plan_campaign(
    trials: Iterable[Trial | Mapping[str, Any]],
    store: ResultStore,
    *,
    retry_failed: bool = False,
) -> tuple[list[Trial], list[Trial], dict[str, int]]:
    """Split trials into (all distinct trials, trials to run, counts of skipped ones).

    Parameters
    ----------
    trials : iterable of Trial
        Requested trials; duplicates (same key) are kept once, in first-seen order.
    store : ResultStore
        The store consulted for finished trials.
    retry_failed : bool, optional
        Run trials stored as failed again.

    Returns
    -------
    distinct : list of Trial
    to_run : list of Trial
    skipped : dict
        ``{"ok": trials skipped as already ok, "failed": failed trials not retried}``.
    """
    distinct, to_run, skipped, _ = _plan(trials, store, retry_failed=retry_failed)
    return distinct, to_run, skipped


def _plan(
    trials: Iterable[Trial | Mapping[str, Any]], store: ResultStore, *, retry_failed: bool
) -> tuple[list[Trial], list[Trial], dict[str, int], dict[str, int]]:
    """:func:`plan_campaign`, and the attempts of the stored trials to run (what a claim expects)."""
    distinct: dict[str, Trial] = {}
    for item in trials:
        trial = _as_trial(item)
        distinct.setdefault(trial.key, trial)
    states = store.stored_states(distinct)
    to_run, skipped, attempts = [], {"ok": 0, "failed": 0}, {}
    for key, trial in distinct.items():
        status, attempts[key] = states.get(key, (None, 0))
        if status == "ok":
            skipped["ok"] += 1
        elif status == "failed" and not retry_failed:
            skipped["failed"] += 1
        else:
            to_run.append(trial)
    return list(distinct.values()), to_run, skipped, attempts


def run_campaign(
    trials: Iterable[Trial | Mapping[str, Any]],
    function_or_registry: str | Callable[..., Any] | Mapping[str, str | Callable[..., Any]],
    store: ResultStore | str | os.PathLike[str],
    *,
    executor: str | TrialExecutor = "local",
    workers: int | None = None,
    retry_failed: bool = False,
    progress: bool = True,
    tag: str | None = None,
    lease: LeasePolicy | None = None,
) -> CampaignResult:
    """Evaluate the trials not yet in the store and store each record as it finishes.

    Parameters
    ----------
    trials : iterable of Trial
        The campaign (dicts with ``experiment``, ``parameters``, ``seed`` and optional
        ``version`` are accepted too). Duplicates by key run once.
    function_or_registry : str, callable or mapping
        The trial function ``f(parameters: dict, seed: int) -> dict`` for every trial, as an
        importable ``"module:function"`` string (or a module-level function, converted to
        one), or a mapping from experiment name to such a function.
    store : ResultStore or path
        The result store; a path is opened (created if missing) and closed at the end.
    executor : str or TrialExecutor, optional
        ``"local"`` (default: a spawn process pool with ``workers`` processes, in-process when
        ``workers == 1``), ``"in-process"``, ``"dask-local"`` (a Dask LocalCluster of
        ``workers`` single-threaded processes), ``"dask://HOST:PORT"`` (an existing Dask
        scheduler), or an executor instance.
    workers : int, optional
        Number of worker processes (default: the CPUs available).
    retry_failed : bool, optional
        Run trials again that the store holds as failed (default False: keep the failure).
    progress : bool, optional
        Show a tqdm progress bar on stderr (default True).
    tag : str, optional
        What the run is for, e.g. the report's profile: the distinct trials become the tag's
        current plan of each of their experiments (:meth:`ResultStore.begin_run`), which is
        what :meth:`ResultStore.records` with ``tag`` returns and how a report counts the
        planned and missing trials. Trials are never keyed by their tag: a trial two tags plan
        runs once.
    lease : LeasePolicy, optional
        How long this run's leases on its trials last without a heartbeat, and how often it
        looks again at trials another run holds (default :class:`LeasePolicy`'s).

    Returns
    -------
    CampaignResult
        Counts of skipped, succeeded and failed trials and the keys involved.

    Raises
    ------
    InvalidParameterError
        For a bad trial, an unimportable trial function, an experiment missing from the
        registry, an unknown executor or a bad tag -- all before any trial runs.
    ExecutorUnavailableError
        If a Dask executor is requested and ``distributed`` is not installed.
    ExecutorError
        If no Dask scheduler answers, or a local worker process died (see Notes).
    SchedulerLostError
        An :class:`ExecutorError`: the Dask scheduler stopped answering mid-campaign; the
        message says how many trials were stored and that running the campaign again resumes it.
    DataFileError
        If the store is not a result store or has an unknown schema version.
    CampaignInterrupted
        After Ctrl-C (a :class:`KeyboardInterrupt`), once pending trials are cancelled, workers
        stopped, and every finished trial stored; interrupted trials are not stored, so the next
        run runs them.

    Notes
    -----
    Exceptions raised by a trial function are stored as failed records (error text and
    traceback); they never stop the campaign.

    Several runs may use one store at the same time (two reports, a report and a script): each
    leases a trial in the store just before its executor gets it, skips the trials another live
    run leases, and once it has run all it could, waits for those to be stored, counting them
    in ``n_elsewhere``. A run that stops releases its leases; one that is killed holds them
    until another run sees its process gone, or its heartbeat ``lease.duration_s`` old, and
    takes the trials over (:mod:`usnet_opt.campaign.leases`).

    The trial function must be a pure function of ``(parameters, seed)``: the runner passes
    each trial's seed, and resuming relies on a re-run giving the same result.

    The local executor starts its workers with ``spawn``, which re-imports the calling script
    in each worker: a script that calls ``run_campaign`` with ``workers > 1`` must do so under
    ``if __name__ == "__main__":``. A worker process that dies (a crash or the out-of-memory
    killer inside a trial) stops the local-pool run with :class:`ExecutorError`; finished
    trials are kept and the rest run on resume. Dask retries a dead worker's task and, after
    repeated deaths, stores that one trial as failed.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from usnet_opt.campaign import Trial, run_campaign
    >>> trials = [Trial("square", {"x": x}, seed=0) for x in range(3)]
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "results.sqlite"
    >>> result = run_campaign(trials, "usnet_opt.campaign.examples:square", path,
    ...                       workers=1, progress=False)
    >>> result.n_ok, result.n_failed
    (3, 0)
    >>> run_campaign(trials, "usnet_opt.campaign.examples:square", path,
    ...              workers=1, progress=False).n_skipped
    3
    """
    start = time.perf_counter()
    if lease is not None and not isinstance(lease, LeasePolicy):
        raise InvalidParameterError(parameter_message("lease", "run_campaign", "a LeasePolicy or None", lease))
    resolve = _function_resolver(function_or_registry)
    chosen = get_executor(executor, workers=workers)
    result_store, owned = open_store(store)
    try:
        distinct, to_run, skipped, attempts = _plan(trials, result_store, retry_failed=retry_failed)
        functions = {trial.key: resolve(trial) for trial in distinct}  # fails early for unknown experiments
        run_id = result_store.begin_run(distinct, tag=tag, executor=repr(chosen))
        by_key = {trial.key: trial for trial in to_run}
        tasks = [
            (functions[trial.key], {"key": trial.key, "parameters": trial.parameters, "seed": trial.seed})
            for trial in to_run
        ]
        failed_keys: list[str] = []
        bar = CampaignProgress(len(tasks), skipped=skipped["ok"] + skipped["failed"], enabled=progress)
        # Each trial is claimed in the store just before the executor gets it; trials another run
        # holds are waited for at the end (stored by it, or taken over if it died).
        leased = LeasedTasks(result_store, run_id, tasks, expected_attempts=attempts,
                             policy=lease or LeasePolicy(), progress=bar)
        outcomes = leased.outcomes(chosen)
        interrupted = False
        lost: SchedulerLostError | None = None
        try:
            for outcome in outcomes:
                # A Ctrl-C that arrives while an outcome is written waits for the commit: a
                # finished trial is never lost to it.
                with deferred_sigint():
                    trial = by_key[outcome["key"]]
                    result_store.write(trial, outcome, function=functions[trial.key], run_id=run_id)
                    bar.update(outcome["status"])
                    if outcome["status"] != "ok":
                        failed_keys.append(trial.key)
        except KeyboardInterrupt:
            interrupted = True
        except SchedulerLostError as exc:
            lost = exc
        finally:
            # Closing the executor's generator cancels pending trials and stops the workers; a
            # second Ctrl-C must not break that halfway (every step has its own time limit).
            with shielded_from_sigint():
                outcomes.close()
                bar.close()
        if interrupted:
            raise CampaignInterrupted(bar.done, bar.remaining, result_store.path) from None
        if lost is not None:
            raise _lost_with_counts(lost, bar.done, bar.remaining, result_store.path) from None
        result_store.finish_run(run_id, n_ok=bar.ok, n_failed=bar.failed, n_skipped=skipped["ok"] + skipped["failed"],
                                n_elsewhere=bar.elsewhere)
        return CampaignResult(
            n_trials=len(distinct),
            n_skipped=skipped["ok"],
            n_skipped_failed=skipped["failed"],
            n_ok=bar.ok,
            n_failed=bar.failed,
            wall_time_s=time.perf_counter() - start,
            keys=tuple(trial.key for trial in distinct),
            failed_keys=tuple(failed_keys),
            store_path=result_store.path,
            executor=repr(chosen),
            tag=tag,
            run_id=run_id,
            n_elsewhere=bar.elsewhere,
        )
    finally:
        if owned:
            result_store.close()
