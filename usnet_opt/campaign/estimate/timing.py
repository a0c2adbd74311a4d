"""The estimate's timings: sampled trials run for real, each under a time limit, nothing stored.

:func:`time_sample` runs the sampled trials on local worker processes through
:func:`timed_trial`, which times another trial function under an alarm. A trial stopped by the
time limit counts as the limit (status ``"capped"``): the estimate is then a lower bound.
"""

from __future__ import annotations

import json
import math
import signal
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from contextlib import closing
from dataclasses import dataclass
from typing import Any

from usnet_opt.campaign.executors import default_workers, get_executor, resolve_function
from usnet_opt.campaign.progress import CampaignProgress
from usnet_opt.campaign.trial import Trial
from usnet_opt.errors import InvalidParameterError, argument_message

__all__ = ["DEFAULT_SAMPLE_TIME_LIMIT_S", "SAMPLE_STATUSES", "SampleTiming", "timed_trial", "time_sample"]

#: Default time limit of one sampled trial (seconds): beyond it the trial is stopped and counted
#: as the limit, so one very slow trial cannot make the estimate itself slow.
DEFAULT_SAMPLE_TIME_LIMIT_S = 60.0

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
        tasks.append(("usnet_opt.campaign.estimate.timing:timed_trial",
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


