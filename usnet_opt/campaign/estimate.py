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

import json
import math
import os
import random
import signal
import statistics
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from contextlib import closing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from usnet_opt.campaign.executors import default_workers, get_executor, resolve_function
from usnet_opt.campaign.progress import CampaignProgress
from usnet_opt.campaign.trial import Trial, canonical_json
from usnet_opt.errors import InvalidParameterError, argument_message

__all__ = [
    "DEFAULT_SAMPLE_PER_EXPERIMENT",
    "DEFAULT_SAMPLE_TIME_LIMIT_S",
    "SampleTiming",
    "ExperimentEstimate",
    "CampaignEstimate",
    "cost_group",
    "sample_trials",
    "time_sample",
    "timed_trial",
    "estimate_campaign",
    "estimate",
]

#: Trials timed per experiment and method group by default: the paper profile's sample (about
#: 90 trials) then takes about five minutes on two cores (its slowest trials, meta-learning,
#: a GCN trained per instance and some claims, take 10-75 s).
DEFAULT_SAMPLE_PER_EXPERIMENT = 2

#: Default time limit of one sampled trial (seconds): beyond it the trial is stopped and counted
#: as the limit, so one very slow trial cannot make the estimate itself slow.
DEFAULT_SAMPLE_TIME_LIMIT_S = 60.0

#: Method groups listed under "heaviest method groups" in the text table.
_HEAVIEST_SHOWN = 10

#: The statuses of a sampled trial.
SAMPLE_STATUSES = ("ok", "failed", "capped")


@dataclass(frozen=True)
class SampleTiming:
    """How long one sampled trial took.

    Attributes
    ----------
    trial : Trial
    seconds : float
        Wall time of the trial function, its module's import excluded.
    status : {"ok", "failed", "capped"}
        ``"capped"``: stopped at the time limit, so ``seconds`` is a lower bound.
    error : str or None
        The failure's text (failed only).
    """

    trial: Trial
    seconds: float
    status: str
    error: str | None = None

    def __post_init__(self) -> None:
        if self.status not in SAMPLE_STATUSES:
            raise InvalidParameterError(argument_message("status", "SampleTiming", f"one of {SAMPLE_STATUSES}", self.status))
        if not isinstance(self.seconds, (int, float)) or not math.isfinite(self.seconds) or self.seconds < 0:
            raise InvalidParameterError(argument_message("seconds", "SampleTiming", "a finite number >= 0", self.seconds))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the trial's experiment, key, parameters and seed, and the timing."""
        return {
            "experiment": self.trial.experiment,
            "key": self.trial.key,
            "parameters": self.trial.parameters,
            "seed": self.trial.seed,
            "seconds": self.seconds,
            "status": self.status,
            "error": self.error,
        }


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
        """A table for people: one line per experiment, the totals, and how it was measured."""
        header = f"{'experiment':<14}{'trials':>8}{'to run':>8}{'sampled':>9}{'median s':>11}{'mean s':>10}{'CPU-h':>9}"
        lines = [header, "-" * len(header)]
        for entry in self.experiments:
            mark = ">=" if entry.lower_bound else ""
            note = []
            if entry.n_capped:
                note.append(f"{entry.n_capped} capped at {self.time_limit_s:g} s")
            if entry.n_failed:
                note.append(f"{entry.n_failed} failed")
            lines.append(
                f"{entry.experiment:<14}{entry.n_trials:>8,}{entry.n_to_run:>8,}{entry.n_sampled:>9}"
                f"{_number(entry.median_s, mark):>11}{_number(entry.mean_s, mark):>10}"
                f"{_number(entry.cpu_hours, mark, digits=2):>9}" + (f"  ({'; '.join(note)})" if note else "")
            )
        mark = ">=" if self.lower_bound else ""
        lines.append("-" * len(header))
        lines.append(f"{'total':<14}{self.n_trials:>8,}{self.n_to_run:>8,}{len(self.timings):>9}{'':>21}"
                     f"{_number(self.cpu_hours, mark, digits=2):>9}")
        heaviest = sorted(((entry.experiment, group) for entry in self.experiments for group in entry.groups
                           if group.group and not math.isnan(group.cpu_hours)), key=lambda item: -item[1].cpu_hours)
        if heaviest:
            lines.append("")
            lines.append("heaviest method groups")
            lines.append(f"{'experiment':<14}{'group':<24}{'trials':>8}{'measured':>9}{'mean s':>10}{'CPU-h':>9}")
            for experiment, group in heaviest[:_HEAVIEST_SHOWN]:
                lines.append(f"{experiment:<14}{group.group:<24}{group.n_trials:>8,}{group.n_sampled:>9}"
                             f"{_number(group.mean_s, ''):>10}{_number(group.cpu_hours, '', digits=2):>9}")
        lines.append("")
        lines.append(f"wall time at {self.workers} worker(s): {mark}{_duration(self.wall_hours)} for all {self.n_trials:,} "
                     f"trials, {mark}{_duration(self.wall_hours_to_run)} for the {self.n_to_run:,} the store lacks")
        lines.append(
            f"(CPU-h = the sum over method groups of trials x mean s per measured trial (sampled, or stored "
            f"with its time); wall = CPU-h / workers, "
            f"at least the longest sampled trial. "
            f"Sample: {len(self.timings)} trials, up to {self.per_experiment} per experiment and method group "
            f"spread over its strata, "
            f"seed {self.seed}, run on {self.sample_workers} local process(es) in {self.sample_wall_s:.0f} s, not stored"
            + (f"; each stopped after {self.time_limit_s:g} s" if self.time_limit_s is not None else "") + ".)"
        )
        if self.lower_bound:
            lines.append(">= : a sampled trial hit the time limit, so the true cost is higher "
                         "(raise --sample-time-limit to measure it).")
        return "\n".join(lines)


