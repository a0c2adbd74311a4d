"""Per-instance tables of the report: one flat table per experiment, as CSV and Parquet (issue 19).

:func:`instance_frame` turns the ok store records of one experiment into a flat DataFrame read
through the experiment's typed ``Record`` (:func:`reports.records.read_rows`' schema check):
one row per trial, or one row per planner and instance for the optimality-gap study (``gaps``)
and per method for the single destruction of Fig. 12 (``fig12``). Each row starts with the
trial's ``key`` and ``seed``; a scalar field of the record is a column of its own, a list or a
mapping is one column of JSON text (sorted keys), and the trial's parameters end the row as JSON
text. :func:`write_instance_tables` writes ``instances/<experiment>.csv`` and
``instances/<experiment>.parquet`` next to ``index.html``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from validation.experiments import record_type

__all__ = ["INSTANCE_FOLDER", "ITEM_FIELDS", "instance_frame", "item_fields", "write_instance_tables"]

#: The folder, next to ``index.html``, that holds the per-instance tables.
INSTANCE_FOLDER = "instances"



def item_fields() -> dict[str, tuple[str, str]]:
    """Experiments whose records hold one item per planner or method, as their declarations say
    (:attr:`validation.experiments.base.Experiment.items`): ``{experiment: (field, column)}``;
    each item becomes a row, named in ``column`` (a tuple of records carries the name in that
    field itself, a mapping by its key).

    Examples
    --------
    >>> item_fields()["gaps"]
    ('rows', 'planner')
    """
    from validation.experiments import declarations

    return {name: declaration.items for declaration in declarations() if declaration.items for name in declaration.names}


def __getattr__(name: str) -> Any:
    # ITEM_FIELDS follows the experiments' declarations (and register_experiment).
    if name == "ITEM_FIELDS":
        return item_fields()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _is_scalar(value: Any) -> bool:
    return value is None or isinstance(value, (bool, int, float, str))


def _cells(fields: Mapping[str, Any], *, containers: bool) -> dict[str, Any]:
    """The record's fields as cells: scalars as they are, lists and mappings as JSON text
    (or left out with ``containers=False``)."""
    out: dict[str, Any] = {}
    for name, value in fields.items():
        if _is_scalar(value):
            out[name] = value
        elif containers:
            out[name] = json.dumps(value, sort_keys=True, allow_nan=True)
    return out


def _items(experiment: str, record: Mapping[str, Any]) -> list[dict[str, Any]]:
    field, column = item_fields()[experiment]
    items = record[field]
    if isinstance(items, Mapping):
        return [{column: name, **_cells(item, containers=True)} for name, item in items.items()]
    return [_cells(item, containers=True) for item in items]


def instance_frame(records: Iterable[Mapping[str, Any]], experiment: str) -> pd.DataFrame:
    """The per-instance table of ``experiment`` from store records (other experiments and
    failed trials are skipped).

    Parameters
    ----------
    records : iterable of dict
        Store records as :meth:`usnet_opt.campaign.ResultStore.records` gives them.
    experiment : str
        An experiment's name (``validation.experiments.experiment_names()``).

    Returns
    -------
    pandas.DataFrame
        One row per trial (per item for the experiments of :func:`item_fields`): ``key``,
        ``seed``, the record's fields, ``parameters`` (JSON text). Empty (no columns) without
        records.

    Raises
    ------
    RecordSchemaError
        If an ok record's metrics do not have the fields of the experiment's record type.

    Examples
    --------
    >>> instance_frame([], "fig11").empty
    True
    """
    kind = record_type(experiment)
    items = item_fields().get(experiment)
    rows: list[dict[str, Any]] = []
    for stored in records:
        if stored.get("experiment") != experiment or stored.get("status", "ok") != "ok":
            continue
        # Through the typed record: a record of another schema fails here, as the figures do.
        record = kind.from_dict(stored["metrics"]).to_dict()
        head = {"key": stored.get("key"), "seed": stored.get("seed")}
        parameters = json.dumps(stored.get("parameters", {}), sort_keys=True)
        if items is not None:
            # The instance's scalars repeat on each item's row; its big arrays (positions) do not.
            instance = _cells({k: v for k, v in record.items() if k != items[0]}, containers=False)
            rows.extend({**head, **item, **instance, "parameters": parameters} for item in _items(experiment, record))
        else:
            rows.append({**head, **_cells(record, containers=True), "parameters": parameters})
    return pd.DataFrame(rows)


def write_instance_tables(
    records: Iterable[Mapping[str, Any]], out_dir: str | os.PathLike[str]
) -> dict[str, dict[str, Any]]:
    """Write ``instances/<experiment>.csv`` and ``.parquet`` under ``out_dir`` for every
    experiment with ok records.

    Parameters
    ----------
    records : iterable of dict
        Store records (any experiments and statuses).
    out_dir : str or os.PathLike
        The report's folder (``instances/`` is created in it).

    Returns
    -------
    dict
        ``{experiment: {"rows": int, "csv": Path, "parquet": Path}}``, in the catalogue's order;
        an experiment whose records do not have its record type's fields has
        ``{"rows": 0, "error": str}`` instead, and no files.
    """
    from validation.experiments import RecordSchemaError, experiment_names

    records = list(records)
    folder = Path(out_dir) / INSTANCE_FOLDER
    present = {r.get("experiment") for r in records if r.get("status", "ok") == "ok"}
    written: dict[str, dict[str, Any]] = {}
    for experiment in experiment_names():
        if experiment not in present:
            continue
        try:
            frame = instance_frame(records, experiment)
        except RecordSchemaError as exc:
            # Shown in the report beside the other tables, as a figure shows its error.
            written[experiment] = {"rows": 0, "error": str(exc)}
            continue
        folder.mkdir(parents=True, exist_ok=True)
        csv_path, parquet_path = folder / f"{experiment}.csv", folder / f"{experiment}.parquet"
        frame.to_csv(csv_path, index=False)
        frame.to_parquet(parquet_path, engine="pyarrow", index=False)
        written[experiment] = {"rows": len(frame), "csv": csv_path, "parquet": parquet_path}
    return written
