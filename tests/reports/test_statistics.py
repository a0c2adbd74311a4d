"""Known answers and properties of reports.statistics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reports import statistics as S
from usnet_opt.errors import InvalidParameterError


def test_wilson_known_answers():
    low, high = S.wilson_interval(0, 10)
    assert low == 0.0 and high == pytest.approx(0.2775, abs=1e-4)
    low, high = S.wilson_interval(10, 10)
    assert high == 1.0 and low == pytest.approx(1 - 0.2775, abs=1e-4)
    # 95% Wilson interval of 3/10 (Newcombe 1998, Table I: 0.1078 to 0.6032).
    assert S.wilson_interval(3, 10) == pytest.approx((0.1078, 0.6032), abs=1e-4)
    assert S.wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(InvalidParameterError):
        S.wilson_interval(11, 10)
    with pytest.raises(InvalidParameterError):
        S.wilson_interval(1, 10, confidence=1.0)


def test_shifted_geometric_mean():
    assert S.shifted_geometric_mean([1, 10, 100], shift=0) == pytest.approx(10.0)
    # shift 10 of [0, 90]: sqrt(10 * 100) - 10
    assert S.shifted_geometric_mean([0, 90], shift=10) == pytest.approx(math.sqrt(1000) - 10)
    # Timeouts (None, inf, above the cap) are scored at the cap.
    assert S.shifted_geometric_mean([None, math.inf, 500, 100], shift=0, cap=100) == pytest.approx(100.0)
    with pytest.raises(InvalidParameterError):
        S.shifted_geometric_mean([1, None])
    assert math.isnan(S.shifted_geometric_mean([]))


def test_restricted_mean_all_healed_is_the_plain_mean():
    times = [3, 7, 11, 40, 2]
    assert S.restricted_mean(times, [True] * 5, horizon=450) == pytest.approx(np.mean(times))


def test_restricted_mean_with_censoring_at_the_horizon_is_the_capped_mean():
    times = [3, None, 11, None, 2]
    healed = [t is not None for t in times]
    expected = np.mean([3, 450, 11, 450, 2])
    assert S.restricted_mean(times, healed, 450) == pytest.approx(expected)
    assert S.capped_mean(times, healed, 450) == pytest.approx(expected)


def test_restricted_mean_with_early_censoring_is_the_km_area():
    # Healed at 2 and 6, one censored at 4, T = 10: S = 1 on [0, 2), 2/3 on [2, 6), 0 after 6.
    value = S.restricted_mean([2, 4, 6], [True, False, True], horizon=10)
    assert value == pytest.approx(2 + 4 * 2 / 3)
    # The capped mean counts the run censored at 4 as T instead.
    assert S.capped_mean([2, 4, 6], [True, False, True], horizon=10) == pytest.approx(6.0)
    # A run that "healed" after the horizon did not heal within it.
    assert S.restricted_mean([500], [True], horizon=450) == 450.0


def test_kaplan_meier_and_median():
    t, s = S.kaplan_meier([2, 4, 6], [True, False, True], horizon=10)
    assert t.tolist() == [2.0, 6.0] and s == pytest.approx([2 / 3, 0.0])
    assert S.median_iqr([2, 4, 6], [True, False, True], horizon=10) == (6.0, 2.0, 6.0)
    # More than half censored: the median is "> T".
    summary = S.censored_summary([5, None, None], [True, False, False], horizon=450)
    assert summary.median is None and summary.median_text().startswith("> 450")


def test_performance_profile_at_one_is_the_share_of_wins():
    costs = {"a": [1.0, 5.0, 2.0, None], "b": [2.0, 1.0, 2.0, 3.0], "c": [4.0, 4.0, 8.0, None]}
    ratios = S.performance_ratios(costs)
    profile = S.performance_profile(ratios, [1.0, 2.0, 1e9])
    assert profile["a"][0] == pytest.approx(2 / 4)  # wins instance 0, ties instance 2
    assert profile["b"][0] == pytest.approx(3 / 4)
    assert profile["c"][0] == 0.0
    # Failures are never within any tau.
    assert profile["a"][-1] == pytest.approx(3 / 4) and profile["b"][-1] == 1.0
    assert np.all(np.diff(profile["c"]) >= 0)


def test_bootstrap_interval_is_seeded_and_covers_the_mean():
    rng = np.random.default_rng(1)
    values = rng.exponential(10.0, 60)
    first = S.bootstrap_interval(values, np.mean, seed=3)
    assert first == S.bootstrap_interval(values, np.mean, seed=3)
    assert first != S.bootstrap_interval(values, np.mean, seed=4)
    assert first[0] < np.mean(values) < first[1]
    assert all(math.isnan(v) for v in S.bootstrap_interval([1.0], np.mean))


def test_censored_summary_fields():
    times = [10, 20, None, 30, None]
    healed = [t is not None for t in times]
    s = S.censored_summary(times, healed, horizon=100, seed=0)
    assert (s.n, s.failures) == (5, 2)
    assert s.failure_interval == S.wilson_interval(2, 5)
    assert s.restricted_mean == pytest.approx((10 + 20 + 100 + 30 + 100) / 5) == s.capped_mean
    low, high = s.restricted_mean_interval
    assert 10 <= low <= s.restricted_mean <= high <= 100
    assert (s.median, s.q1, s.q3) == (30.0, 20.0, None)
    assert s.failures_text() == "2/5 [12, 77%]"


_runs = st.lists(st.tuples(st.integers(0, 500), st.booleans()), min_size=2, max_size=25)


@settings(deadline=None, max_examples=40, derandomize=True)
@given(_runs, st.integers(1, 450))
def test_restricted_mean_is_within_zero_and_the_horizon(runs, horizon):
    times, healed = zip(*runs)
    value = S.restricted_mean(times, healed, horizon)
    assert 0.0 <= value <= horizon + 1e-9
    # Never above the capped mean: early censoring only moves mass to later *observed* times.
    assert value <= S.capped_mean([min(t, horizon) for t in times], healed, horizon) + 1e-9


@settings(deadline=None, max_examples=15, derandomize=True)
@given(_runs, st.integers(1, 450))
def test_intervals_contain_their_estimates(runs, horizon):
    times, healed = zip(*runs)
    s = S.censored_summary(times, healed, horizon, n_resamples=300)
    low, high = s.failure_interval
    assert low <= s.failures / s.n <= high
    low, high = s.restricted_mean_interval
    assert low - 1e-9 <= s.restricted_mean <= high + 1e-9 or np.isnan(low)


@settings(deadline=None, max_examples=60, derandomize=True)
@given(st.lists(_runs, min_size=1, max_size=6).filter(lambda rows: len({len(r) for r in rows}) == 1), st.integers(1, 450))
def test_the_batched_restricted_mean_is_the_kaplan_meier_one_row_by_row(rows, horizon):
    # Ties between healings and censorings, runs past the horizon: each row as restricted_mean has it.
    cleaned = [S._censored_arrays(*zip(*row), horizon) for row in rows]
    times = np.stack([t for t, _ in cleaned])
    events = np.stack([e for _, e in cleaned])
    expected = [S.restricted_mean(t, e, horizon) for t, e in cleaned]
    assert S._restricted_means(times, events, horizon) == pytest.approx(expected, rel=1e-12, abs=1e-9)


def test_the_summary_interval_is_the_one_resample_at_a_time_bootstrap():
    # The summary evaluates its resamples in one batch; the interval is the one a per-resample
    # evaluation of restricted_mean gives on the same resamples.
    times = [12, 40, None, 7, 7, 300, None, 55, 90, 18]
    healed = [t is not None for t in times]
    t, event = S._censored_arrays(times, healed, 450)
    one_by_one = S.bootstrap_interval((t, event.astype(float)), lambda tt, ff: S.restricted_mean(tt, ff > 0.5, 450), seed=5)
    assert S.censored_summary(times, healed, 450, seed=5).restricted_mean_interval == pytest.approx(one_by_one, rel=1e-12)