def _number(value: float, mark: str, *, digits: int | None = None) -> str:
    if math.isnan(value):
        return "-"
    if digits is None:
        digits = 3 if value < 1 else (2 if value < 10 else 1)
    return f"{mark}{value:,.{digits}f}"


def _duration(hours: float) -> str:
    if hours < 1 / 60:
        return f"{hours * 3600:.0f} s"
    if hours < 1:
        return f"{hours * 60:.1f} min"
    return f"{hours:.2f} h" if hours < 48 else f"{hours:.1f} h ({hours / 24:.1f} days)"


# -- sampling -----------------------------------------------------------------------------------
def _by_experiment(trials: Iterable[Trial]) -> dict[str, list[Trial]]:
    """Distinct trials per experiment, each experiment's ordered by stratum (first-seen order)."""
    strata: dict[str, dict[str, list[Trial]]] = {}
    seen: set[str] = set()
    for trial in trials:
        if not isinstance(trial, Trial):
            raise InvalidParameterError(argument_message("trials", "sample_trials", "an iterable of Trial", type(trial).__name__))
        if trial.key in seen:
            continue
        seen.add(trial.key)
        stratum = canonical_json([trial.parameters, trial.version])
        strata.setdefault(trial.experiment, {}).setdefault(stratum, []).append(trial)
    return {experiment: [t for group in groups.values() for t in group] for experiment, groups in strata.items()}


def cost_group(trial: Trial) -> str:
    """The method group of a trial for the estimate: its ``label`` parameter, else its ``method``
    parameter, else "" (the experiment's trials form one group).

    Examples
    --------
    >>> cost_group(Trial("fig11", {"method": "crmgc", "label": "crmgc-paper"}, seed=0))
    'crmgc-paper'
    >>> cost_group(Trial("fig6", {"destroyed": 10}, seed=0))
    ''
    """
    for name in ("label", "method"):
        value = trial.parameters.get(name)
        if isinstance(value, str):
            return value
    return ""


