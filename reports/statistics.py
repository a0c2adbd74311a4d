"""Statistics for runs capped at a horizon, and the solver-benchmark summaries the reports use.

A restoration run either heals (the remaining UAVs form one cluster) within its horizon T or it
does not. A run that does not heal is *censored* at T: all we know is that its time to heal
exceeds T. Averaging it in as T (the paper's convention, kept here as :func:`capped_mean`) mixes
a bound with measurements; the censoring-aware summaries are

* the failures k/n with a Wilson interval (:func:`wilson_interval`),
* the restricted mean up to T (:func:`restricted_mean`): the area under the Kaplan-Meier curve
  of "not yet healed" on [0, T], with a percentile-bootstrap interval
  (:func:`bootstrap_interval`),
* the Kaplan-Meier median and quartiles (:func:`median_iqr`), undefined ("> T") when the curve
  does not fall that far within T,

gathered by :func:`censored_summary`. :func:`shifted_geometric_mean` and
:func:`performance_profile` are the usual solver-benchmark summaries (Dolan and Moré 2002).

Every function is pure NumPy/SciPy; the random ones take ``seed``.

References
----------
.. [1] E. L. Kaplan and P. Meier, "Nonparametric estimation from incomplete observations",
   J. Amer. Statist. Assoc. 53 (1958).
.. [2] P. Royston and M. K. B. Parmar, "Restricted mean survival time: an alternative to the
   hazard ratio", BMC Med. Res. Methodol. 13 (2013).
.. [3] E. B. Wilson, "Probable inference, the law of succession, and statistical inference",
   J. Amer. Statist. Assoc. 22 (1927).
.. [4] E. D. Dolan and J. J. Moré, "Benchmarking optimization software with performance
   profiles", Math. Program. 91 (2002).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from usnet_opt.errors import InvalidParameterError, parameter_message

__all__ = [
    "wilson_interval",
    "shifted_geometric_mean",
    "kaplan_meier",
    "restricted_mean",
    "capped_mean",
    "bootstrap_interval",
    "median_iqr",
    "performance_ratios",
    "performance_profile",
    "CensoredSummary",
    "censored_summary",
]


def _check_confidence(confidence: float, caller: str) -> float:
    confidence = float(confidence)
    if not 0.0 < confidence < 1.0:
        raise InvalidParameterError(parameter_message("confidence", caller, "in (0, 1)", confidence))
    return confidence


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion ``successes / n``.

    Unlike the normal ("Wald") interval it stays inside [0, 1] and is not empty at 0/n or n/n,
    which is where failure counts of restoration runs usually sit.

    Parameters
    ----------
    successes : int
        Number of successes (for failures k/n: k), ``0 <= successes <= n``.
    n : int
        Number of trials, ``n >= 0``.
    confidence : float, default 0.95
        Two-sided confidence level in (0, 1).

    Returns
    -------
    (low, high) : tuple of float
        The interval; ``(0.0, 1.0)`` when ``n == 0`` (no information).

    Raises
    ------
    InvalidParameterError
        If the counts or the confidence are out of range.

    References
    ----------
    .. [1] Wilson (1927), see the module's references.

    Examples
    --------
    >>> low, high = wilson_interval(0, 10)
    >>> round(low, 3), round(high, 3)
    (0.0, 0.278)
    >>> tuple(round(v, 3) for v in wilson_interval(5, 10))
    (0.237, 0.763)
    """
    confidence = _check_confidence(confidence, "wilson_interval")
    if n < 0 or not 0 <= successes <= n:
        raise InvalidParameterError(parameter_message("successes", "wilson_interval", f"in [0, n] with n >= 0 (n = {n})", successes))
    if n == 0:
        return 0.0, 1.0
    z = float(stats.norm.ppf(0.5 + confidence / 2))
    p = successes / n
    denominator = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denominator
    # At 0/n and n/n the end is exactly 0 or 1; only rounding would say otherwise.
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high


