"""reports: the campaign report, rendered from the result store only (issue 7).

* :mod:`reports.records` -- the store's records read as each experiment's typed ``Record``;
* :mod:`reports.figures` -- the paper's figures (matplotlib, Agg canvas), one function per
  figure taking store records and returning a Figure (None without records), and a one-line
  measured summary per figure; the figures live in one module per section
  (:mod:`reports.gco_figures`, :mod:`reports.gcn_figures`, :mod:`reports.one_off_figures`,
  :mod:`reports.single_destruction_figures`, :mod:`reports.general_figures`,
  :mod:`reports.timing_figures`, :mod:`reports.gap_figures`, and the sections' own
  ``scale_figures``, ``mdsg_figures``, ``morphica_figures``), drawn in :mod:`reports.styles` and
  with the censored statistics of :mod:`reports.censoring`; each experiment's declaration
  (:class:`validation.experiments.base.Experiment`) names its figures, result tables
  (:mod:`reports.result_tables`) and section, which :mod:`reports.figure_spec` resolves;
* :mod:`reports.tables` -- pandas tables (J_s, J_c, timings, optimality gaps, claims ledger,
  failed trials, provenance);
* :mod:`reports.html` -- :func:`build_report`: one self-contained ``index.html`` (figures
  inlined, no external URL);
* :mod:`reports.pdf` -- :func:`build_pdf`: ``report.pdf`` from the same HTML with WeasyPrint;
* :mod:`reports.instances`, :mod:`reports.manifest` -- the per-instance tables (CSV, Parquet) and
  ``manifest.json`` written beside ``index.html`` (issue 19);
* :mod:`reports.compare` -- two stores compared per experiment and metric
  (``usnet-opt report --compare``).

Methods are shown under their own ``label``, ``colour`` and ``display_order``
(:func:`usnet_opt.methods.registry.method_style`). Nothing here runs an experiment. Heavy modules (matplotlib, WeasyPrint) load on first use.
"""

from __future__ import annotations

from typing import Any

__all__ = ["build_report", "build_pdf", "ReportPaths"]


def __getattr__(name: str) -> Any:
    # Lazy: `import reports` stays cheap, and WeasyPrint is only imported to print a PDF.
    if name in ("build_report", "ReportPaths"):
        from reports import html

        return getattr(html, name)
    if name == "build_pdf":
        from reports.pdf import build_pdf

        return build_pdf
    raise AttributeError(f"module 'reports' has no attribute {name!r}")
