"""One self-contained HTML report of a campaign result store (issue 7).

:func:`build_report` reads the result store -- and nothing else: it never runs an experiment,
and takes the trials of a profile, their planned counts and the scenarios' destruction events
from the store -- and writes ``index.html``: a summary of what was run, the claims ledger, every paper figure
redrawn beside what the paper reports and what the records show, the optimality-gap tables,
the timings, every failed trial with its error text, and the provenance of each figure. Figures
are inlined as base64 PNG and the stylesheet sits in the page, so the file opens offline and
references no external URL. :func:`reports.pdf.build_pdf` prints the same page to PDF.
"""

from __future__ import annotations

import base64
import datetime as _dt
import os
import platform
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from markupsafe import Markup, escape

from reports import figures as _figures
from reports import tables as _tables
from reports.evidence import number_text
from usnet_opt.errors import DataFileError, InvalidParameterError, parameter_message

__all__ = ["ReportPaths", "SECTION_TITLES", "breakable", "build_report", "render_html", "collect_report", "report_steps"]

#: Section anchors and titles, in page order (tests and the table of contents use them).
SECTION_TITLES: dict[str, str] = {
    "summary": "Summary",
    "claims": "Claims ledger",
    "figures": "Paper figures",
    "results-tables": "Result tables",
    "gaps": "Optimality gaps",
    "benchmark": "Solver-benchmark view",
    "timings": "Timings",
    "scale": "Scale: beyond the paper's 200 UAVs",
    "failed": "Failed trials",
    "data": "Data",
    "provenance": "Provenance",
    "mdsg": "Against the MDSG logs",
    "morphica": "Against MORPHICA's N = 1,000 table",
}

_TEMPLATE = "report.html.j2"
_TEMPLATES = Path(__file__).with_name("templates")
#: Figures shown in their own sections rather than under "Paper figures".
_SECTION_FIGURES = {"gap-study": "gaps", "fig17": "timings"}
#: Width [in] of the widest figure, printed across the full text width.
_WIDEST_FIGURE_IN = 9.6


class ReportPaths(dict):
    """Files written by :func:`build_report`: a dict ``{"html": Path, "pdf": Path | None}``
    whose entries are also attributes.

    Attributes
    ----------
    html : pathlib.Path
        The self-contained ``index.html``.
    pdf : pathlib.Path or None
        ``report.pdf`` when it was asked for.
    """

    def __init__(self, html: Path, pdf: Path | None = None) -> None:
        super().__init__(html=Path(html), pdf=None if pdf is None else Path(pdf))

    @property
    def html(self) -> Path:
        return self["html"]

    @property
    def pdf(self) -> Path | None:
        return self["pdf"]

    def as_dict(self) -> dict[str, str | None]:
        """The paths as strings (JSON-ready)."""
        return {"html": str(self.html), "pdf": None if self.pdf is None else str(self.pdf)}


#: ``progress(step, done, total)``: called by :func:`build_report` as each step of the rendering ends.
ProgressCallback = Callable[[str, int, int], None]


def report_steps(*, only: Sequence[str] | None = None, pdf: bool = False) -> list[str]:
    """The steps of :func:`build_report`, in the order it reports them to its ``progress`` callback.

    One step per figure (its key), then the solver-benchmark view's figures and tables, the scale
    section, the result tables, the MDSG and MORPHICA sections, the per-instance data and
    manifest, the HTML page and, with ``pdf``, the PDF.

    Parameters
    ----------
    only : sequence of str, optional
        Experiment names, as :func:`build_report` takes them.
    pdf : bool, optional
        Whether the PDF is printed.

    Returns
    -------
    list of str

    Raises
    ------
    InvalidParameterError
        If ``only`` names an unknown experiment.

    Examples
    --------
    >>> steps = report_steps(pdf=True)
    >>> steps[0], steps[-3:]
    ('records', ['data', 'html', 'pdf'])
    >>> report_steps(only=["fig6"])
    ['records', 'fig6', 'benchmark tables', 'tables', 'mdsg', 'morphica', 'data', 'html']
    """
    from reports import benchmark_figures
    from validation.experiments import check_experiment_names

    chosen = check_experiment_names(only, "report_steps")
    steps = ["records", *(spec.key for spec in _shown_figures(_figures.FIGURES, chosen)),
             *(spec.key for spec in _shown_figures(benchmark_figures.BENCHMARK_FIGURES, chosen)), "benchmark tables"]
    if chosen is None or "scale" in chosen:
        steps.append("scale")
    return [*steps, "tables", "mdsg", "morphica", "data", "html", *(["pdf"] if pdf else [])]