def shifted_geometric_mean(values: Iterable[Any], shift: float = 1.0, *, cap: float | None = None) -> float:
    """The shifted geometric mean ``exp(mean(log(v + shift))) - shift``.

    The shift keeps tiny values (a solve in 0.01 s against one in 0.02 s) from dominating the
    mean; state it with the number. With ``cap`` (a time limit), timeouts -- values that are
    None, NaN, infinite or above the cap -- are scored at the cap, as solver benchmarks do.

    Parameters
    ----------
    values : iterable of float or None
        Non-negative values (times, steps).
    shift : float, default 1.0
        The shift, ``shift >= 0``; with 0 values must be positive.
    cap : float, optional
        The limit at which timeouts are scored. Without it a non-finite value is an error.

    Returns
    -------
    float
        NaN for no values.

    Raises
    ------
    InvalidParameterError
        If a value is negative (or zero with ``shift == 0``), or non-finite without a cap.

    Examples
    --------
    >>> round(shifted_geometric_mean([1, 10, 100], shift=0), 6)
    10.0
    >>> round(shifted_geometric_mean([0.5, None], shift=1, cap=3), 3)
    1.449
    """
    if shift < 0:
        raise InvalidParameterError(parameter_message("shift", "shifted_geometric_mean", ">= 0", shift))
    scored = []
    for value in values:
        v = math.nan if value is None else float(value)
        if not math.isfinite(v) or (cap is not None and v > cap):
            if cap is None:
                raise InvalidParameterError(parameter_message("values", "shifted_geometric_mean", "finite (or pass cap)", value))
            v = float(cap)
        scored.append(v)
    if not scored:
        return math.nan
    array = np.asarray(scored, dtype=float) + shift
    if np.any(array <= 0):
        raise InvalidParameterError(parameter_message("values", "shifted_geometric_mean", "> -shift", float(array.min() - shift)))
    return float(np.exp(np.mean(np.log(array))) - shift)


def _censored_arrays(times: Iterable[Any], healed: Iterable[Any], horizon: float) -> tuple[np.ndarray, np.ndarray]:
    """Times and event flags with everything censored at ``horizon`` at the latest.

    A run not healed has its censoring time in ``times`` (None or NaN: the horizon); a run that
    "healed" after the horizon did not heal within it.
    """
    horizon = float(horizon)
    if not math.isfinite(horizon) or horizon <= 0:
        raise InvalidParameterError(parameter_message("horizon", "restricted_mean", "finite and > 0", horizon))
    flags = np.asarray([bool(h) for h in healed], dtype=bool)
    raw = [math.nan if t is None else float(t) for t in times]
    if len(raw) != len(flags):
        raise InvalidParameterError(parameter_message("healed", "restricted_mean", f"as long as times ({len(raw)})", len(flags)))
    t = np.asarray(raw, dtype=float)
    if np.any(flags & ~np.isfinite(t)):
        raise InvalidParameterError(parameter_message("times", "restricted_mean", "finite for healed runs", "NaN or None"))
    t = np.where(np.isfinite(t), t, horizon)
    if np.any(t < 0):
        raise InvalidParameterError(parameter_message("times", "restricted_mean", ">= 0", float(t.min())))
    late = t > horizon
    return np.minimum(t, horizon), flags & ~late


def kaplan_meier(times: Iterable[Any], healed: Iterable[Any], horizon: float) -> tuple[np.ndarray, np.ndarray]:
    """The Kaplan-Meier estimate of S(t) = P(not yet healed after t), on [0, horizon].

    Parameters
    ----------
    times : iterable of float or None
        Time to heal of a healed run; censoring time of a run that did not heal (None: the
        horizon). Times above the horizon are censored at it.
    healed : iterable of bool
        Whether each run healed (the event was observed).
    horizon : float
        T, the end of observation.

    Returns
    -------
    (event_times, survival) : tuple of ndarray
        The distinct healing times in increasing order and S just after each: S(t) is 1 before
        the first and ``survival[i]`` on ``[event_times[i], event_times[i+1])``. Empty arrays
        when no run healed (S = 1 on [0, T]).

    Examples
    --------
    >>> t, s = kaplan_meier([1, 2, 2, None], [True, True, True, False], horizon=5)
    >>> t.tolist(), s.tolist()
    ([1.0, 2.0], [0.75, 0.25])
    """
    t, event = _censored_arrays(times, healed, horizon)
    event_times = np.unique(t[event])
    survival = np.empty(len(event_times))
    current = 1.0
    for i, time in enumerate(event_times):
        at_risk = np.count_nonzero(t >= time)
        current *= 1.0 - np.count_nonzero((t == time) & event) / at_risk
        survival[i] = current
    return event_times, survival


