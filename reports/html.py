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

import datetime as _dt
import os
import platform
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd
from markupsafe import Markup, escape

from reports import tables as _tables
from reports.figure_spec import declared, report_figures, report_tables
from reports.page import display_table as _table
from reports.page import figure_entry as _figure_entry
from reports.page import label_methods as _label_methods
from reports.styles import method_label
from usnet_opt.errors import DataFileError, InvalidParameterError, parameter_message

__all__ = ["REPORT_SECTIONS", "ReportPaths", "SECTION_TITLES", "breakable", "build_report", "collect_report",
           "experiment_sections", "render_html", "report_steps", "section_titles"]

#: The report's own sections (those that are no one experiment's), in page order; each experiment
#: with a section of its own declares it (:attr:`validation.experiments.base.Experiment.section`),
#: and :func:`section_titles` places it after the section it names.
REPORT_SECTIONS: dict[str, str] = {
    "summary": "Summary",
    "claims": "Claims ledger",
    "figures": "Paper figures",
    "results-tables": "Result tables",
    "gaps": "Optimality gaps",
    "benchmark": "Solver-benchmark view",
    "timings": "Timings",
    "failed": "Failed trials",
    "data": "Data",
    "provenance": "Provenance",
}


def experiment_sections() -> list[Any]:
    """The sections the experiments declare (:class:`validation.experiments.base.ReportSection`),
    in the experiments' order. Every one has its place on the page; its context builder decides
    what it shows when ``only`` leaves its experiment out."""
    from validation.experiments import declarations

    return [declaration.section for declaration in declarations() if declaration.section is not None]


def section_titles() -> dict[str, str]:
    """Section anchors and titles, in page order: :data:`REPORT_SECTIONS` with each experiment's
    section after the one it names (tests and the table of contents use them).

    Examples
    --------
    >>> list(section_titles())[6:8], list(section_titles())[-2:]
    (['timings', 'scale'], ['mdsg', 'morphica'])
    """
    titles: dict[str, str] = {}
    sections = experiment_sections()
    for anchor, title in REPORT_SECTIONS.items():
        titles[anchor] = title
        for section in sections:
            if section.after == anchor:
                titles[section.key] = section.title
    return titles


def __getattr__(name: str) -> Any:
    # SECTION_TITLES follows the experiments' declarations (and register_experiment).
    if name == "SECTION_TITLES":
        return section_titles()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_TEMPLATE = "report.html.j2"
_TEMPLATES = Path(__file__).with_name("templates")
#: Figures shown in their own sections rather than under "Paper figures".
_SECTION_FIGURES = {"gap-study": "gaps", "fig17": "timings"}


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

    One step per figure (its key), then the solver-benchmark view's figures and tables, the
    experiments' sections placed before the failed trials (the scale section), the result tables,
    the experiments' sections placed after the provenance (MDSG, MORPHICA), the per-instance data
    and manifest, the HTML page and, with ``pdf``, the PDF.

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
    ['records', 'fig6', 'benchmark tables', 'scale', 'tables', 'mdsg', 'morphica', 'data', 'html']
    """
    from reports import benchmark_figures
    from validation.experiments import check_experiment_names

    chosen = check_experiment_names(only, "report_steps")
    early, late = _split_sections(experiment_sections())
    return ["records", *(spec.key for spec in report_figures(chosen)),
            *(spec.key for spec in _shown_figures(benchmark_figures.BENCHMARK_FIGURES, chosen)), "benchmark tables",
            *(section.key for section in early), "tables", *(section.key for section in late), "data", "html",
            *(["pdf"] if pdf else [])]


def _split_sections(sections: Sequence[Any]) -> tuple[list[Any], list[Any]]:
    """The experiments' sections built before the result tables (placed before the failed trials)
    and after them (placed after the provenance), as the steps of :func:`report_steps` run."""
    late_anchors = {"failed", "data", "provenance"}
    return ([section for section in sections if section.after not in late_anchors],
            [section for section in sections if section.after in late_anchors])


def _section_context(section: Any, ok: Sequence[Mapping[str, Any]], failed: Sequence[Mapping[str, Any]],
                     specs: Mapping[str, Any], store_path: str, chosen: Sequence[str] | None) -> dict[str, Any]:
    """The context of an experiment's section, from its declared builder; a builder that raises
    gives its section's error, as a figure does."""
    try:
        return dict(declared(section.context)(ok, failed=failed, specs=specs, store_path=store_path, chosen=chosen))
    except Exception as exc:  # noqa: BLE001 - shown in the report
        return {"error": f"{type(exc).__name__}: {exc}"}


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
                "name in figures and tables": method_label(label),
                "trial label": label,
                "method": variant.method,
                "options": dump(variant.options, "defaults (GCN preset fair, random initialisation)"),
                "monitoring mechanism": dump(variant.monitoring_options, "as printed"),
            }
            for label, variant in METHOD_VARIANTS.items()
        ]
    )
    return _table(frame)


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
        ``tick(step)`` as each step of :func:`report_steps` up to the last experiment section ends.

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
    from validation.experiments import EXPERIMENTS, check_experiment_names

    _check_profile(profile)
    chosen = check_experiment_names(only, "build_report")
    tick = tick or (lambda step: None)
    path = Path(store_path)
    everything, planned, earlier = _read_store(path, profile, chosen)
    store_text = str(path.resolve())
    tick("records")
    records = everything if profile is None else [r for r in everything if profile in r["tags"]]
    other_profiles = len(everything) - len(records)
    ok = [r for r in records if r.get("status") == "ok"]
    failed = [r for r in records if r.get("status") == "failed"]
    specs = {spec.name: spec for spec in EXPERIMENTS}
    entries = []
    for spec in report_figures(chosen):
        entries.append(_figure_entry(spec, ok, failed, specs, store_text))
        tick(spec.key)
    by_key = {entry["key"]: entry for entry in entries}
    benchmark = _benchmark_context(ok, failed, specs, store_text, chosen, tick)
    early, late = _split_sections(experiment_sections())
    built: dict[str, dict[str, Any]] = {}
    for section in early:
        built[section.key] = _section_context(section, ok, failed, specs, store_text, chosen)
        tick(section.key)

    claims = _tables.claims_table(ok)
    verdict_counts = _tables.verdict_counts(claims)
    failed_frame = _tables.failed_trials(failed)

    online = _label_methods(_tables.online_times(ok), "method")
    gaps_summary = _label_methods(_tables.gap_summary(ok), "planner")
    result_tables = _result_tables(ok)
    tables = {
        **{entry["key"]: entry["table"] for entry in result_tables},
        "online": _table(online),
        "gaps_summary": _table(gaps_summary),
        "gap_rows": _table(_gap_rows(ok)),
    }
    tick("tables")
    for section in late:
        built[section.key] = _section_context(section, ok, failed, specs, store_text, chosen)
        tick(section.key)
    return {
        "title": title or f"usnet-opt reproduction report ({profile or 'all profiles'})",
        "generated": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "profile": profile or "all",
        "profile_note": _profile_note(profile),
        "store": store_text,
        "sections": section_titles(),
        "experiment_sections": [{"key": section.key, "template": section.template, "after": section.after}
                                for section in (*early, *late)],
        "summary": _summary(records, other_profiles, chosen, planned,
                            _trial_counts(records, everything, planned, earlier, specs), store_text),
        "claims": [dict(row) for row in claims.to_dict(orient="records")],
        "verdicts": list(_tables.VERDICTS),
        "verdict_counts": verdict_counts,
        "claim_summary": _tables.claims_summary(claims),
        "figures": [entry for entry in entries if entry["key"] not in _SECTION_FIGURES],
        "gap_figure": by_key.get("gap-study"),
        "timing_figure": by_key.get("fig17"),
        "tables": tables,
        "result_tables": result_tables,
        "failed": [dict(row) for row in failed_frame.to_dict(orient="records")],
        "variants": _variant_table(),
        "benchmark": benchmark,
        # Each experiment's section under its own key (the name its template reads).
        **built,
    }


