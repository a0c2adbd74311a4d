"""Censored statistics of the report's times: J_s of one-off runs and the times to reconnect of
general-UED runs, a run that did not heal being censored at its horizon (or at the next
destruction), never given it as its value (:func:`reports.statistics.censored_summary`).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from reports.records import number, series
from reports.statistics import CensoredSummary, censored_summary

__all__ = [
    "js_censored",
    "reconnection_censored",
    "reconnection_episodes",
    "time_to_heal",
]


def time_to_heal(record: Any) -> float | None:
    """J_s in steps of a healed one-off run, the toolkit's ``steps_to_connect``; None for a run
    that did not heal (censored at its horizon)."""
    return number(record.steps_to_connect) if record.healed else None


def js_censored(records: Iterable[Any]) -> CensoredSummary:
    """The censored summary of J_s [steps] over one-off records (:class:`one_off.Record`).

    A run that did not heal within its horizon T is censored at T, not given T as its value
    (:func:`reports.statistics.censored_summary`); with several horizons the summary is
    restricted to the smallest. Seeded: the same records give the same intervals.

    Parameters
    ----------
    records : iterable of validation.experiments.one_off.Record

    Returns
    -------
    reports.statistics.CensoredSummary
    """
    records = list(records)
    times = [time_to_heal(record) for record in records]
    horizon = min(float(record.horizon) for record in records)
    return censored_summary(times, [t is not None for t in times], horizon, seed=0)


def reconnection_episodes(record: Any) -> list[tuple[int, bool, int]]:
    """The times to reconnect of one general-UED run, one per destruction that disconnected it.

    After a destruction at step s that leaves more than one cluster, the time to reconnect is
    the first t > s with one cluster, minus s. The run is watched until the step before the
    next destruction (or until T); a run still disconnected then is censored there -- not
    given the window as its value.

    Parameters
    ----------
    record : validation.experiments.general_ued.Record

    Returns
    -------
    list of (time, reconnected, window)
        ``time``: steps to reconnect, or the censoring time (the steps watched) when not
        reconnected; ``window``: the steps watched.
    """
    clusters = series(record.clusters)
    last = len(clusters) - 1
    steps = sorted(int(step) for step, _ in record.events)
    out = []
    for i, start in enumerate(steps):
        if start > last or not clusters[start] > 1:  # NaN or one cluster: nothing to heal
            continue
        end = steps[i + 1] - 1 if i + 1 < len(steps) else last  # the next destruction hides a reconnection at its step
        window = end - start
        if window < 1:
            continue
        healed = np.nonzero(clusters[start + 1:end + 1] == 1)[0]
        out.append((int(healed[0]) + 1, True, window) if len(healed) else (window, False, window))
    return out


def reconnection_censored(records: Iterable[Any]) -> CensoredSummary | None:
    """The censored summary of the times to reconnect (:func:`reconnection_episodes`) of
    general-UED records; None when no destruction disconnected them.

    The restriction T is the longest window watched among the episodes; beyond a shorter
    window the Kaplan-Meier curve uses the episodes still watched (and is held at its last
    value beyond the last one). Seeded: the same records give the same intervals.
    """
    episodes = [episode for record in records for episode in reconnection_episodes(record)]
    if not episodes:
        return None
    horizon = max(window for _, _, window in episodes)
    return censored_summary([t for t, _, _ in episodes], [h for _, h, _ in episodes], horizon, seed=0)