def _shown_figures(specs: Sequence[Any], chosen: Sequence[str] | None) -> list[Any]:
    """The figure specs the page shows: all, or those reading one of the ``chosen`` experiments."""
    return [spec for spec in specs if chosen is None or set(spec.experiments) & set(chosen)]


class _Ticker:
    """Counts the rendering's steps and passes each to the caller's callback (if any)."""

    def __init__(self, callback: ProgressCallback | None, total: int) -> None:
        self.callback = callback
        self.total = total
        self.done = 0

    def __call__(self, step: str) -> None:
        self.done += 1
        if self.callback is not None:
            self.callback(step, self.done, self.total)


def _check_profile(profile: str | None) -> None:
    if profile is not None and (not isinstance(profile, str) or not profile):
        raise InvalidParameterError(parameter_message("profile", "build_report", "a profile name or None", profile))


def _cell(value: Any) -> str:
    """Display text of one table cell; None / NaN become an en dash."""
    if value is None or (isinstance(value, float) and value != value):
        return "\u2013"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return number_text(value)
    return str(value)


#: Readable column headers (they must be able to wrap in a printed table).
_COLUMN_LABELS = {
    "n_remaining": "RUAVs",
    "J_s_m": "J_s [m]",
    "median_J_s_m": "median J_s [m]",
    "connected_share": "connected share",
    "median_ratio_to_bound": "median J_s / bound",
    "worst_ratio_to_bound": "worst J_s / bound",
    "ratio_to_bound": "J_s / bound",
    "median_gap_to_best": "median gap to best (fraction)",
    "worst_gap_to_best": "worst gap to best (fraction)",
    "gap_to_best": "gap to best (fraction)",
    "median_wall_time_s": "median wall time [s]",
    "wall_time_s": "wall time [s]",
    "lower_bound_m": "lower bound [m]",
    "lower_bound_name": "bound from",
    "mean_J_c": "mean J_c",
    "median_J_c": "median J_c",
    "min_J_c": "min J_c",
    "max_J_c": "max J_c",
    "mean_steps_connected": "mean steps connected",
    "mean_online_time_per_step_s": "mean on-line time per step [s]",
    "median_online_time_per_step_s": "median on-line time per step [s]",
    "mean_plan_time_s": "mean planning time [s]",
    "mean_first_decision_time_s": "mean first decision time [s]",
}


def _column_label(name: str) -> str:
    return _COLUMN_LABELS.get(name, name.replace("_", " ") if not name.startswith(("J_", "mean_J_")) else name)


def _table(frame: pd.DataFrame, *, labels: Mapping[str, str] | None = None) -> dict[str, Any] | None:
    """A DataFrame as ``{"columns": [...], "rows": [[...]]}`` of display strings (None if empty)."""
    if frame is None or frame.empty:
        return None
    labels = labels or {}
    columns = [labels.get(str(c), _column_label(str(c))) for c in frame.columns]
    rows = [[_cell(value) for value in row] for row in frame.itertuples(index=False, name=None)]
    return {"columns": columns, "rows": rows}


def _label_methods(frame: pd.DataFrame, column: str) -> pd.DataFrame:
    if frame.empty or column not in frame:
        return frame
    frame = frame.copy()
    frame[column] = [_figures.method_label(str(v)) for v in frame[column]]
    return frame