def _read_store(path: Path, profile: str | None, chosen: Sequence[str] | None
                ) -> tuple[list[dict[str, Any]], dict[str, set[str]] | None, dict[str, set[str]]]:
    """The store's records of the chosen experiments (of their current versions when no profile picks
    them), the profile's latest plan and its earlier plans (keys per experiment).

    Raises
    ------
    DataFileError
        If ``path`` does not exist or is not a result store.
    """
    from usnet_opt.campaign import ResultStore
    from validation.experiments import EXPERIMENTS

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
    if chosen is not None:
        everything = [r for r in everything if r["experiment"] in chosen]
        planned = None if planned is None else {name: keys for name, keys in planned.items() if name in chosen}
    return everything, planned, earlier


def _summary(records: Sequence[Mapping[str, Any]], other_profiles: int, chosen: Sequence[str] | None,
             planned: Mapping[str, set[str]] | None, counts: list[dict[str, Any]], store_text: str) -> dict[str, Any]:
    """The summary section's numbers: trials ok, failed, planned and missing, per experiment too,
    and the provenance of all of them."""
    return {
        "total": len(records),
        "ok": sum(1 for r in records if r.get("status") == "ok"),
        "failed": sum(1 for r in records if r.get("status") == "failed"),
        "other_profiles": other_profiles,
        "only": None if chosen is None else ", ".join(chosen),
        "planned": None if planned is None else sum(len(keys) for keys in planned.values()),
        "missing": None if planned is None else sum(row["missing"] for row in counts),
        "counts": counts,
        "provenance": _tables.provenance(records, store_path=store_text),
        "versions": _versions(),
        "host": platform.node(),
    }


def _trial_counts(records: Sequence[Mapping[str, Any]], everything: Sequence[Mapping[str, Any]],
                  planned: Mapping[str, set[str]] | None, earlier: Mapping[str, set[str]],
                  specs: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The summary's row per experiment: ok, failed, planned, missing and unplanned trials."""
    ok = [r for r in records if r.get("status") == "ok"]
    failed = [r for r in records if r.get("status") == "failed"]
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
    return counts


def _gap_rows(ok: Sequence[Mapping[str, Any]]) -> pd.DataFrame:
    """The gap study's rows as the page shows them: a planner's error with its status, methods named."""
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
    return gap_rows


def _result_tables(ok: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The experiments' declared result tables (:func:`reports.figure_spec.report_tables`) as the
    page shows them."""
    result_tables = []
    for spec in report_tables():
        entry = {"key": spec.key, "title": spec.title, "caption": spec.caption, "empty": spec.empty, "table": None,
                 "error": None}
        # A table that cannot be built shows its error, as a figure does.
        try:
            entry["table"] = _table(spec.build(ok), labels=spec.labels)
        except Exception as exc:  # noqa: BLE001 - shown in the report
            entry["error"] = f"{type(exc).__name__}: {exc}"
        result_tables.append(entry)
    return result_tables


def _profile_note(profile: str | None) -> dict[str, Any] | None:
    """For a run of the quick profile (any of its tags), what it runs smaller than the paper profile
    and the claims it leaves out, for the banner atop the page; None for any other tag."""
    from validation.experiments.claims import claims_left_out
    from validation.experiments.profiles import profile_of_tag, quick_size_notes

    if profile_of_tag(profile) != "quick":
        return None
    return {"sizes": quick_size_notes(), "claims_left_out": claims_left_out("quick")}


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
