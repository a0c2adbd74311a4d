"""Generic experiment campaigns: trials, executors, a resumable result store, progress.

A *trial* is ``(experiment, parameters, seed)``; a *trial function*
``f(parameters: dict, seed: int) -> dict`` (addressed as ``"module:function"``) turns it into a
record of metrics. :func:`run_campaign` evaluates the trials a :class:`ResultStore` does not
hold yet, on local processes (default) or Dask, and stores each record as it completes. A trial's
key is what changes its answer (experiment, parameters, seed, version), never the profile that
asked for it: each run is tagged (the report's ``--profile``) and stores the trials it planned,
so two profiles share the trials they have in common. Runs on one store at the same time lease
each trial before computing it (:mod:`usnet_opt.campaign.leases`), so none is computed twice.

Examples
--------
>>> import tempfile, pathlib
>>> from usnet_opt.campaign import ResultStore, Trial, run_campaign
>>> path = pathlib.Path(tempfile.mkdtemp()) / "demo.sqlite"
>>> trials = [Trial("square", {"x": x}, seed=1) for x in (1, 2)]
>>> _ = run_campaign(trials, "usnet_opt.campaign.examples:square", path, workers=1, progress=False)
>>> with ResultStore(path) as store:
...     sorted(r["metrics"]["square"] for r in store.records())
[1, 4]
"""

from __future__ import annotations

from usnet_opt.campaign.executors import (
    DASK_INSTALL_HINT,
    DaskExecutor,
    ExecutorError,
    ExecutorUnavailableError,
    InProcessExecutor,
    LocalProcessExecutor,
    SchedulerLostError,
    TrialExecutor,
    execute_trial,
    get_executor,
)
from usnet_opt.campaign.leases import LeasePolicy, RunOwner
from usnet_opt.campaign.progress import CampaignProgress
from usnet_opt.campaign.runner import CampaignInterrupted, CampaignResult, plan_campaign, run_campaign
from usnet_opt.campaign.store import SCHEMA_VERSION, ResultStore
from usnet_opt.campaign.trial import Trial, canonical_json, trial_key

__all__ = [
    "Trial",
    "trial_key",
    "canonical_json",
    "ResultStore",
    "SCHEMA_VERSION",
    "run_campaign",
    "plan_campaign",
    "CampaignResult",
    "CampaignInterrupted",
    "CampaignProgress",
    "LeasePolicy",
    "RunOwner",
    "TrialExecutor",
    "InProcessExecutor",
    "LocalProcessExecutor",
    "DaskExecutor",
    "get_executor",
    "execute_trial",
    "ExecutorUnavailableError",
    "ExecutorError",
    "SchedulerLostError",
    "DASK_INSTALL_HINT",
]