def _versions() -> dict[str, str]:
    """Versions of the report generator's stack (the trials' own versions are in provenance)."""
    from importlib import metadata

    out = {"python": platform.python_version()}
    for name in ("usnet-opt", "numpy", "pandas", "matplotlib", "jinja2", "weasyprint"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _variant_table() -> dict[str, Any] | None:
    """What each method label of the figures runs (:data:`validation.experiments.variants.METHOD_VARIANTS`)."""
    import json

    from validation.experiments import METHOD_VARIANTS

    def dump(options: Mapping[str, Any] | None, default: str) -> str:
        return json.dumps(dict(options), sort_keys=True) if options else default

    frame = pd.DataFrame(
        [
            {
                "name in figures and tables": _figures.method_label(label),
                "trial label": label,
                "method": variant.method,
                "options": dump(variant.options, "defaults (GCN preset fair, random initialisation)"),
                "monitoring mechanism": dump(variant.monitoring_options, "as printed"),
            }
            for label, variant in METHOD_VARIANTS.items()
        ]
    )
    return _table(frame)


def _figure_entry(spec: _figures.FigureSpec, ok: Sequence[Mapping[str, Any]], failed: Sequence[Mapping[str, Any]],
                  specs: Mapping[str, Any], store_path: str) -> dict[str, Any]:
    used = [r for r in ok if r.get("experiment") in spec.experiments]
    failures = [r for r in failed if r.get("experiment") in spec.experiments]
    entry: dict[str, Any] = {
        "key": spec.key,
        "label": spec.label,
        "title": spec.title,
        "caption": spec.caption,
        "paper_says": getattr(specs.get(spec.spec_name), "paper_says", None) or "(no experiment spec for this figure)",
        "experiments": ", ".join(spec.experiments),
        "records": len(used),
        "failed": len(failures),
        "provenance": _tables.provenance(used, store_path=store_path),
        "image": None,
        "width_pct": 100.0,
        "error": None,
    }
    # A figure that cannot be drawn is reported with its error, never silently left out.
    try:
        figure = spec.draw(used)
        if figure is not None:
            entry["image"] = base64.b64encode(_figures.figure_png(figure)).decode("ascii")
            # Printed at its own size relative to the widest figure, so fonts match across figures.
            entry["width_pct"] = round(min(100.0, 100.0 * figure.get_figwidth() / _WIDEST_FIGURE_IN), 1)
        entry["measured"] = spec.measure(used) if used else "No records stored for this figure."
    except Exception as exc:  # noqa: BLE001 - shown in the report
        entry["error"] = f"{type(exc).__name__}: {exc}"
        entry["measured"] = "The figure could not be drawn from the stored records."
    return entry


def collect_report(
    store_path: str | os.PathLike[str],
    *,
    profile: str | None,
    title: str | None = None,
    only: Sequence[str] | None = None,
    tick: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Read the store and compute everything the template shows (a JSON-ready dict).

    Parameters
    ----------
    store_path : str or os.PathLike
        An existing result store (SQLite) written by :func:`usnet_opt.campaign.run_campaign`.
    profile : str or None
        Only the trials of this profile's current plan (the store's tag of the runs,
        :meth:`usnet_opt.campaign.ResultStore.records`), whose planned counts the summary
        shows. None uses every record of each experiment's current version (a record an
        older version wrote is stale: its experiment has changed since), without planned counts.
    title : str, optional
        Page title.
    only : sequence of str, optional
        Only these experiments (e.g. ``["fig11", "claims"]``): other records are not read and
        figures of other experiments are left out of the page (the summary says so).
    tick : callable, optional
        ``tick(step)`` as each step of :func:`report_steps` up to ``"morphica"`` ends.

    Returns
    -------
    dict
        The template context.

    Raises
    ------
    DataFileError
        If ``store_path`` does not exist or is not a result store.
    InvalidParameterError
        If ``only`` names an unknown experiment.
    """
    from usnet_opt.campaign import ResultStore
    from validation.experiments import EXPERIMENTS, check_experiment_names

    _check_profile(profile)
    chosen = check_experiment_names(only, "build_report")
    tick = tick or (lambda step: None)
    path = Path(store_path)
    if not path.is_file():
        raise DataFileError(f"The result store {str(path)!r} does not exist; run the campaign first.")
    with ResultStore(path) as store:
        everything = store.records(status=None)
        planned = None if profile is None else {name: set(keys) for name, keys in store.plan(profile).items()}
        earlier = {} if profile is None else {name: set(keys) for name, keys in store.plan(profile, current=False).items()}
    if profile is None:
        # Without a plan to pick them, stale records would sit beside current ones in one table.
        current = {spec.name: spec.version for spec in EXPERIMENTS}
        everything = [r for r in everything if current.get(r["experiment"]) == r.get("version")]
    store_text = str(path.resolve())
    tick("records")
    if chosen is not None:
        everything = [r for r in everything if r["experiment"] in chosen]
        planned = None if planned is None else {name: keys for name, keys in planned.items() if name in chosen}
    records = everything if profile is None else [r for r in everything if profile in r["tags"]]
    other_profiles = len(everything) - len(records)
    ok = [r for r in records if r.get("status") == "ok"]
    failed = [r for r in records if r.get("status") == "failed"]
    specs = {spec.name: spec for spec in EXPERIMENTS}
    entries = []
    for spec in _shown_figures(_figures.FIGURES, chosen):
        entries.append(_figure_entry(spec, ok, failed, specs, store_text))
        tick(spec.key)
    by_key = {entry["key"]: entry for entry in entries}
    benchmark = _benchmark_context(ok, failed, specs, store_text, chosen, tick)
    scale = _scale_context(ok, failed, specs, store_text, chosen)
    if chosen is None or "scale" in chosen:
        tick("scale")

    stored_keys = {r["key"] for r in everything}
    experiments = sorted({r["experiment"] for r in records} | set(planned or {}), key=_tables._natural_key)
    counts = []
    for name in experiments:
        expected = None if planned is None else planned.get(name, set())

        def used(rows: Sequence[Mapping[str, Any]], expected: set[str] | None = expected, name: str = name) -> int:
            # Counted within the latest plan, so that planned = ok + failed + missing on every row.
            return sum(1 for r in rows if r["experiment"] == name and (expected is None or r["key"] in expected))

        counts.append(
            {
                "experiment": name,
                "figure": getattr(specs.get(name), "figure", ""),
                "ok": used(ok),
                "failed": used(failed),
                "planned": "\u2013" if expected is None else len(expected),
                "missing": "\u2013" if expected is None else len(expected - stored_keys),
                # Stored trials an earlier run of the profile planned: older versions or sizes.
                "unplanned": "\u2013" if expected is None else len((earlier.get(name, set()) - expected) & stored_keys),
            }
        )
    claims = _tables.claims_table(ok)
    verdict_counts = _tables.verdict_counts(claims)
    failed_frame = _tables.failed_trials(failed)
    overall = _tables.provenance(records, store_path=store_text)

    jc = _label_methods(_tables.jc_summary(ok), "method")
    online = _label_methods(_tables.online_times(ok), "method")
    gaps_summary = _label_methods(_tables.gap_summary(ok), "planner")
    gap_rows = _tables.gap_frame(ok)
    if not gap_rows.empty:
        gap_rows = gap_rows.copy()
        if "error" in gap_rows:  # a planner that raised: its error goes with its status
            gap_rows["status"] = [
                status if not isinstance(error, str) else f"{status}: {error}"
                for status, error in zip(gap_rows.get("status", [None] * len(gap_rows)), gap_rows["error"])
            ]
        keep = [c for c in ("destroyed", "seed", "planner", "J_s_m", "connected", "lower_bound_m", "lower_bound_name",
                            "ratio_to_bound", "gap_to_best", "wall_time_s", "status") if c in gap_rows]
        gap_rows = _label_methods(gap_rows[keep], "planner")
        if "lower_bound_name" in gap_rows:
            # "misocp (proven bound: tree-search)" -> "misocp (tree-search)": the one cell that
            # wrapped onto three lines and stretched the 36-row table over four printed pages.
            gap_rows["lower_bound_name"] = gap_rows["lower_bound_name"].str.replace(" (proven bound: ", " (", regex=False)

    tables = {
        "js": _table(_tables.js_summary_wide(ok), labels={"destroyed": "destroyed"}),
        "js_censored": _table(_tables.js_censored_table(ok)),
        "J_s_m": _table(_tables.js_summary_wide(ok, unit="m")),
        # Two tables of one frame: fourteen columns do not fit a printed page.
        "jc": _table(jc.drop(columns=list(_tables.RECONNECT_COLUMNS), errors="ignore")),
        "reconnect": _table(jc[[c for c in ("method", "information", *_tables.RECONNECT_COLUMNS) if c in jc]]),
        "online": _table(online),
        "gaps_summary": _table(gaps_summary),
        "gap_rows": _table(gap_rows),
    }
    tick("tables")
    mdsg = _mdsg_context(ok)
    tick("mdsg")
    morphica = _morphica_context(ok)
    tick("morphica")
    return {
        "title": title or f"usnet-opt reproduction report ({profile or 'all profiles'})",
        "generated": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "profile": profile or "all",
        "profile_note": _profile_note(profile),
        "store": store_text,
        "sections": SECTION_TITLES,
        "summary": {
            "total": len(records),
            "ok": len(ok),
            "failed": len(failed),
            "other_profiles": other_profiles,
            "only": None if chosen is None else ", ".join(chosen),
            "planned": None if planned is None else sum(len(keys) for keys in planned.values()),
            "missing": None if planned is None else sum(row["missing"] for row in counts),
            "counts": counts,
            "provenance": overall,
            "versions": _versions(),
            "host": platform.node(),
        },
        "claims": [dict(row) for row in claims.to_dict(orient="records")],
        "verdicts": list(_tables.VERDICTS),
        "verdict_counts": verdict_counts,
        "claim_summary": _tables.claims_summary(claims),
        "figures": [entry for entry in entries if entry["key"] not in _SECTION_FIGURES],
        "gap_figure": by_key.get("gap-study"),
        "timing_figure": by_key.get("fig17"),
        "tables": tables,
        "failed": [dict(row) for row in failed_frame.to_dict(orient="records")],
        "variants": _variant_table(),
        "benchmark": benchmark,
        "scale": scale,
        "mdsg": mdsg,
        "morphica": morphica,
    }


def _profile_note(profile: str | None) -> dict[str, Any] | None:
    """For a run of the quick profile (any of its tags), what it runs smaller than the paper profile
    and the claims it leaves out, for the banner atop the page; None for any other tag."""
    from validation.experiments.claims import claims_left_out
    from validation.experiments.profiles import profile_of_tag, quick_size_notes

    if profile_of_tag(profile) != "quick":
        return None
    return {"sizes": quick_size_notes(), "claims_left_out": claims_left_out("quick")}


def _section_image(figure: Any) -> dict[str, Any]:
    """A section's figure as the template shows it: the PNG inlined, and its width printed at its own size
    relative to the widest figure, as every other figure is ({} without a figure)."""
    if figure is None:
        return {}
    return {"image": base64.b64encode(_figures.figure_png(figure)).decode("ascii"),
            "width_pct": round(min(100.0, 100.0 * figure.get_figwidth() / _WIDEST_FIGURE_IN), 1)}


def _mdsg_context(ok: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The "Against the MDSG logs" section (issue 15): its figure, table and notes."""
    from reports import mdsg_figures, mdsg_tables
    from validation.experiments.mdsg_logs import inconsistent_log_rows, logs_provenance

    context: dict[str, Any] = {"provenance": logs_provenance(), "table": None, "image": None, "width_pct": 100.0,
                               "notes": [], "error": None, "inconsistent": inconsistent_log_rows()}
    try:
        table = mdsg_tables.mdsg_comparison(ok)
        if not table.empty:
            shown = _label_methods(table.drop(columns=["log_method"]), "label")
            context["table"] = _table(shown)
            context["notes"] = mdsg_tables.comparison_note(table)
            context.update(_section_image(mdsg_figures.mdsg_figure(table)))
    except Exception as exc:  # noqa: BLE001 - shown in the report, as a figure's error is
        context["error"] = f"{type(exc).__name__}: {exc}"
    return context