def restricted_mean(times: Iterable[Any], healed: Iterable[Any], horizon: float) -> float:
    """The restricted mean time to heal up to T (restricted mean survival time, RMST).

    RMST(T) = integral over [0, T] of the Kaplan-Meier estimate of S(t), the probability of
    "not yet healed" after t: the expected ``min(time to heal, T)``. It is defined whatever the
    share censored, and it says what it is -- a mean restricted to T -- instead of passing a
    bound off as a measurement.

    When every run that did not heal is censored at the horizon itself (the case of a fixed
    horizon, as in the paper's runs), the Kaplan-Meier curve is the empirical one and the
    restricted mean equals the plain mean of ``min(time, T)`` with unhealed runs at T -- the
    same number as the paper's capped mean (:func:`capped_mean`). With earlier censoring (a run
    observed for less than T, e.g. until the next destruction) the estimate redistributes the
    censored runs' mass over the later healing times, and beyond the last observed time the
    curve is held at its last value.

    Parameters
    ----------
    times : iterable of float or None
        Time to heal of a healed run; censoring time of a run that did not heal (None: T).
    healed : iterable of bool
    horizon : float
        T.

    Returns
    -------
    float
        In the unit of ``times``; NaN for no runs.

    See Also
    --------
    kaplan_meier, capped_mean, censored_summary

    References
    ----------
    .. [1] Royston and Parmar (2013), see the module's references.

    Examples
    --------
    >>> restricted_mean([10, 20, 30], [True, True, True], horizon=450)
    20.0
    >>> restricted_mean([10, None], [True, False], horizon=450)  # (10 + 450) / 2
    230.0
    >>> restricted_mean([10, 5], [True, False], horizon=20)  # censored at 5: S = 0 after 10
    10.0
    """
    t, event = _censored_arrays(times, healed, horizon)
    if len(t) == 0:
        return math.nan
    event_times, survival = kaplan_meier(t, event, horizon)
    # S is a step function: 1 up to the first healing time, survival[i] after event_times[i].
    edges = np.concatenate(([0.0], event_times, [float(horizon)]))
    heights = np.concatenate(([1.0], survival))
    return float(np.sum(heights * np.diff(edges)))


def _restricted_means(times: np.ndarray, events: np.ndarray, horizon: float) -> np.ndarray:
    """:func:`restricted_mean` of every row at once: ``times`` and ``events`` of shape (..., n),
    already censored at ``horizon`` (:func:`_censored_arrays`).

    Sorted by time with the healings before the censorings at a tie, the i-th run of a row
    (0-based) has n - i runs at risk, so the Kaplan-Meier curve after it is the running product
    of ``1 - event_i / (n - i)``: at a time with d healings among r at risk the d factors
    telescope to (r - d) / r, the estimate :func:`kaplan_meier` computes time by time. The
    restricted mean is the area under that step function up to the horizon. The bootstrap of
    :func:`censored_summary` evaluates its 2,000 resamples in one call of this instead of 2,000
    Python-level Kaplan-Meier loops.
    """
    order = np.lexsort((~events, times), axis=-1)
    ordered_times = np.take_along_axis(times, order, axis=-1)
    ordered_events = np.take_along_axis(events, order, axis=-1)
    n = times.shape[-1]
    at_risk = np.arange(n, 0, -1, dtype=float)
    survival = np.cumprod(1.0 - ordered_events / at_risk, axis=-1)
    ends = np.concatenate([ordered_times[..., 1:], np.full(times.shape[:-1] + (1,), float(horizon))], axis=-1)
    return ordered_times[..., 0] + np.sum(survival * (ends - ordered_times), axis=-1)


