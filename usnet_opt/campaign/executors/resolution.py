"""The executor named by a string: what ``run_campaign(executor=...)`` and ``--executor`` take."""

from __future__ import annotations

from usnet_opt.campaign.executors.base import TrialExecutor, default_workers
from usnet_opt.campaign.executors.dask import DaskExecutor, parse_dask_address
from usnet_opt.campaign.executors.local import InProcessExecutor, LocalProcessExecutor
from usnet_opt.errors import InvalidParameterError, parameter_message

__all__ = ["get_executor"]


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