def _interval_text(centre: float, low: float, high: float) -> str:
    """``"centre [low, high]"``; the centre alone where the interval is undefined (fewer than two runs)."""
    if not np.isfinite(centre):
        return ""
    if not (np.isfinite(low) and np.isfinite(high)):
        return f"{centre:.1f}"
    return f"{centre:.1f} [{low:.1f}, {high:.1f}]"


def _morphica_display(table: pd.DataFrame) -> pd.DataFrame:
    """The comparison table as a reader sees it: one cell per quantity with its interval."""
    rows = []
    for row in table.sort_values(["label", "destroyed"]).itertuples(index=False):
        has_published = row.published_rmst == row.published_rmst  # NaN without a published row
        inside = {True: "yes", False: "no"}.get(row.within_ci, "too few cases" if has_published else "")
        ratio = "" if not np.isfinite(row.over_limit_low) else (
            f"{row.over_limit_low:.1f}" + ("" if not np.isfinite(row.over_limit_high) or
                                           abs(row.over_limit_high - row.over_limit_low) < 0.05
                                           else f"-{row.over_limit_high:.1f}"))
        rows.append({
            "method": _figures.method_label(str(row.label)), "D": int(row.destroyed), "cases": int(row.cases),
            "RMST [95% CI]": _interval_text(row.rmst, row.rmst_low, row.rmst_high),
            "median": "" if not np.isfinite(row.median) else f"{row.median:.0f}", "failures": row.failures,
            "published RMST [95% CI]": _interval_text(row.published_rmst, row.published_low, row.published_high),
            "published median": "" if not np.isfinite(row.published_median) else f"{row.published_median:.0f}",
            "published failures": row.published_failures or "", "inside CI": inside,
            "limit (steps)": "" if not np.isfinite(row.limit_low) else f"{row.limit_low:.1f}-{row.limit_high:.1f}",
            "RMST / limit": ratio,
        })
    return pd.DataFrame(rows)


