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

from reports.evidence import raw_evidence, readable_evidence
from reports.censoring import js_censored, reconnection_censored
from reports.styles import method_label, method_order
from reports.records import js_steps, number, read_rows
from usnet_opt.errors import InvalidParameterError, parameter_message

__all__ = [
    "js_censored_table",
    "VERDICTS",
    "js_summary",
    "js_summary_wide",
    "jc_summary",
    "online_times",
    "gap_frame",
    "gap_summary",
    "claims_table",
    "FINDING_PRIORITY",
    "verdict_counts",
    "claims_summary",
    "SUMMARY_EVIDENCE_CHARS",
    "failed_trials",
    "provenance",
    "RECONNECT_COLUMNS",
    "format_seeds",
]

#: The verdicts of the claims ledger, in the order the report lists them.
VERDICTS = ("holds", "holds with correction", "fails", "not reproducible", "not checkable")


def js_summary(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """J_s per method and destroyed count from the Fig. 11 records.

    Returns
    -------
    pandas.DataFrame
        Columns ``method, destroyed, runs, healed, failures, failure_low, failure_high,
        restricted_mean_J_s_steps, restricted_mean_low, restricted_mean_high,
        median_J_s_steps, q1_J_s_steps, q3_J_s_steps, horizon, mean_J_s_steps, min_J_s_steps,
        max_J_s_steps, mean_J_s_m``. J_s in steps is the toolkit's ``steps_to_connect`` (the first
        step after the moves at which the swarm is one cluster). A run that did not heal within
        the horizon T is censored at T (:func:`reports.censoring.js_censored`): ``failures`` k of ``runs`` with the Wilson 95%
        interval ``failure_low, failure_high`` of k/n; the restricted mean up to T with its
        bootstrap 95% interval; the Kaplan-Meier median and quartiles (None: "> T").
        ``mean_J_s_steps`` is the paper's capped mean (a run that did not heal counted as T, by
        default :data:`usnet_opt.params.DEFAULT_HORIZON_STEPS`), ``min/max`` likewise;
        ``mean_J_s_m`` is over healed runs only (a run that did not heal has no displacement at
        connection).
    """
    table: dict[tuple[str, int], list] = {}
    for row in read_rows(records, "fig11"):
        table.setdefault((row.record.label, row.record.destroyed), []).append(row.record)
    out = []
    for method in method_order({m for m, _ in table}):
        for destroyed in sorted(k for m, k in table if m == method):
            rows = table[(method, destroyed)]
            steps = [js_steps(row) for row in rows]
            metres = [v for v in (number(row.J_s_m) for row in rows) if v is not None]
            censored = js_censored(rows)
            out.append(
                {
                    "method": method,
                    "destroyed": destroyed,
                    "runs": len(rows),
                    "healed": sum(1 for row in rows if row.healed),
                    "failures": censored.failures,
                    "failure_low": censored.failure_interval[0],
                    "failure_high": censored.failure_interval[1],
                    "restricted_mean_J_s_steps": censored.restricted_mean,
                    "restricted_mean_low": censored.restricted_mean_interval[0],
                    "restricted_mean_high": censored.restricted_mean_interval[1],
                    "median_J_s_steps": censored.median,
                    "q1_J_s_steps": censored.q1,
                    "q3_J_s_steps": censored.q3,
                    "horizon": censored.horizon,
                    "mean_J_s_steps": float(np.mean(steps)),
                    "min_J_s_steps": float(np.min(steps)),
                    "max_J_s_steps": float(np.max(steps)),
                    "mean_J_s_m": float(np.mean(metres)) if metres else None,
                }
            )
    return pd.DataFrame(out, columns=_JS_COLUMNS)


_JS_COLUMNS = ["method", "destroyed", "runs", "healed", "failures", "failure_low", "failure_high",
               "restricted_mean_J_s_steps", "restricted_mean_low", "restricted_mean_high", "median_J_s_steps",
               "q1_J_s_steps", "q3_J_s_steps", "horizon", "mean_J_s_steps", "min_J_s_steps", "max_J_s_steps",
               "mean_J_s_m"]

#: Column names of the printed censored tables (:func:`js_censored_table`, :func:`jc_summary`).
_FAILED = "not healed k/n [Wilson 95%]"
_RESTRICTED = "restricted mean up to T [bootstrap 95%]"
_MEDIAN = "median [IQR] (Kaplan-Meier)"
_CAPPED = "capped mean (not healed = T, the paper's convention)"


def _censored_cells(summary: Any) -> dict[str, str]:
    return {_FAILED: summary.failures_text(), _RESTRICTED: summary.restricted_mean_text(),
            _MEDIAN: summary.median_text(), _CAPPED: f"{summary.capped_mean:.1f}"}


def js_censored_table(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """The printed J_s [steps] table of Fig. 11: one row per destroyed count and method.

    Returns
    -------
    pandas.DataFrame
        ``destroyed, method, T``, then text cells: the runs not healed k/n with the Wilson 95%
        interval of k/n, the restricted mean up to T with its bootstrap 95% interval, the
        Kaplan-Meier median with its interquartile range ("> T" where the curve does not fall
        that far within T) and the paper's capped mean (a run not healed counted as T). Methods
        in the figures' order, with their display names.
    """
    groups: dict[tuple[int, str], list] = {}
    for row in read_rows(records, "fig11"):
        groups.setdefault((row.record.destroyed, row.record.label), []).append(row.record)
    order = {m: i for i, m in enumerate(method_order({m for _, m in groups}))}
    out = []
    for destroyed, method in sorted(groups, key=lambda key: (key[0], order[key[1]])):
        summary = js_censored(groups[(destroyed, method)])
        out.append({"destroyed": destroyed, "method": method_label(method), "T": f"{summary.horizon:g}",
                    **_censored_cells(summary)})
    return pd.DataFrame(out, columns=["destroyed", "method", "T", _FAILED, _RESTRICTED, _MEDIAN, _CAPPED])


def js_summary_wide(records: Iterable[Mapping[str, Any]], *, unit: str = "steps") -> pd.DataFrame:
    """:func:`js_summary` as one row per destroyed count and one column per method -- the
    tables printed in the report.

    Parameters
    ----------
    records : iterable of dict
        Store records.
    unit : {"steps", "m"}
        ``"steps"``: cells ``"restricted mean J_s up to T [bootstrap 95%] (healed/runs)"``
        (a run not healed censored at T);
        ``"m"``: cells ``"mean J_s [m]"`` over healed runs (an en dash when none healed).
    """
    if unit not in ("steps", "m"):
        raise InvalidParameterError(parameter_message("unit", "js_summary_wide", "'steps' or 'm'", unit))
    frame = js_summary(records)
    if frame.empty:
        return pd.DataFrame()
    if unit == "steps":
        cells = [f"{mean:.1f} [{low:.1f}, {high:.1f}] ({healed}/{runs})" if low == low else f"{mean:.1f} ({healed}/{runs})"
                 for mean, low, high, healed, runs in zip(frame["restricted_mean_J_s_steps"], frame["restricted_mean_low"],
                                                          frame["restricted_mean_high"], frame["healed"], frame["runs"])]
    else:
        cells = ["\u2013" if mean is None or mean != mean else f"{mean:.1f}" for mean in frame["mean_J_s_m"]]
    wide = frame.assign(cell=cells).pivot(index="destroyed", columns="method", values="cell")
    wide = wide[[m for m in method_order(wide.columns)]]
    wide.columns = [method_label(m) for m in wide.columns]
    return wide.reset_index()


def jc_summary(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """J_c per method and information (Figs. 15-16) over the general-UED scenarios.

    Returns
    -------
    pandas.DataFrame
        ``method, information, scenarios, mean_J_c, median_J_c, min_J_c, max_J_c,
        mean_steps_connected``; J_c is J_c^G for ``information == "global"``. Then the times to
        reconnect after each destruction that disconnected the swarm
        (:func:`reports.censoring.reconnection_episodes`, censored at the next destruction or at
        T, restricted to the longest window T'): ``disconnections`` and text cells of the
        episodes not reconnected k/n [Wilson 95%], the restricted mean up to T' [bootstrap 95%],
        the Kaplan-Meier median [IQR] and the capped mean (not reconnected counted as T', the
        paper's convention for J_s); an en dash where no destruction disconnected it.
    """
    groups: dict[tuple[str, str], list] = {}
    for row in read_rows(records, "fig15_16"):
        groups.setdefault((row.record.information, row.record.label), []).append(row.record)
    out = []
    for information in ("global", "monitoring", *sorted({i for i, _ in groups} - {"global", "monitoring"})):
        for method in method_order({m for i, m in groups if i == information}):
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
                    **_reconnect_cells(reconnection_censored(rows)),
                }
            )
    return pd.DataFrame(out, columns=["method", "information", "scenarios", "mean_J_c", "median_J_c", "min_J_c",
                                      "max_J_c", "mean_steps_connected", *RECONNECT_COLUMNS])


#: The time-to-reconnect columns of :func:`jc_summary`, in the order of :func:`_censored_cells`.
RECONNECT_COLUMNS = ("disconnections", "not reconnected k/n [Wilson 95%]",
                     "restricted mean time to reconnect [bootstrap 95%]", "median time to reconnect [IQR]",
                     "capped mean time to reconnect (not reconnected = T', the paper's convention)")


def _reconnect_cells(summary: Any) -> dict[str, Any]:
    if summary is None:
        return {RECONNECT_COLUMNS[0]: 0, **{column: "\u2013" for column in RECONNECT_COLUMNS[1:]}}
    return {RECONNECT_COLUMNS[0]: summary.n, **dict(zip(RECONNECT_COLUMNS[1:], _censored_cells(summary).values()))}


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
        for method in method_order(groups):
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
    order = {name: i for i, name in enumerate(method_order(summary["planner"]))}
    return summary.sort_values("planner", key=lambda s: s.map(order)).reset_index(drop=True)


def claims_table(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """The claims ledger: one row per claim record of experiment ``"claims"``.

    A record is a :class:`validation.experiments.claims.Record`: ``id, source, statement,
    check, verdict, evidence``, ``corrected_statement`` and ``size_note`` (None when the check
    has none). Unknown verdicts are kept as they are (the report marks them).

    Returns
    -------
    pandas.DataFrame
        ``id, source, statement, check, verdict, evidence, evidence_json, corrected_statement,
        size_note``, sorted by id; ``evidence`` is the readable form
        (:func:`reports.evidence.readable_evidence`: bullets and small tables with units) and
        ``evidence_json`` the raw evidence as indented JSON; ``finding`` is what the check
        found in one sentence (:func:`claims_summary`).
    """
    claims = [
        {
            "id": claim.id,
            "source": claim.source,
            "statement": claim.statement,
            "check": claim.check,
            "verdict": claim.verdict,
            "evidence": readable_evidence(claim.evidence),
            "evidence_json": raw_evidence(claim.evidence),
            "finding": _finding(claim),
            "corrected_statement": claim.corrected_statement or "",
            "size_note": claim.size_note or "",
        }
        for claim in (row.record for row in read_rows(records, "claims"))
    ]
    columns = ["id", "source", "statement", "check", "verdict", "evidence", "evidence_json", "corrected_statement",
               "size_note", "finding"]
    frame = pd.DataFrame(claims, columns=columns)
    if frame.empty:
        return frame
    return frame.sort_values("id", key=lambda s: s.map(_natural_key)).reset_index(drop=True)


#: Claims on the paper's headline results, most important first: the method's objective
#: (J_s against the optimum), its comparison with the baselines (Fig. 11), its cost (Fig. 17),
#: the monitoring mechanism (J_c ratio, centre bound), then the theory and the meta-learning.
#: :func:`claims_summary` breaks ties between claims of one verdict by this order.
FINDING_PRIORITY = (
    "crmgc-minimises-js",
    "fig11-crmgc-fastest",
    "fig17-online-time",
    "jc-ratio-98",
    "centre-bound",
    "proposition-1-contraction",
    "fig9-meta-loss",
    "fig10-meta-initialisation",
)
#: Verdicts in the order a reader needs to hear of them first (:func:`claims_summary`).
_SEVERITY = ("fails", "not reproducible", "holds with correction", "not checkable", "holds")


def verdict_counts(claims: pd.DataFrame) -> dict[str, int]:
    """How many claims of :func:`claims_table` have each verdict: every one of :data:`VERDICTS`
    (0 when none), then any other verdict found, in the order first seen."""
    if claims.empty:
        return {}
    found = list(dict.fromkeys(claims["verdict"]))
    return {verdict: int((claims["verdict"] == verdict).sum()) for verdict in [*VERDICTS, *(v for v in found if v not in VERDICTS)]}


def claims_summary(claims: pd.DataFrame) -> list[dict[str, str]]:
    """The report's opening table: every claim of :func:`claims_table` with its verdict and one
    line of evidence, the claims a reader should see first at the top.

    Ordered deterministically: by verdict, failures first (fails, not reproducible, holds with
    correction, not checkable, holds), then by :data:`FINDING_PRIORITY` (the paper's headline
    results first), then by id. A stated discrepancy is not comparable across claims (steps,
    metres, ratios), so the order is fixed rather than computed from the evidence.

    Parameters
    ----------
    claims : pandas.DataFrame
        :func:`claims_table`'s frame (its ``id``, ``source``, ``verdict`` and ``finding`` columns).

    Returns
    -------
    list of dict
        ``{"id", "source", "verdict", "evidence"}``: ``evidence`` is the ``finding`` column of
        :func:`claims_table` (what the check found), cut at a word to about one printed line
        (:data:`SUMMARY_EVIDENCE_CHARS`); the claim's section gives it whole.
    """
    if claims.empty:
        return []
    priority = {claim: i for i, claim in enumerate(FINDING_PRIORITY)}

    def order(row: Mapping[str, Any]) -> tuple:
        verdict = row["verdict"]
        severity = _SEVERITY.index(verdict) if verdict in _SEVERITY else len(_SEVERITY)
        return severity, priority.get(row["id"], len(priority)), _natural_key(row["id"])

    rows = sorted(claims.to_dict(orient="records"), key=order)
    return [{"id": row["id"], "source": row["source"], "verdict": row["verdict"],
             "evidence": _shortened(row["finding"], SUMMARY_EVIDENCE_CHARS)} for row in rows]


#: Characters of a summary row's evidence at most: about one line of the printed table.
SUMMARY_EVIDENCE_CHARS = 120


def _shortened(text: str, limit: int) -> str:
    """``text`` cut at the last space before ``limit`` characters, with an ellipsis."""
    if len(text) <= limit:
        return text
    cut = text[: limit - 1].rsplit(" ", 1)[0].rstrip(" ,;:")
    return cut + "\u2026"


def _finding(claim: Any) -> str:
    """What a check found, in one sentence: the corrected statement's first sentence after the
    per-setting verdict sentence that opens it (:func:`validation.claims.settings.settings_outcome`
    writes "It holds under ... (setting: verdict; ...)." first; the verdict badge says as much).
    A claim that holds as stated has no corrected statement: its first evidence bullets say what
    was measured."""
    import re

    text = claim.corrected_statement or ""
    opening = re.match(r"It holds [^()]*\(.*?\)\.\s+(?=[A-Z])", text, flags=re.S)
    if opening:
        text = text[opening.end():]
    if text:
        return _first_sentence(text)
    bullets = [item for block in readable_evidence(claim.evidence) if block["kind"] == "bullets" for item in block["items"]]
    return "Holds as stated: " + "; ".join(bullets[:_FINDING_BULLETS]) + "." if bullets else "It holds as stated."


#: Evidence bullets quoted for a claim that holds as stated.
_FINDING_BULLETS = 3


#: Abbreviations whose period does not end a sentence ("Sec. V-B", "Fig. 9").
_ABBREVIATIONS = ("Sec", "Secs", "Fig", "Figs", "Eq", "Eqs", "Alg", "Table", "cf", "vs", "al")


def _first_sentence(text: str, *, limit: int = 320) -> str:
    import re

    sentence = text
    # A sentence ends at ". " before a capital letter, except after an abbreviation.
    for match in re.finditer(r"(?<=[a-z0-9)%])\.\s+(?=[A-Z])", text):
        if not re.search(rf"\b(?:{'|'.join(_ABBREVIATIONS)})$", text[: match.start()]):
            sentence = text[: match.start() + 1]
            break
    return sentence if len(sentence) <= limit else sentence[: limit - 3].rstrip() + "..."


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
