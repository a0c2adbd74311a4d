"""Tables of the report, as pandas DataFrames built from stored campaign records only.

* :func:`js_summary` -- J_s per method and destroyed count (Fig. 11);
* :func:`jc_summary` -- J_c per method and information (Figs. 15-16);
* :func:`online_times` -- on-line time per step and planning time per method (Fig. 17);
* :func:`gap_frame` / :func:`gap_summary` -- the optimality-gap rows, flattened, and their
  per-planner summary (:func:`validation.gaps.summarise_gaps`);
* :func:`claims_table` -- the claims ledger (records of experiment ``"claims"``);
* :func:`failed_trials` -- every failed trial with its error text;
* :func:`provenance` -- what produced a set of records (profile, presets, seeds, versions).

Like :mod:`reports.figures`, each function takes the store's records (the whole store may be
passed; other experiments are ignored), reads their metrics as the experiments' typed records
(:func:`reports.records.read_rows`) and says how None values are counted.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
import pandas as pd

from reports.figures import _method_order, method_label
from reports.records import js_steps, number, read_rows
from usnet_opt.errors import InvalidParameterError, parameter_message

__all__ = [
    "VERDICTS",
    "js_summary",
    "js_summary_wide",
    "jc_summary",
    "online_times",
    "gap_frame",
    "gap_summary",
    "claims_table",
    "failed_trials",
    "provenance",
    "format_seeds",
]

#: The verdicts of the claims ledger, in the order the report lists them.
VERDICTS = ("holds", "holds with correction", "fails", "not reproducible", "not checkable")


def js_summary(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """J_s per method and destroyed count from the Fig. 11 records.

    Returns
    -------
    pandas.DataFrame
        Columns ``method, destroyed, runs, healed, mean_J_s_steps, min_J_s_steps,
        max_J_s_steps, mean_J_s_m``. J_s in steps is the published script's convention, a run
        that did not heal counting as its horizon T (by default
        :data:`usnet_opt.params.DEFAULT_HORIZON_STEPS`); ``mean_J_s_m`` is over healed runs only
        (a run that did not heal has no displacement at connection).
    """
    table: dict[tuple[str, int], list] = {}
    for row in read_rows(records, "fig11"):
        table.setdefault((row.record.label, row.record.destroyed), []).append(row.record)
    out = []
    for method in _method_order({m for m, _ in table}):
        for destroyed in sorted(k for m, k in table if m == method):
            rows = table[(method, destroyed)]
            steps = [js_steps(row) for row in rows]
            metres = [v for v in (number(row.max_displacement_m) for row in rows) if v is not None]
            out.append(
                {
                    "method": method,
                    "destroyed": destroyed,
                    "runs": len(rows),
                    "healed": sum(1 for row in rows if row.healed),
                    "mean_J_s_steps": float(np.mean(steps)),
                    "min_J_s_steps": float(np.min(steps)),
                    "max_J_s_steps": float(np.max(steps)),
                    "mean_J_s_m": float(np.mean(metres)) if metres else None,
                }
            )
    return pd.DataFrame(out, columns=["method", "destroyed", "runs", "healed", "mean_J_s_steps", "min_J_s_steps",
                                      "max_J_s_steps", "mean_J_s_m"])


def js_summary_wide(records: Iterable[Mapping[str, Any]], *, unit: str = "steps") -> pd.DataFrame:
    """:func:`js_summary` as one row per destroyed count and one column per method -- the
    tables printed in the report.

    Parameters
    ----------
    records : iterable of dict
        Store records.
    unit : {"steps", "m"}
        ``"steps"``: cells ``"mean J_s [steps] (healed/runs)"`` (not healed counts as T);
        ``"m"``: cells ``"mean J_s [m]"`` over healed runs (an en dash when none healed).
    """
    if unit not in ("steps", "m"):
        raise InvalidParameterError(parameter_message("unit", "js_summary_wide", "'steps' or 'm'", unit))
    frame = js_summary(records)
    if frame.empty:
        return pd.DataFrame()
    if unit == "steps":
        cells = [f"{mean:.1f} ({healed}/{runs})" for mean, healed, runs in zip(frame["mean_J_s_steps"], frame["healed"], frame["runs"])]
    else:
        cells = ["\u2013" if mean is None or mean != mean else f"{mean:.1f}" for mean in frame["mean_J_s_m"]]
    wide = frame.assign(cell=cells).pivot(index="destroyed", columns="method", values="cell")
    wide = wide[[m for m in _method_order(wide.columns)]]
    wide.columns = [method_label(m) for m in wide.columns]
    return wide.reset_index()


def jc_summary(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """J_c per method and information (Figs. 15-16) over the general-UED scenarios.

    Returns
    -------
    pandas.DataFrame
        ``method, information, scenarios, mean_J_c, median_J_c, min_J_c, max_J_c,
        mean_steps_connected``; J_c is J_c^G for ``information == "global"``.
    """
    groups: dict[tuple[str, str], list] = {}
    for row in read_rows(records, "fig15_16"):
        groups.setdefault((row.record.information, row.record.label), []).append(row.record)
    out = []
    for information in ("global", "monitoring", *sorted({i for i, _ in groups} - {"global", "monitoring"})):
        for method in _method_order({m for i, m in groups if i == information}):
            rows = groups[(information, method)]
            values = [v for v in (number(row.J_c) for row in rows) if v is not None]
            connected = [v for v in (number(row.steps_connected) for row in rows) if v is not None]
            out.append(
                {
                    "method": method,
                    "information": information,
                    "scenarios": len(rows),
                    "mean_J_c": float(np.mean(values)) if values else None,
                    "median_J_c": float(np.median(values)) if values else None,
                    "min_J_c": float(np.min(values)) if values else None,
                    "max_J_c": float(np.max(values)) if values else None,
                    "mean_steps_connected": float(np.mean(connected)) if connected else None,
                }
            )
    return pd.DataFrame(out, columns=["method", "information", "scenarios", "mean_J_c", "median_J_c", "min_J_c",
                                      "max_J_c", "mean_steps_connected"])


def online_times(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """On-line time per step (Fig. 17) and planning time per method.

    Returns
    -------
    pandas.DataFrame
        ``method, source, runs, mean_online_time_per_step_s, median_online_time_per_step_s,
        mean_plan_time_s, mean_first_decision_time_s``. ``source`` is ``"fig11"`` (one-off
        UEDs) or ``"fig15_16"`` (general UEDs, CR-MGCM and CR-MGCM_glob); the planning time is
        the first plan's wall time of a planner (None for controllers, which keep no plan).
    """
    records = list(records or ())
    out = []
    for experiment in ("fig11", "fig15_16"):
        groups: dict[str, list] = {}
        for row in read_rows(records, experiment):
            groups.setdefault(row.record.label, []).append(row.record)
        for method in _method_order(groups):
            rows = groups[method]

            def values(name: str) -> list[float]:
                return [v for v in (number(getattr(row, name, None)) for row in rows) if v is not None]

            # General-UED records have no plan times (CR-MGCM re-plans): those columns stay empty.
            online, plan, first = values("online_time_per_step_s"), values("plan_time_s"), values("first_decision_time_s")
            out.append(
                {
                    "method": method,
                    "source": experiment,
                    "runs": len(rows),
                    "mean_online_time_per_step_s": float(np.mean(online)) if online else None,
                    "median_online_time_per_step_s": float(np.median(online)) if online else None,
                    "mean_plan_time_s": float(np.mean(plan)) if plan else None,
                    "mean_first_decision_time_s": float(np.mean(first)) if first else None,
                }
            )
    return pd.DataFrame(out, columns=["method", "source", "runs", "mean_online_time_per_step_s",
                                      "median_online_time_per_step_s", "mean_plan_time_s", "mean_first_decision_time_s"])


def gap_frame(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """The rows of every stored gap-study instance, flattened: one row per (instance, planner).

    Each row carries the instance's ``destroyed``, ``n_remaining`` and ``seed`` besides the
    fields of :class:`validation.experiments.gap_study.GapRow`.
    """
    out = []
    for row in read_rows(records, "gaps"):
        for entry in row.record.rows:
            out.append({"destroyed": row.record.destroyed, "n_remaining": row.record.n_remaining, "seed": row.seed,
                        **entry.to_dict()})
    frame = pd.DataFrame(out)
    for column in ("J_s_m", "ratio_to_bound", "gap_to_best", "wall_time_s"):
        if column in frame:
            frame[column] = pd.to_numeric(frame[column], errors="coerce")  # None -> NaN (not connected)
    if "connected" in frame:
        frame["connected"] = frame["connected"].fillna(False).astype(bool)
    return frame


def gap_summary(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """Per planner summary of the gap study (:func:`validation.gaps.summarise_gaps`): instances,
    share connected, median/worst ratio to the bound, median/worst gap to the best known plan,
    median wall time. Ratios and gaps are over connected plans only."""
    from validation.gaps import summarise_gaps

    frame = gap_frame(records)
    if frame.empty:
        return pd.DataFrame()
    summary = summarise_gaps(frame)
    order = {name: i for i, name in enumerate(_method_order(summary["planner"]))}
    return summary.sort_values("planner", key=lambda s: s.map(order)).reset_index(drop=True)


def _value_text(value: Any, *, depth: int = 0) -> str:
    """Readable text of one evidence value: 4 significant digits, long lists cut."""
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, Mapping):
        if depth >= 2:
            return _short(value)
        return "{" + ", ".join(f"{key}: {_value_text(item, depth=depth + 1)}" for key, item in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        items = [_value_text(item, depth=depth + 1) for item in value[:6]]
        more = f", ... ({len(value)} items)" if len(value) > 6 else ""
        return "[" + ", ".join(items) + more + "]"
    return str(value)


def _evidence_text(evidence: Any) -> str:
    """Evidence as text: one ``key: value`` line per entry of a dict, a string as it is."""
    if evidence is None:
        return ""
    if isinstance(evidence, Mapping):
        return "\n".join(f"{key}: {_short(_value_text(value), limit=400)}" for key, value in evidence.items())
    return _short(evidence if isinstance(evidence, str) else _value_text(evidence), limit=800)


def _short(value: Any, *, limit: int = 200) -> str:
    text = value if isinstance(value, str) else json.dumps(value, sort_keys=True, default=str)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def claims_table(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """The claims ledger: one row per claim record of experiment ``"claims"``.

    A record is a :class:`validation.experiments.claims.Record`: ``id, source, statement,
    check, verdict, evidence``, ``corrected_statement`` and ``size_note`` (None when the check
    has none). Unknown verdicts are kept as they are (the report marks them).

    Returns
    -------
    pandas.DataFrame
        ``id, source, statement, check, verdict, evidence, corrected_statement, size_note``,
        sorted by id; ``evidence`` is flattened to text (one ``key: value`` line per entry,
        numbers to 4 significant digits, lists longer than 6 cut).
    """
    claims = [
        {
            "id": claim.id,
            "source": claim.source,
            "statement": claim.statement,
            "check": claim.check,
            "verdict": claim.verdict,
            "evidence": _evidence_text(claim.evidence),
            "corrected_statement": claim.corrected_statement or "",
            "size_note": claim.size_note or "",
        }
        for claim in (row.record for row in read_rows(records, "claims"))
    ]
    columns = ["id", "source", "statement", "check", "verdict", "evidence", "corrected_statement", "size_note"]
    frame = pd.DataFrame(claims, columns=columns)
    if frame.empty:
        return frame
    return frame.sort_values("id", key=lambda s: s.map(_natural_key)).reset_index(drop=True)


def _natural_key(text: str) -> tuple:
    import re

    return tuple(int(part) if part.isdigit() else part for part in re.split(r"(\d+)", str(text)))


def failed_trials(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """Every failed trial among ``records`` (all statuses may be passed).

    Returns
    -------
    pandas.DataFrame
        ``experiment, key, seed, parameters (JSON), error, traceback, attempts, finished_at``.
    """
    out = []
    for record in records or ():
        if record.get("status") == "failed":
            out.append(
                {
                    "experiment": record.get("experiment"),
                    "key": record.get("key"),
                    "seed": record.get("seed"),
                    "parameters": json.dumps(record.get("parameters") or {}, sort_keys=True),
                    "error": record.get("error") or "(no error text stored)",
                    "traceback": record.get("traceback") or "",
                    "attempts": record.get("attempts"),
                    "finished_at": record.get("finished_at"),
                }
            )
    return pd.DataFrame(out, columns=["experiment", "key", "seed", "parameters", "error", "traceback", "attempts", "finished_at"])


def format_seeds(seeds: Iterable[int | None]) -> str:
    """Seeds as compact ranges, e.g. ``"0-9, 12"``."""
    values = sorted({int(s) for s in seeds if s is not None})
    if not values:
        return "none"
    parts, start, previous = [], values[0], values[0]
    for value in values[1:] + [None]:
        if value is not None and value == previous + 1:
            previous = value
            continue
        parts.append(str(start) if start == previous else f"{start}-{previous}")
        if value is not None:
            start = previous = value
    return ", ".join(parts)


def _time_span(stamps: list[str]) -> str:
    """``"2026-12-12 06:00 .. 07:10"`` (the date once when both ends share it)."""
    if not stamps:
        return "n/a"
    import datetime as dt

    try:
        first, last = dt.datetime.fromisoformat(stamps[0]), dt.datetime.fromisoformat(stamps[-1])
    except ValueError:  # not ISO 8601: show as stored
        return f"{stamps[0]} .. {stamps[-1]}"
    end = last.strftime("%H:%M") if first.date() == last.date() else last.strftime("%Y-%m-%d %H:%M")
    zone = " UTC" if first.utcoffset() is not None and not first.utcoffset() else ""
    return f"{first.strftime('%Y-%m-%d %H:%M')} .. {end}{zone}"


#: Methods that take a GCN preset (``usnet_opt.gcn.presets``; "fair" when the trial names none).
_GCN_METHODS = ("crmgc", "crmgcm", "crmgcm-glob")


def _preset_of(record: Mapping[str, Any]) -> str | None:
    """The preset a record ran with: the store's column, the ``preset`` parameter, or the
    preset option of a GCN method (its default "fair" when it names none)."""
    parameters = record.get("parameters") or {}
    named = record.get("preset") or parameters.get("preset") or (parameters.get("options") or {}).get("preset")
    if named:
        return str(named)
    return "fair" if parameters.get("method") in _GCN_METHODS else None


def provenance(records: Iterable[Mapping[str, Any]], *, store_path: str | None = None) -> dict[str, Any]:
    """What produced ``records``: a dict of display strings.

    Keys: ``trials``, ``profiles`` (the tags of the runs whose current plan holds the trials,
    :meth:`usnet_opt.campaign.ResultStore.records`), ``presets`` (the stored preset
    column, i.e. the ``preset`` parameter, else a GCN method's ``preset`` option, "fair" when it
    names none; "none recorded (package defaults)" where no trial names or implies a preset),
    ``seeds`` (trial seeds as ranges), ``swarm_seeds``, ``package_versions``, ``git_commits`` (12
    characters), ``functions`` (and their bare ``function_names``), ``experiment_versions``,
    ``hosts``, ``finished`` (first and last finish time) and ``store``.
    """
    records = [r for r in records or () if isinstance(r, Mapping)]

    def distinct(values: Iterable[Any], *, none: str = "none recorded") -> str:
        found = sorted({str(v) for v in values if v is not None and v != ""})
        return ", ".join(found) if found else none

    finished = sorted(str(r["finished_at"]) for r in records if r.get("finished_at"))
    functions = sorted({str(r["function"]) for r in records if r.get("function")})
    return {
        "trials": str(len(records)),
        "profiles": distinct(tag for r in records for tag in r.get("tags") or ()),
        "presets": distinct((_preset_of(r) for r in records),
                            none="none recorded (package defaults)" if records else "none recorded"),
        "seeds": format_seeds(r.get("seed") for r in records),
        "swarm_seeds": format_seeds((r.get("parameters") or {}).get("swarm_seed") for r in records),
        "package_versions": distinct(r.get("package_version") for r in records),
        "git_commits": distinct((str(r["git_commit"])[:12] if r.get("git_commit") else None) for r in records),
        "functions": ", ".join(functions) if functions else "none recorded",
        "function_names": ", ".join(sorted({f.rpartition(":")[2] for f in functions})) if functions else "none recorded",
        "experiment_versions": distinct(r.get("version") for r in records),
        "hosts": distinct(r.get("hostname") for r in records),
        "finished": _time_span(finished),
        "store": store_path or "n/a",
    }
