"""The estimate's prices: sampled timings extrapolated to CPU-hours and wall time, per experiment.

The estimated CPU time of an experiment is the sum over its method groups
(:func:`~usnet_opt.campaign.estimate.sampling.cost_group`) of the group's trial count times its
sample mean (a stratified estimate: a cheap method's many trials do not dilute the few draws
of an expensive one); the median is kept beside it because trial times are skewed, and a mean
much larger than the median says the estimate rests on a few slow trials.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from usnet_opt.campaign.estimate.sampling import (
    DEFAULT_SAMPLE_PER_EXPERIMENT,
    _by_experiment,
    _check_count,
    _groups,
    cost_group,
)
from usnet_opt.campaign.estimate.table import text_table
from usnet_opt.campaign.estimate.timing import DEFAULT_SAMPLE_TIME_LIMIT_S, SampleTiming
from usnet_opt.campaign.trial import Trial

__all__ = ["ExperimentEstimate", "GroupEstimate", "CampaignEstimate", "estimate_campaign"]


@dataclass(frozen=True)
class ExperimentEstimate:
    """The estimated cost of one experiment.

    Attributes
    ----------
    experiment : str
    n_trials : int
        Trials the campaign plans for it.
    n_to_run : int
        Of those, the trials the store does not hold yet (all of them without a store).
    n_sampled, n_capped, n_failed : int
        Trials timed; of them, stopped at the time limit; failed (their time still counts).
    median_s, mean_s, max_s : float
        Seconds per sampled trial (NaN when nothing was sampled).
    cpu_hours, cpu_hours_to_run : float
        The sum over the method groups of their trials (those to run) times their sample mean,
        in hours.
    lower_bound : bool
        True when a sampled trial was capped: the true cost is higher.
    groups : tuple of GroupEstimate
        The method groups (:func:`cost_group`), in the experiment's order.
    """

    experiment: str
    n_trials: int
    n_to_run: int
    n_sampled: int
    n_capped: int
    n_failed: int
    median_s: float
    mean_s: float
    max_s: float
    cpu_hours: float
    cpu_hours_to_run: float
    lower_bound: bool
    groups: tuple["GroupEstimate", ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields (NaN becomes None)."""
        fields = {name: value for name, value in self.__dict__.items() if name != "groups"}
        return {**_json_numbers(fields), "groups": [group.to_dict() for group in self.groups]}


@dataclass(frozen=True)
class GroupEstimate:
    """The estimated cost of one method group of an experiment.

    Attributes
    ----------
    group : str
        The group's label (:func:`cost_group`; "" for an experiment whose trials carry none).
    n_trials, n_to_run, n_sampled : int
        ``n_sampled`` counts the sampled trials and the stored ones whose time was known.
    mean_s : float
        Seconds per measured trial of the group (NaN when none was measured).
    cpu_hours : float
        ``n_trials`` times ``mean_s`` (the experiment's mean stands in for a group with no sample).
    """

    group: str
    n_trials: int
    n_to_run: int
    n_sampled: int
    mean_s: float
    cpu_hours: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields (NaN becomes None)."""
        return _json_numbers(self.__dict__)


def _json_numbers(fields: Mapping[str, Any]) -> dict[str, Any]:
    return {name: (None if isinstance(value, float) and math.isnan(value) else value) for name, value in fields.items()}


@dataclass(frozen=True)
class CampaignEstimate:
    """The estimated cost of a campaign, per experiment and in total.

    Attributes
    ----------
    experiments : tuple of ExperimentEstimate
        In the campaign's order.
    workers : int
        The worker count of the wall-time estimate.
    timings : tuple of SampleTiming
        The measurements it rests on.
    per_experiment : int
        Trials sampled per experiment (at most).
    seed : int
        The sample's seed.
    time_limit_s : float or None
        Time limit of one sampled trial.
    sample_workers : int
        Local processes that ran the sample.
    sample_wall_s : float
        How long the sample took.
    """

    experiments: tuple[ExperimentEstimate, ...]
    workers: int
    timings: tuple[SampleTiming, ...] = ()
    per_experiment: int = DEFAULT_SAMPLE_PER_EXPERIMENT
    seed: int = 0
    time_limit_s: float | None = DEFAULT_SAMPLE_TIME_LIMIT_S
    sample_workers: int = 1
    sample_wall_s: float = 0.0
    lower_bound: bool = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "lower_bound", any(entry.lower_bound for entry in self.experiments))

    @property
    def n_trials(self) -> int:
        """Trials of the campaign."""
        return sum(entry.n_trials for entry in self.experiments)

    @property
    def n_to_run(self) -> int:
        """Trials the store does not hold yet."""
        return sum(entry.n_to_run for entry in self.experiments)

    @property
    def cpu_hours(self) -> float:
        """Estimated CPU-hours of the whole campaign."""
        return sum(entry.cpu_hours for entry in self.experiments if not math.isnan(entry.cpu_hours))

    @property
    def cpu_hours_to_run(self) -> float:
        """Estimated CPU-hours of the trials still to run."""
        return sum(entry.cpu_hours_to_run for entry in self.experiments if not math.isnan(entry.cpu_hours_to_run))

    def _wall(self, cpu_hours: float) -> float:
        # Ideal parallelism (what the speed-up benchmark measures as about 1.9x on two cores),
        # but never shorter than the longest sampled trial: one trial runs on one worker.
        longest = max((entry.max_s for entry in self.experiments if not math.isnan(entry.max_s)), default=0.0)
        return max(cpu_hours / self.workers, longest / 3600.0) if cpu_hours > 0 else 0.0

    @property
    def wall_hours(self) -> float:
        """Estimated wall time (hours) of the whole campaign at ``workers`` workers."""
        return self._wall(self.cpu_hours)

    @property
    def wall_hours_to_run(self) -> float:
        """Estimated wall time (hours) of the trials still to run at ``workers`` workers."""
        return self._wall(self.cpu_hours_to_run)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: totals, one entry per experiment, and the sampled trials."""
        return {
            "n_trials": self.n_trials,
            "n_to_run": self.n_to_run,
            "cpu_hours": self.cpu_hours,
            "cpu_hours_to_run": self.cpu_hours_to_run,
            "workers": self.workers,
            "wall_hours": self.wall_hours,
            "wall_hours_to_run": self.wall_hours_to_run,
            "lower_bound": self.lower_bound,
            "sample": {
                "per_experiment": self.per_experiment,
                "seed": self.seed,
                "time_limit_s": self.time_limit_s,
                "workers": self.sample_workers,
                "wall_s": self.sample_wall_s,
                "n_trials": len(self.timings),
            },
            "experiments": [entry.to_dict() for entry in self.experiments],
            "timings": [timing.to_dict() for timing in self.timings],
        }

    def text_table(self) -> str:
        """A table for people: one line per experiment, the totals, and how it was measured
        (:func:`usnet_opt.campaign.estimate.table.text_table`)."""
        return text_table(self)