def capped_mean(times: Iterable[Any], healed: Iterable[Any], horizon: float) -> float:
    """The paper's convention: the plain mean with a run that did not heal counted as T.

    Kept to compare with the paper's numbers; see :func:`restricted_mean` for what it equals
    and why it is reported as a restricted mean.

    Examples
    --------
    >>> capped_mean([10, None], [True, False], horizon=450)
    230.0
    """
    flags = [bool(h) for h in healed]
    values = [float(t) if h else float(horizon) for t, h in zip(times, flags)]
    return float(np.mean(values)) if values else math.nan


def bootstrap_interval(
    values: Any,
    statistic: Callable[..., float],
    *,
    n_resamples: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
    vectorized: bool = False,
) -> tuple[float, float]:
    """A percentile-bootstrap confidence interval of ``statistic`` (:func:`scipy.stats.bootstrap`).

    Parameters
    ----------
    values : array_like or tuple of array_like
        One sample, or a tuple of equally long samples resampled together (paired: the same
        indices for each), e.g. ``(times, healed)``.
    statistic : callable
        ``statistic(sample)`` or ``statistic(*samples)`` -> float.
    n_resamples : int, default 2000
    confidence : float, default 0.95
    seed : int, default 0
        Seed of the resampling: the same data give the same interval.
    vectorized : bool, default False
        ``statistic`` takes samples of shape (..., n) and an ``axis=-1`` keyword and returns one
        value per row: all resamples are then evaluated in one call (the same resamples, so the
        same interval as the one-by-one evaluation, up to rounding).

    Returns
    -------
    (low, high) : tuple of float
        ``(nan, nan)`` with fewer than two observations; ``(v, v)`` when every resample gives
        the same value v.

    Examples
    --------
    >>> low, high = bootstrap_interval([1.0, 2.0, 3.0, 4.0, 5.0], lambda x: float(sum(x) / len(x)))
    >>> 1.0 <= low < 3.0 < high <= 5.0
    True
    >>> bootstrap_interval([2.0, 2.0, 2.0], lambda x: float(max(x)))
    (2.0, 2.0)
    """
    confidence = _check_confidence(confidence, "bootstrap_interval")
    samples = tuple(np.asarray(v) for v in values) if isinstance(values, tuple) else (np.asarray(values),)
    n = len(samples[0])
    if any(len(s) != n for s in samples):
        raise InvalidParameterError(parameter_message("values", "bootstrap_interval", "samples of equal length",
                                                      [len(s) for s in samples]))
    if n < 2:
        return math.nan, math.nan
    whole = float(statistic(*samples, axis=-1) if vectorized else statistic(*samples))
    # scipy's percentile interval warns on a degenerate bootstrap distribution; the answer is
    # then exact, so give it without the warning.
    if all(np.all(s == s[0]) for s in samples):
        return whole, whole
    result = stats.bootstrap(
        samples,
        statistic if vectorized else (lambda *resampled: float(statistic(*resampled))),
        n_resamples=n_resamples,
        confidence_level=confidence,
        method="percentile",
        paired=True,
        vectorized=vectorized,
        rng=np.random.default_rng(seed),
    )
    low, high = float(result.confidence_interval.low), float(result.confidence_interval.high)
    return low, high


def _km_quantile(event_times: np.ndarray, survival: np.ndarray, p: float) -> float | None:
    """The smallest t with S(t) <= 1 - p, or None when S stays above within the horizon."""
    below = np.nonzero(survival <= 1.0 - p + 1e-12)[0]
    return float(event_times[below[0]]) if len(below) else None


