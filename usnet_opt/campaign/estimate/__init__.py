"""What a campaign will cost, measured before it runs: a small stratified sample, timed, extrapolated.

:func:`sample_trials` picks a few trials per experiment, spread over its strata (the distinct
parameter sets, in the order the experiment plans them); :func:`time_sample` runs them for real
on local worker processes, each under a time limit, and stores nothing; :func:`estimate_campaign`
turns the timings into CPU-hours per experiment and the wall time at a worker count.
:func:`estimate` does the three in turn (``usnet-opt report --estimate``).

Trial times differ most between methods (a GCN trained per instance next to a potential field),
so an experiment's trials are first split into *method groups* by their ``label`` (or
``method``) parameter (:func:`cost_group`; one group when they carry none), and each group is
sampled on its own. Within a group the sample is systematic over its trials ordered by stratum:
with ``k`` draws among ``n`` trials, one seeded offset ``u`` in [0, 1) picks the trials at
positions ``floor((i + u) n / k)``, so every draw stands for ``n / k`` consecutive trials of
neighbouring strata. The estimated CPU time of an experiment is the sum over its groups of
``n`` times the group's sample mean (a stratified estimate: a cheap method's many trials no
longer dilute the few draws of an expensive one); the median is shown beside it because trial
times are skewed, and a mean much larger than the median says the estimate rests on a few slow
trials. A trial stopped by the time limit counts as the limit: the estimate is then a lower
bound, and says so.

The modules: :mod:`~usnet_opt.campaign.estimate.sampling` (which trials),
:mod:`~usnet_opt.campaign.estimate.timing` (running them under a time limit),
:mod:`~usnet_opt.campaign.estimate.pricing` (the extrapolation and its result types) and
:mod:`~usnet_opt.campaign.estimate.table` (the text table). Every name stays importable from
``usnet_opt.campaign.estimate``.

Examples
--------
>>> from usnet_opt.campaign import Trial
>>> from usnet_opt.campaign.estimate import SampleTiming, estimate_campaign, sample_trials
>>> trials = [Trial("demo", {"x": x}, seed=s) for x in range(4) for s in range(25)]
>>> sample = sample_trials(trials, per_experiment=2, seed=0)
>>> sorted({t.parameters["x"] for t in sample})  # one draw from each half of the strata
[1, 3]
>>> timings = [SampleTiming(t, seconds=1.8, status="ok") for t in sample]
>>> result = estimate_campaign(trials, timings, workers=2)
>>> round(result.cpu_hours, 3), round(result.wall_hours, 3)
(0.05, 0.025)
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Mapping
from pathlib import Path

from usnet_opt.campaign.estimate.pricing import CampaignEstimate, ExperimentEstimate, GroupEstimate, estimate_campaign
from usnet_opt.campaign.estimate.sampling import DEFAULT_SAMPLE_PER_EXPERIMENT, _check_count, cost_group, sample_trials
from usnet_opt.campaign.estimate.timing import (
    DEFAULT_SAMPLE_TIME_LIMIT_S,
    SAMPLE_STATUSES,
    SampleTiming,
    time_sample,
    timed_trial,
)
from usnet_opt.campaign.executors import default_workers
from usnet_opt.campaign.trial import Trial

__all__ = [
    "DEFAULT_SAMPLE_PER_EXPERIMENT",
    "DEFAULT_SAMPLE_TIME_LIMIT_S",
    "SAMPLE_STATUSES",
    "SampleTiming",
    "ExperimentEstimate",
    "GroupEstimate",
    "CampaignEstimate",
    "cost_group",
    "sample_trials",
    "time_sample",
    "timed_trial",
    "estimate_campaign",
    "estimate",
]


def _stored_ok(store: str | os.PathLike[str] | None) -> dict[str, float | None]:
    """Keys an existing store holds as ok, with their wall times (nothing for a missing store,
    which is not created)."""
    if store is None or not Path(store).is_file():
        return {}
    from usnet_opt.campaign.store import ResultStore

    with ResultStore(store) as opened:
        return {record["key"]: record.get("wall_time_s") for record in opened.records(status="ok")}


def estimate(
    trials: Iterable[Trial],
    registry: Mapping[str, str],
    *,
    workers: int | None = None,
    per_experiment: int = DEFAULT_SAMPLE_PER_EXPERIMENT,
    seed: int = 0,
    time_limit_s: float | None = DEFAULT_SAMPLE_TIME_LIMIT_S,
    sample_workers: int | None = None,
    store: str | os.PathLike[str] | None = None,
    progress: bool = True,
) -> CampaignEstimate:
    """Sample, time and extrapolate: the cost of a campaign before running it.

    Parameters
    ----------
    trials : iterable of Trial
        The campaign.
    registry : Mapping[str, str]
        Experiment name -> ``"module:function"``.
    workers : int, optional
        Worker count of the wall-time estimate (default: the CPUs available).
    per_experiment, seed : int, optional
        The sample (:func:`sample_trials`).
    time_limit_s : float or None, optional
        Time limit of one sampled trial (:func:`time_sample`).
    sample_workers : int, optional
        Local processes that run the sample (default: ``workers``, at most the CPUs available,
        so that the timings are those of a loaded but not oversubscribed machine).
    store : path, optional
        A result store: trials it holds as ok are counted as done, and their stored wall times
        price their method groups beside the sample (it is only read, and not created when
        missing).
    progress : bool, optional
        Show a progress bar while the sample runs.

    Returns
    -------
    CampaignEstimate
    """
    trials = list(trials)
    workers = _check_count(workers, "workers", "estimate", 1) if workers is not None else default_workers()
    if sample_workers is None:
        sample_workers = min(workers, default_workers())
    _check_count(sample_workers, "sample_workers", "estimate", 1)
    sample = sample_trials(trials, per_experiment, seed=seed)
    start = time.perf_counter()
    timings = time_sample(sample, registry, workers=sample_workers, time_limit_s=time_limit_s, progress=progress)
    wall = time.perf_counter() - start
    return estimate_campaign(
        trials, timings, workers=workers, stored_ok=_stored_ok(store), per_experiment=per_experiment, seed=seed,
        time_limit_s=time_limit_s, sample_workers=min(sample_workers, len(sample)) if sample else 0, sample_wall_s=wall,
    )
