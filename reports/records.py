"""The store's records, read as the experiments' typed records: what figures and tables draw on.

A store record (:meth:`usnet_opt.campaign.ResultStore.records`) holds the trial function's
metrics as JSON; :func:`read_rows` turns the ok records of one experiment into :class:`Row` objects
whose ``record`` is that experiment's ``Record`` (e.g. :class:`validation.experiments.one_off.Record`
for ``"fig11"``). Reading goes through ``Record.from_dict``, which refuses a missing or unknown
field: a record of another schema makes its figure show the error instead of drawing nothing.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from validation.experiments import ExperimentRecord, record_type

__all__ = ["Row", "read_rows", "number", "finite_mean", "js_steps", "series"]


@dataclass(frozen=True)
class Row:
    """One ok trial: its typed record and its seed.

    Attributes
    ----------
    record : ExperimentRecord
        The experiment's ``Record`` of the trial's metrics.
    seed : int or None
        The trial's seed (runs of two methods with the same destroyed count and seed faced the
        same destruction).
    """

    record: Any
    seed: int | None


def read_rows(records: Iterable[Mapping[str, Any]] | None, experiment: str) -> list[Row]:
    """The ok records of ``experiment`` among ``records`` (others are skipped), typed.

    Parameters
    ----------
    records : iterable of dict
        Store records (the whole store may be passed).
    experiment : str
        An experiment's name (``validation.experiments.experiment_names()``).

    Returns
    -------
    list of Row

    Raises
    ------
    RecordSchemaError
        If an ok record's metrics do not have the fields of the experiment's record type.
    """
    kind: type[ExperimentRecord] = record_type(experiment)
    out = []
    for stored in records or ():
        if stored.get("experiment") != experiment or stored.get("status", "ok") != "ok":
            continue
        out.append(Row(kind.from_dict(stored["metrics"]), stored.get("seed")))
    return out


def number(value: Any) -> float | None:
    """A finite float, or None (None, NaN, infinity, non-numbers).

    Examples
    --------
    >>> number(3), number(None), number(float("nan")), number(True)
    (3.0, None, None, None)
    """
    if value is None or isinstance(value, bool):
        return None
    try:
        result = float(value)
    except (TypeError, ValueError):
        return None
    return result if math.isfinite(result) else None


def finite_mean(values: Iterable[Any]) -> float | None:
    """The mean of the finite numbers among ``values``; None when there is none."""
    finite = [v for v in (number(value) for value in values) if v is not None]
    return sum(finite) / len(finite) if finite else None


def js_steps(record: Any) -> float:
    """J_s in steps of a one-off record, the toolkit's ``steps_to_connect`` (the first step after
    the moves at which the remaining UAVs are one cluster); a run that did not heal counts as its
    horizon T (the paper's capped convention)."""
    value = number(record.steps_to_connect) if record.healed else None
    return float(record.horizon) if value is None else value


def series(values: Iterable[Any] | None) -> np.ndarray:
    """A stored list of numbers as floats, None (or anything not finite) as NaN (a gap in a line)."""
    return np.array([np.nan if number(v) is None else float(v) for v in values or ()], dtype=float)