def median_iqr(times: Iterable[Any], healed: Iterable[Any], horizon: float) -> tuple[float | None, float | None, float | None]:
    """The Kaplan-Meier median time to heal and its quartiles.

    The q-quantile is the smallest t with S(t) <= 1 - q. When more than a share q of the runs
    have not healed by T the curve never gets there and the quantile is None: all one can say
    is "> T".

    Parameters
    ----------
    times, healed, horizon
        As in :func:`restricted_mean`.

    Returns
    -------
    (median, q1, q3) : tuple of float or None

    Examples
    --------
    >>> median_iqr([1, 2, 3, 4], [True] * 4, horizon=10)
    (2.0, 1.0, 3.0)
    >>> median_iqr([1, None, None, None], [True, False, False, False], horizon=10)
    (None, 1.0, None)
    """
    event_times, survival = kaplan_meier(times, healed, horizon)
    return (_km_quantile(event_times, survival, 0.5), _km_quantile(event_times, survival, 0.25),
            _km_quantile(event_times, survival, 0.75))


def performance_ratios(values_by_method: Mapping[str, Sequence[Any]]) -> dict[str, np.ndarray]:
    """Dolan-Moré performance ratios: each method's value over the best on each instance.

    Parameters
    ----------
    values_by_method : mapping of str to sequence of float or None
        The cost (time, J_s) of each method on the same instances, in the same order; a failure
        is None, NaN or infinity. Costs must be positive.

    Returns
    -------
    dict of str to ndarray
        Ratios >= 1; infinity for a failure, and for every method on an instance no method solved.

    Examples
    --------
    >>> ratios = performance_ratios({"a": [1, 4, None], "b": [2, 2, 3]})
    >>> ratios["a"].tolist(), ratios["b"].tolist()
    ([1.0, 2.0, inf], [2.0, 1.0, 1.0])
    """
    names = list(values_by_method)
    if not names:
        return {}
    rows = [[math.inf if v is None else float(v) for v in values_by_method[name]] for name in names]
    if len({len(r) for r in rows}) != 1:
        raise InvalidParameterError(parameter_message("values_by_method", "performance_ratios",
                                                      "sequences of equal length", [len(r) for r in rows]))
    matrix = np.asarray(rows, dtype=float)
    matrix[~np.isfinite(matrix)] = math.inf
    if np.any(matrix <= 0):
        raise InvalidParameterError(parameter_message("values_by_method", "performance_ratios", "> 0", float(matrix.min())))
    best = matrix.min(axis=0)
    with np.errstate(invalid="ignore"):
        ratios = np.where(np.isfinite(best), matrix / best, math.inf)
    return {name: ratios[i] for i, name in enumerate(names)}


def performance_profile(ratios_by_method: Mapping[str, Sequence[Any]], taus: Iterable[float]) -> dict[str, np.ndarray]:
    """Dolan-Moré performance profiles: per method, the share of instances with ratio <= tau.

    Parameters
    ----------
    ratios_by_method : mapping of str to sequence of float or None
        Performance ratios (:func:`performance_ratios`); a failure (None, NaN) counts as an
        infinite ratio, never within any tau.
    taus : iterable of float
        Where to evaluate the profile (tau >= 1).

    Returns
    -------
    dict of str to ndarray
        rho_s(tau) for each tau, in [0, 1]. At tau = 1 it is the share of instances the method
        wins (ties count for each tied method).

    References
    ----------
    .. [1] Dolan and Moré (2002), see the module's references.

    Examples
    --------
    >>> profile = performance_profile({"a": [1.0, 2.0, None], "b": [2.0, 1.0, 1.0]}, [1, 2, 10])
    >>> profile["a"].round(3).tolist(), profile["b"].round(3).tolist()
    ([0.333, 0.667, 0.667], [0.667, 1.0, 1.0])
    """
    grid = np.asarray(list(taus), dtype=float)
    out = {}
    for name, ratios in ratios_by_method.items():
        r = np.asarray([math.inf if v is None else float(v) for v in ratios], dtype=float)
        r[np.isnan(r)] = math.inf
        out[name] = (r[None, :] <= grid[:, None]).mean(axis=1) if len(r) else np.full(len(grid), math.nan)
    return out