def _morphica_context(ok: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The "Against MORPHICA's N = 1,000 table" section (issue 28): figure, tables, notes."""
    from reports import morphica_figures, morphica_tables

    context: dict[str, Any] = {"table": None, "limits": None, "best": None, "image": None, "width_pct": 100.0,
                               "notes": [], "error": None}
    try:
        table = morphica_tables.morphica_comparison(ok)
        limits = morphica_tables.limit_summary(ok)
        if not table.empty:
            context["table"] = _table(_morphica_display(table))
            context["notes"] = morphica_tables.reproduction_notes(table)
            best = morphica_tables.best_over_limit(table)
            best["best_label"] = [_figures.method_label(str(v)) for v in best["best_label"]]
            context["best"] = _table(best)
        if not limits.empty:
            context["limits"] = _table(limits)
        context.update(_section_image(morphica_figures.morphica_figure(table, limits)))
    except Exception as exc:  # noqa: BLE001 - shown in the report, as a figure's error is
        context["error"] = f"{type(exc).__name__}: {exc}"
    return context


def _benchmark_context(ok: Sequence[Mapping[str, Any]], failed: Sequence[Mapping[str, Any]], specs: Mapping[str, Any],
                       store_path: str, chosen: Sequence[str] | None, tick: Callable[[str], None]) -> dict[str, Any]:
    """The "Solver-benchmark view" section: its figures and tables (issue 19); ``tick`` after each figure and
    after the tables."""
    from reports import benchmark_figures, benchmark_tables

    figures = []
    for spec in _shown_figures(benchmark_figures.BENCHMARK_FIGURES, chosen):
        figures.append(_figure_entry(spec, ok, failed, specs, store_path))
        tick(spec.key)
    builders = {
        "gaps": lambda: benchmark_tables.benchmark_summary_text(benchmark_tables.benchmark_summary(ok, "gaps")),
        "one_off": lambda: benchmark_tables.benchmark_summary_text(benchmark_tables.benchmark_summary(ok, "fig11")),
        "anytime": lambda: benchmark_tables.anytime_table(ok),
    }
    tables: dict[str, Any] = {}
    errors: dict[str, str | None] = {}
    for name, build in builders.items():
        # A table that cannot be built shows its error, as a figure does (_figure_entry).
        try:
            tables[name], errors[name] = _table(build()), None
        except Exception as exc:  # noqa: BLE001 - shown in the report
            tables[name], errors[name] = None, f"{type(exc).__name__}: {exc}"
    tick("benchmark tables")
    return {
        "figures": figures,
        "tables": tables,
        "errors": errors,
        "shift_s": benchmark_tables.SGM_SHIFT_S,
    }


def _scale_context(ok: Sequence[Mapping[str, Any]], failed: Sequence[Mapping[str, Any]], specs: Mapping[str, Any],
                   store_path: str, chosen: Sequence[str] | None) -> dict[str, Any]:
    """The "Scale" section: the one-off path's time against n and its table (issue 13)."""
    from reports import scale_figures

    if chosen is not None and "scale" not in chosen:
        return {"figure": None, "table": None, "error": None, "sizes": ""}
    try:
        table, error, sizes = _table(scale_figures.scale_table(ok)), None, scale_figures.scale_sizes(ok)
    except Exception as exc:  # noqa: BLE001 - shown in the report
        table, error, sizes = None, f"{type(exc).__name__}: {exc}", ""
    figure = _figure_entry(scale_figures.SCALE_FIGURE, ok, failed, specs, store_path)
    return {"figure": figure, "table": table, "error": error, "sizes": sizes}


#: Characters after which a long name (a path, a dotted or snake_case identifier) may wrap.
_NAME_BREAKS = re.compile(r"([_./:,=])(?=\w)")


def breakable(text: Any) -> Markup:
    """``text`` escaped, with a line-break opportunity (``<wbr>``) after each ``_ . / : , =``
    inside it: a path or identifier then wraps at its parts instead of running out of its
    table cell or breaking mid-word.

    Parameters
    ----------
    text : Any
        Shown as ``str(text)``.

    Returns
    -------
    markupsafe.Markup
        Escaped HTML; the template's ``breakable`` filter.

    Examples
    --------
    >>> str(breakable("validation.experiments:one_off_trial"))
    'validation.<wbr>experiments:<wbr>one_<wbr>off_<wbr>trial'
    >>> str(breakable("<b>"))
    '&lt;b&gt;'
    """
    return Markup(_NAME_BREAKS.sub(r"\1<wbr>", str(escape(str(text)))))


def render_html(context: Mapping[str, Any]) -> str:
    """Render the report template with a context from :func:`collect_report`."""
    import jinja2

    environment = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(_TEMPLATES)),
        autoescape=jinja2.select_autoescape(["html", "j2"]),
        undefined=jinja2.StrictUndefined,  # a missing field is a bug, not an empty cell
        trim_blocks=True,
        lstrip_blocks=True,
    )
    environment.filters["verdict_class"] = lambda verdict: "v-" + "-".join(str(verdict).lower().split())
    environment.filters["breakable"] = breakable
    return environment.get_template(_TEMPLATE).render(**context)