def _groups(ordered: Sequence[Trial]) -> dict[str, list[Trial]]:
    """An experiment's trials by method group (first-seen order), each group in stratum order."""
    groups: dict[str, list[Trial]] = {}
    for trial in ordered:
        groups.setdefault(cost_group(trial), []).append(trial)
    return groups


def _check_count(value: Any, name: str, owner: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise InvalidParameterError(argument_message(name, owner, f"an integer >= {minimum}", value))
    return value


def sample_trials(trials: Iterable[Trial], per_experiment: int = DEFAULT_SAMPLE_PER_EXPERIMENT, *,
                  seed: int = 0) -> list[Trial]:
    """A seeded systematic sample of up to ``per_experiment`` trials per experiment and method
    group (:func:`cost_group`), spread over the group's strata.

    Parameters
    ----------
    trials : iterable of Trial
        The campaign (duplicates by key count once).
    per_experiment : int, optional
        Trials per experiment and method group (a group with fewer trials gives all of them).
    seed : int, optional
        The sample's seed: the same seed and trials give the same sample.

    Returns
    -------
    list of Trial
        Experiments in the campaign's order; within one, by group, each in stratum order.

    Raises
    ------
    InvalidParameterError
        If ``per_experiment`` is not an integer >= 1 or ``seed`` not an integer >= 0.
    """
    _check_count(per_experiment, "per_experiment", "sample_trials", 1)
    _check_count(seed, "seed", "sample_trials", 0)
    chosen: list[Trial] = []
    for experiment, ordered in _by_experiment(trials).items():
        for group, members in _groups(ordered).items():
            n = len(members)
            k = min(per_experiment, n)
            # A string seed is hashed with SHA-512 by random.seed: the same on every run and machine.
            offset = random.Random(f"usnet-opt-estimate:{seed}:{experiment}" + (f":{group}" if group else "")).random()
            chosen.extend(members[min(n - 1, int((i + offset) * n / k))] for i in range(k))
    return chosen


# -- timing ---------------------------------------------------------------------------------------
class _TimeLimitReached(BaseException):
    """Raised in a sampled trial by its alarm; a BaseException, so that a trial's own
    ``except Exception`` does not swallow it."""


def timed_trial(parameters: dict[str, Any], seed: int, *, clock: Callable[[], float] = time.perf_counter) -> dict[str, Any]:
    """Trial function of the estimate's sample: time another trial function under a time limit.

    Parameters
    ----------
    parameters : dict
        ``{"function": "module:function", "parameters": dict, "time_limit_s": float or None}``.
    seed : int
        The timed trial's seed.
    clock : callable, optional
        Seconds read before and after the trial (``time.perf_counter`` by default; a test gives
        fixed readings). The time limit is an alarm, not read on it.

    Returns
    -------
    dict
        ``{"seconds", "status" ("ok", "failed" or "capped"), "error"}``; the timed trial's own
        metrics are dropped (the sample is not stored). A capped trial counts at least the limit.

    Notes
    -----
    The trial's module is imported before the clock starts: the import is paid once per worker
    process in a campaign, not once per trial. The limit is an ``ITIMER_REAL`` alarm, which
    needs the main thread of a POSIX process (local pool workers and the in-process executor
    have it); elsewhere the trial runs unlimited. Code that holds the interpreter (a solver's C
    loop) is stopped when it returns to Python.

    Examples
    --------
    >>> out = timed_trial({"function": "usnet_opt.campaign.examples:sleepy",
    ...                    "parameters": {"x": 1, "sleep_s": 5.0}, "time_limit_s": 0.2}, seed=0)
    >>> out["status"], out["seconds"] >= 0.2
    ('capped', True)
    """
    function = resolve_function(parameters["function"])
    limit = parameters.get("time_limit_s")
    use_alarm = (
        limit is not None
        and hasattr(signal, "setitimer")
        and threading.current_thread() is threading.main_thread()
    )
    running = [True]

    def on_alarm(signum: int, frame: Any) -> None:
        if running[0]:
            raise _TimeLimitReached

    previous = signal.signal(signal.SIGALRM, on_alarm) if use_alarm else None
    status, error = "ok", None
    start = clock()
    try:
        try:
            if use_alarm:
                signal.setitimer(signal.ITIMER_REAL, float(limit))
            function(json.loads(json.dumps(parameters["parameters"])), int(seed))
        finally:
            running[0] = False
            if use_alarm:
                signal.setitimer(signal.ITIMER_REAL, 0.0)
                signal.signal(signal.SIGALRM, previous)
    except _TimeLimitReached:
        status = "capped"
    except Exception as exc:  # noqa: BLE001 - a failing sampled trial still has a duration
        status, error = "failed", f"{type(exc).__name__}: {exc}"
    seconds = clock() - start
    if status == "capped":
        seconds = max(seconds, float(limit))
    return {"seconds": seconds, "status": status, "error": error}


def time_sample(
    sample: Sequence[Trial],
    registry: Mapping[str, str],
    *,
    workers: int | None = None,
    time_limit_s: float | None = DEFAULT_SAMPLE_TIME_LIMIT_S,
    progress: bool = True,
) -> list[SampleTiming]:
    """Run the sampled trials for real on local processes and return their timings (nothing is stored).

    Parameters
    ----------
    sample : sequence of Trial
        What :func:`sample_trials` chose.
    registry : Mapping[str, str]
        Experiment name -> ``"module:function"`` (the campaign's trial functions).
    workers : int, optional
        Local worker processes (default: the CPUs available; never more than the sample).
    time_limit_s : float or None, optional
        Stop a trial after this many seconds and count it as that (None: no limit).
    progress : bool, optional
        Show a progress bar on stderr.

    Returns
    -------
    list of SampleTiming
        In completion order.

    Raises
    ------
    InvalidParameterError
        For an experiment missing from the registry, or a bad worker count or time limit.
    KeyboardInterrupt
        On Ctrl-C, once the workers are stopped.
    """
    if time_limit_s is not None and (
        isinstance(time_limit_s, bool) or not isinstance(time_limit_s, (int, float)) or not time_limit_s > 0
    ):
        raise InvalidParameterError(argument_message("time_limit_s", "time_sample", "a number of seconds > 0 or None", time_limit_s))
    by_key = {trial.key: trial for trial in sample}
    tasks = []
    for trial in by_key.values():
        if trial.experiment not in registry:
            raise InvalidParameterError(
                argument_message("registry", "time_sample", f"a trial function for experiment {trial.experiment!r}",
                                 sorted(registry))
            )
        parameters = {"function": registry[trial.experiment], "parameters": trial.parameters, "time_limit_s": time_limit_s}
        tasks.append(("usnet_opt.campaign.estimate:timed_trial",
                      {"key": trial.key, "parameters": parameters, "seed": trial.seed}))
    if not tasks:
        return []
    count = min(workers if workers is not None else default_workers(), len(tasks))
    executor = get_executor("local", workers=count)
    timings: list[SampleTiming] = []
    bar = CampaignProgress(len(tasks), enabled=progress, description="estimate: timing the sample")
    try:
        with closing(executor.run(tasks)) as outcomes:
            for outcome in outcomes:
                trial = by_key[outcome["key"]]
                if outcome["status"] == "ok":
                    measured = json.loads(outcome["metrics_json"])
                    timing = SampleTiming(trial, float(measured["seconds"]), measured["status"], measured["error"])
                else:  # timed_trial itself failed (e.g. the trial's module does not import)
                    timing = SampleTiming(trial, float(outcome.get("wall_time_s") or 0.0), "failed", outcome["error"])
                timings.append(timing)
                bar.update("failed" if timing.status == "failed" else "ok")
    finally:
        bar.close()
    return timings


# -- extrapolation ----------------------------------------------------------------------------------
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
