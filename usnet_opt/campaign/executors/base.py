"""The executor interface, its errors, and the default worker count.

Every executor does the same thing: given ``(function_path, payload)`` tasks, it evaluates
:func:`usnet_opt.campaign.executors.trial_execution.execute_trial` for each and yields the
outcomes (plain dicts) *as they complete*, so the campaign runner can store each one at once.
"""

from __future__ import annotations

import abc
import os
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from usnet_opt.errors import UsnetError

__all__ = [
    "ExecutorUnavailableError",
    "ExecutorError",
    "SchedulerLostError",
    "Task",
    "TrialExecutor",
    "default_workers",
]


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