def build_report(
    store_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    profile: str | None,
    title: str | None = None,
    only: Sequence[str] | None = None,
    pdf: bool = False,
    progress: ProgressCallback | None = None,
) -> ReportPaths:
    """Render the campaign report from a result store.

    Parameters
    ----------
    store_path : str or os.PathLike
        The result store (read only; no experiment is run).
    out_dir : str or os.PathLike
        Folder for ``index.html`` (and ``report.pdf``), the per-instance tables ``instances/`` and
        ``manifest.json`` (:func:`reports.manifest.write_report_data`); created when missing.
    profile : str or None
        The campaign profile (``"quick"`` or ``"paper"``) whose trials are reported: those its
        latest runs planned (see :func:`collect_report`); other stored trials are left out and
        counted in the summary. None reports every record of each experiment's current version.
    title : str, optional
        Page title.
    only : sequence of str, optional
        Render only these experiments (see :func:`collect_report`).
    pdf : bool, optional
        Also write ``report.pdf`` with :func:`reports.pdf.build_pdf` (default False).
    progress : callable, optional
        ``progress(step, done, total)``, called as each step of :func:`report_steps` ends (``done``
        counts from 1 to ``total``); ``usnet-opt report`` draws its rendering bar with it.

    Returns
    -------
    ReportPaths
        The files written.

    Raises
    ------
    DataFileError
        If the store does not exist or is not a result store.
    InvalidParameterError
        If ``only`` names an unknown experiment.

    Examples
    --------
    >>> paths = build_report("results.sqlite", "report", profile="quick", pdf=True)  # doctest: +SKIP
    >>> paths["html"].name, paths.pdf.name  # doctest: +SKIP
    ('index.html', 'report.pdf')
    """
    tick = _Ticker(progress, len(report_steps(only=only, pdf=pdf)))
    context = collect_report(store_path, profile=profile, title=title, only=only, tick=tick)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    html_path = out / "index.html"
    # The per-instance tables and manifest.json, written first: the page links them and prints the manifest's hash.
    from reports.manifest import write_report_data

    context["data"] = write_report_data(store_path, out, profile=profile, only=only)
    tick("data")
    html_path.write_text(render_html(context), encoding="utf-8")
    tick("html")
    pdf_path = None
    if pdf:
        from reports.pdf import build_pdf

        pdf_path = build_pdf(html_path, out / "report.pdf")
        tick("pdf")
    return ReportPaths(html=html_path, pdf=pdf_path)