@dataclass(frozen=True)
class CensoredSummary:
    """Summary of times to heal capped at a horizon (:func:`censored_summary`).

    Attributes
    ----------
    n : int
        Runs.
    failures : int
        Runs that did not heal within the horizon (k of k/n).
    failure_interval : (float, float)
        Wilson 95% interval of the failure share k/n.
    horizon : float
        T.
    restricted_mean : float
        Restricted mean time to heal up to T (:func:`restricted_mean`).
    restricted_mean_interval : (float, float)
        Its percentile-bootstrap 95% interval ((nan, nan) for fewer than two runs).
    median, q1, q3 : float or None
        Kaplan-Meier median and quartiles; None means "> T".
    capped_mean : float
        The paper's convention: the plain mean, unhealed runs counted as T (:func:`capped_mean`).
    """

    n: int
    failures: int
    failure_interval: tuple[float, float]
    horizon: float
    restricted_mean: float
    restricted_mean_interval: tuple[float, float]
    median: float | None
    q1: float | None
    q3: float | None
    capped_mean: float

    def failures_text(self) -> str:
        """``"k/n [low, high]"``, the Wilson interval in per cent, e.g. ``"0/10 [0, 28%]"``."""
        low, high = self.failure_interval
        return f"{self.failures}/{self.n} [{100 * low:.0f}, {100 * high:.0f}%]"

    def restricted_mean_text(self, digits: int = 1) -> str:
        """``"mean [low, high]"``; the interval is left out when undefined."""
        low, high = self.restricted_mean_interval
        if math.isnan(self.restricted_mean):
            return "\u2013"
        if math.isnan(low):
            return f"{self.restricted_mean:.{digits}f}"
        return f"{self.restricted_mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"

    def median_text(self, digits: int = 0) -> str:
        """``"median [q1, q3]"``, ``"> T"`` for a quantile the curve does not reach within T."""
        def one(value: float | None) -> str:
            return f"> {self.horizon:g}" if value is None else f"{value:.{digits}f}"
        return f"{one(self.median)} [{one(self.q1)}, {one(self.q3)}]"


def censored_summary(times: Iterable[Any], healed: Iterable[Any], horizon: float, seed: int = 0, *,
                     n_resamples: int = 2000, confidence: float = 0.95) -> CensoredSummary:
    """Failures k/n, restricted mean with its bootstrap interval, median and quartiles, and the
    paper's capped mean of times to heal capped at ``horizon``.

    Parameters
    ----------
    times, healed, horizon
        As in :func:`restricted_mean`.
    seed : int, default 0
        Seed of the bootstrap.
    n_resamples : int, default 2000
    confidence : float, default 0.95
        Level of both intervals.

    Returns
    -------
    CensoredSummary

    Examples
    --------
    >>> s = censored_summary([10, 20, None, 30], [True, True, False, True], horizon=450)
    >>> s.n, s.failures, s.restricted_mean, s.capped_mean, s.median
    (4, 1, 127.5, 127.5, 20.0)
    >>> s.failures_text(), s.median_text()
    ('1/4 [5, 70%]', '20 [10, 30]')
    """
    t, event = _censored_arrays(times, healed, horizon)
    n = len(t)
    failures = int(n - np.count_nonzero(event))
    flags = event.astype(float)
    interval = bootstrap_interval((t, flags), lambda tt, ff, axis=-1: _restricted_means(tt, ff > 0.5, horizon),
                                  n_resamples=n_resamples, confidence=confidence, seed=seed, vectorized=True)
    median, q1, q3 = median_iqr(t, event, horizon)
    return CensoredSummary(
        n=n,
        failures=failures,
        failure_interval=wilson_interval(failures, n, confidence) if n else (0.0, 1.0),
        horizon=float(horizon),
        restricted_mean=restricted_mean(t, event, horizon),
        restricted_mean_interval=interval,
        median=median,
        q1=q1,
        q3=q3,
        capped_mean=capped_mean(t, event, horizon),
    )