def estimate_campaign(
    trials: Iterable[Trial],
    timings: Iterable[SampleTiming],
    *,
    workers: int,
    stored_ok: Iterable[str] | Mapping[str, float | None] = (),
    **sample_info: Any,
) -> CampaignEstimate:
    """Extrapolate sampled timings to the campaign (a pure function).

    Parameters
    ----------
    trials : iterable of Trial
        The whole campaign (duplicates by key count once).
    timings : iterable of SampleTiming
        Timings of trials of the campaign.
    workers : int
        Worker count of the wall-time estimate.
    stored_ok : iterable of str, or mapping of str to float or None, optional
        Keys the store already holds as ok (they need not run again). A mapping also gives the
        stored wall time of each (None: unknown): those times join the sample in the price of
        their method group, so that after a partial run (a slice) the estimate of the rest
        rests on every trial already measured.
    **sample_info
        ``per_experiment``, ``seed``, ``time_limit_s``, ``sample_workers``, ``sample_wall_s``:
        how the sample was taken, kept in the result.

    Returns
    -------
    CampaignEstimate

    Raises
    ------
    InvalidParameterError
        If ``workers`` is not an integer >= 1.
    """
    _check_count(workers, "workers", "estimate_campaign", 1)
    stored_seconds = ({key: float(value) for key, value in stored_ok.items() if value is not None and math.isfinite(value)}
                      if isinstance(stored_ok, Mapping) else {})
    done = set(stored_ok)
    timings = tuple(timings)
    by_experiment: dict[str, list[SampleTiming]] = {}
    for timing in timings:
        by_experiment.setdefault(timing.trial.experiment, []).append(timing)
    entries = []
    for experiment, planned in _by_experiment(trials).items():
        measured = by_experiment.get(experiment, [])
        seconds = [timing.seconds for timing in measured]
        overall = statistics.fmean(seconds) if seconds else math.nan
        groups = []
        for group, members in _groups(planned).items():
            sampled = [timing.seconds for timing in measured if cost_group(timing.trial) == group]
            sampled += [stored_seconds[trial.key] for trial in members if trial.key in stored_seconds]
            mean = statistics.fmean(sampled) if sampled else math.nan
            # A group the sample missed (timings taken elsewhere) is priced at the experiment's mean.
            price = mean if sampled else overall
            to_run = sum(1 for trial in members if trial.key not in done)
            groups.append(GroupEstimate(group, len(members), to_run, len(sampled), mean, len(members) * price / 3600.0))
        n_to_run = sum(group.n_to_run for group in groups)
        cpu_hours = sum(group.cpu_hours for group in groups)
        cpu_hours_to_run = sum(group.cpu_hours * group.n_to_run / group.n_trials for group in groups if group.n_to_run)
        entries.append(ExperimentEstimate(
            experiment=experiment,
            n_trials=len(planned),
            n_to_run=n_to_run,
            n_sampled=len(measured),
            n_capped=sum(timing.status == "capped" for timing in measured),
            n_failed=sum(timing.status == "failed" for timing in measured),
            median_s=statistics.median(seconds) if seconds else math.nan,
            # The stratified mean: what one trial of the experiment costs on average.
            mean_s=cpu_hours * 3600.0 / len(planned) if seconds else math.nan,
            max_s=max(seconds) if seconds else math.nan,
            cpu_hours=cpu_hours,
            cpu_hours_to_run=cpu_hours_to_run if n_to_run else 0.0,
            lower_bound=any(timing.status == "capped" for timing in measured),
            groups=tuple(groups),
        ))
    return CampaignEstimate(tuple(entries), workers, timings, **sample_info)

