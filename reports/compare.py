"""Two result stores compared, per experiment and metric, in the spirit of ``asv compare`` (issue 19).

:func:`compare_stores` reads the ok trials of two stores (A, the baseline, and B) as the
per-instance tables of :mod:`reports.instances` and, for every experiment and numeric metric
both hold, compares B with A:

* **pairing**: rows are matched by trial key (and planner or method, for the experiments of
  :data:`reports.instances.ITEM_FIELDS`), and rows whose key found no partner by their
  parameters and seed (a trial whose experiment version changed keeps them). When at least
  half of the smaller side pairs up, the test is the Wilcoxon signed-rank test of the pairs
  (:func:`scipy.stats.wilcoxon`); otherwise the Mann-Whitney U test of all values
  (:func:`scipy.stats.mannwhitneyu`), two-sided both. Identical samples give p = 1.
* **correction**: the p-values of one comparison are adjusted together with Holm's step-down
  method (family-wise error rate ``alpha``).
* **threshold**: a change counts only when it is large: the medians of B and A differ by at
  least the factor (default 1.1, asv's) when both are nonzero and of one sign, or differ at all
  otherwise (a share moving off 0).

A change both significant (Holm-adjusted p < ``alpha``) and large is named by its direction:
"faster"/"slower" for times (a metric ending in ``_s``), "better"/"worse" for the metrics whose
good direction is known (J_s, J_c, gaps, connectivity), "higher"/"lower" for the others; every
other change reads "~" (noise). Booleans (healed, connected) are compared as 0/1 shares.
:func:`write_comparison` writes ``compare.html`` (self-contained) and ``compare.csv``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from usnet_opt.errors import DataFileError, InvalidParameterError, parameter_message

__all__ = ["MetricChange", "Comparison", "compare_stores", "compare_records", "holm", "write_comparison"]

#: Columns of the per-instance tables that name the instance rather than measure it.
_NOT_METRICS = frozenset({"key", "seed", "parameters", "destroyed", "n_remaining", "horizon", "n", "held",
                          "pretrain_episodes", "episode"})
#: Metrics whose smaller value is better.
_LOWER_IS_BETTER = frozenset({"J_s_script", "J_s_m", "plan_J_s_m", "steps_to_connect",
                              "ratio_to_bound", "gap_to_best", "best_known_m", "longest_disconnected_stretch",
                              "fallback_used"})
#: Metrics whose larger value is better.
_HIGHER_IS_BETTER = frozenset({"J_c", "steps_connected", "healed", "connected", "plan_connected", "gcn_connected",
                               "lower_bound_m", "solver_lower_bound_m"})
_PAIRED, _UNPAIRED, _TOO_FEW = "Wilcoxon signed-rank (paired)", "Mann-Whitney U", "too few values"


@dataclass(frozen=True)
class MetricChange:
    """One experiment's metric, B against A.

    Attributes
    ----------
    experiment, metric : str
    n_a, n_b : int
        Finite values in each store.
    n_pairs : int
        Rows of A and B that pair up (0 when the test is unpaired).
    test : str
        The test run (or ``"too few values"``: fewer than 2 values on a side, or 2 pairs).
    median_a, median_b : float or None
        Medians of the values tested (the paired rows for a paired test).
    ratio : float or None
        median_b / median_a (None when median_a is 0).
    difference : float or None
        The median of the pairs' differences B - A (paired), else median_b - median_a.
    p_value, p_holm : float or None
        The test's two-sided p-value and its Holm adjustment over the comparison.
    large : bool
        Whether the change passes the factor threshold.
    verdict : str
        "faster", "slower", "better", "worse", "higher", "lower" or "~".
    """

    experiment: str
    metric: str
    n_a: int
    n_b: int
    n_pairs: int
    test: str
    median_a: float | None
    median_b: float | None
    ratio: float | None
    difference: float | None
    p_value: float | None
    p_holm: float | None
    large: bool
    verdict: str

    @property
    def significant(self) -> bool:
        """Whether the verdict names a change (not noise)."""
        return self.verdict != "~"


@dataclass(frozen=True)
class Comparison:
    """Every metric change between two stores.

    Attributes
    ----------
    store_a, store_b : str
        The stores (A is the baseline).
    alpha : float
        Family-wise error rate of Holm's correction.
    factor : float
        The threshold on the ratio of medians.
    changes : tuple of MetricChange
        Flagged changes first, then by adjusted p-value.
    older_versions : dict
        Per experiment, how many trials of A and of B were left out because they were run by an
        older (or newer) version of the experiment than the installed one: their records have
        another schema, and they measured something else.
    """

    store_a: str
    store_b: str
    alpha: float
    factor: float
    changes: tuple[MetricChange, ...]
    older_versions: dict[str, tuple[int, int]] = field(default_factory=dict)

    @property
    def flagged(self) -> tuple[MetricChange, ...]:
        """The changes that are significant and large."""
        return tuple(change for change in self.changes if change.significant)

    def to_pandas(self) -> pd.DataFrame:
        """One row per metric change (the columns of :class:`MetricChange`)."""
        return pd.DataFrame([asdict(change) for change in self.changes], columns=[f.name for f in fields(MetricChange)])

    def to_dict(self) -> dict[str, Any]:
        """The comparison as JSON-ready types."""
        return {
            "store_a": self.store_a, "store_b": self.store_b, "alpha": self.alpha, "factor": self.factor,
            "correction": "holm", "flagged": len(self.flagged), "metrics": len(self.changes),
            "changes": [asdict(change) for change in self.changes],
            "older_versions": {name: list(counts) for name, counts in self.older_versions.items()},
        }

    def text_table(self) -> str:
        """A short fixed-width table, one line per metric (``asv compare`` style)."""
        header = ("", "experiment", "metric", "n A/B (pairs)", "median A", "median B", "ratio", "p (Holm)")
        lines = [header]
        for c in self.changes:
            mark = "~" if c.verdict == "~" else ("+" if (c.median_b or 0) > (c.median_a or 0) else "-")
            lines.append((mark, c.experiment, c.metric, f"{c.n_a}/{c.n_b} ({c.n_pairs})", _number(c.median_a),
                          _number(c.median_b), _number(c.ratio), _number(c.p_holm) + ("" if c.verdict == "~" else f"  {c.verdict}")))
        widths = [max(len(row[i]) for row in lines) for i in range(len(header) - 1)]
        body = ["  ".join(cell.ljust(width) for cell, width in zip(row, widths)) + "  " + row[-1] for row in lines]
        summary = (f"{len(self.flagged)} of {len(self.changes)} metrics changed (Holm-adjusted p < {self.alpha:g} and a "
                   f"factor of at least {self.factor:g}); A = {self.store_a}, B = {self.store_b}")
        skipped = [f"{name}: {a} of A, {b} of B" for name, (a, b) in self.older_versions.items()]
        notes = [f"left out, run by another version of the experiment: {'; '.join(skipped)}"] if skipped else []
        return "\n".join(body + [summary, *notes])


def _number(value: float | None) -> str:
    if value is None:
        return "\u2013"
    return f"{value:.3e}" if value != 0 and (abs(value) >= 1e5 or abs(value) < 1e-3) else f"{value:.4g}"


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjustment of ``p_values`` (same order; each capped at 1).

    Examples
    --------
    >>> [round(p, 3) for p in holm([0.01, 0.04, 0.03])]
    [0.03, 0.06, 0.06]
    """
    m = len(p_values)
    order = sorted(range(m), key=lambda i: p_values[i])
    adjusted, running = [1.0] * m, 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p_values[i]))
        adjusted[i] = running
    return adjusted


def _numeric(column: pd.Series) -> np.ndarray | None:
    """The column as floats (booleans as 0/1, missing as NaN), or None when it is not numeric."""
    values = []
    for value in column:
        if value is None or (isinstance(value, float) and math.isnan(value)):
            values.append(math.nan)
        elif isinstance(value, (bool, np.bool_, int, float, np.integer, np.floating)):
            values.append(float(value))
        else:
            return None  # text: a label, a status, JSON
    return np.asarray(values, dtype=float)


def _pairs(frame_a: pd.DataFrame, frame_b: pd.DataFrame, item: str | None) -> list[tuple[int, int]]:
    """Row positions (i in A, j in B) of the same instance: by key, else by parameters and seed."""
    def ids(frame: pd.DataFrame, columns: tuple[str, ...]) -> list[tuple[Any, ...]]:
        columns = columns + ((item,) if item else ())
        return list(zip(*(frame[c].astype(str) for c in columns)))

    pairs: list[tuple[int, int]] = []
    left_a, left_b = set(range(len(frame_a))), set(range(len(frame_b)))
    for columns in (("key",), ("parameters", "seed")):
        a_ids, b_ids = ids(frame_a, columns), ids(frame_b, columns)
        a_by = {}
        for i in sorted(left_a):
            a_by.setdefault(a_ids[i], []).append(i)
        for j in sorted(left_b):
            match = a_by.get(b_ids[j])
            if match and len(match) == 1 and match[0] in left_a:  # an ambiguous id pairs nothing
                pairs.append((match[0], j))
                left_a.discard(match[0])
                left_b.discard(j)
    return sorted(pairs)


def _large(median_a: float, median_b: float, factor: float) -> bool:
    if median_a != 0 and median_b != 0 and (median_a > 0) == (median_b > 0):
        ratio = median_b / median_a
        return ratio >= factor or ratio <= 1.0 / factor
    return median_a != median_b


def _direction(metric: str, increased: bool) -> str:
    if metric.endswith("_s"):
        return "slower" if increased else "faster"
    if metric in _LOWER_IS_BETTER:
        return "worse" if increased else "better"
    if metric in _HIGHER_IS_BETTER:
        return "better" if increased else "worse"
    return "higher" if increased else "lower"


def _test(a: np.ndarray, b: np.ndarray, pairs: list[tuple[int, int]]) -> dict[str, Any]:
    """The test of one metric: its kind, sample sizes, medians, change and p-value."""
    from scipy import stats

    finite_a, finite_b = a[np.isfinite(a)], b[np.isfinite(b)]
    paired = [(a[i], b[j]) for i, j in pairs if math.isfinite(a[i]) and math.isfinite(b[j])]
    out = {"n_a": int(finite_a.size), "n_b": int(finite_b.size), "n_pairs": 0}
    if len(paired) >= 3 and len(paired) >= 0.5 * min(finite_a.size, finite_b.size):
        x, y = np.array(paired).T
        difference = y - x
        # A paired test needs a difference to rank; none at all is no change.
        p = 1.0 if not np.any(difference) else float(stats.wilcoxon(y, x, alternative="two-sided").pvalue)
        out.update(n_pairs=len(paired), test=_PAIRED, median_a=float(np.median(x)), median_b=float(np.median(y)),
                   difference=float(np.median(difference)), p_value=p)
    elif finite_a.size >= 2 and finite_b.size >= 2:
        same = np.ptp(np.concatenate([finite_a, finite_b])) == 0
        p = 1.0 if same else float(stats.mannwhitneyu(finite_b, finite_a, alternative="two-sided").pvalue)
        median_a, median_b = float(np.median(finite_a)), float(np.median(finite_b))
        out.update(test=_UNPAIRED, median_a=median_a, median_b=median_b, difference=median_b - median_a, p_value=p)
    else:
        median_a = float(np.median(finite_a)) if finite_a.size else None
        median_b = float(np.median(finite_b)) if finite_b.size else None
        difference = None if median_a is None or median_b is None else median_b - median_a
        out.update(test=_TOO_FEW, median_a=median_a, median_b=median_b, difference=difference, p_value=None)
    return out


def compare_records(
    records_a: Iterable[Mapping[str, Any]],
    records_b: Iterable[Mapping[str, Any]],
    *,
    store_a: str = "A",
    store_b: str = "B",
    only: Sequence[str] | None = None,
    alpha: float = 0.05,
    factor: float = 1.1,
) -> Comparison:
    """Compare two sets of store records (see the module docstring for the method).

    Parameters
    ----------
    records_a, records_b : iterable of dict
        Store records (:meth:`usnet_opt.campaign.ResultStore.records`); A is the baseline.
    store_a, store_b : str, optional
        How the comparison names them.
    only : sequence of str, optional
        Only these experiments.
    alpha : float, optional
        Family-wise error rate of Holm's correction, in (0, 1).
    factor : float, optional
        The smallest ratio of medians that counts as a change, > 1.

    Returns
    -------
    Comparison

    Raises
    ------
    InvalidParameterError
        If ``alpha`` or ``factor`` is out of range, or ``only`` names an unknown experiment.
    RecordSchemaError
        If a record does not have its experiment's fields.
    """
    from reports.instances import ITEM_FIELDS, instance_frame
    from validation.experiments import check_experiment_names, experiment_names, experiment_spec

    if not 0 < float(alpha) < 1:
        raise InvalidParameterError(parameter_message("alpha", "compare_records", "in (0, 1)", alpha))
    if not float(factor) > 1:
        raise InvalidParameterError(parameter_message("factor", "compare_records", "a number > 1", factor))
    chosen = check_experiment_names(only, "compare_records")
    records_a, records_b = list(records_a), list(records_b)
    rows: list[dict[str, Any]] = []
    older: dict[str, tuple[int, int]] = {}
    for experiment in experiment_names():
        if chosen is not None and experiment not in chosen:
            continue
        version = experiment_spec(experiment).version
        mine_a = [r for r in records_a if r.get("experiment") == experiment]
        mine_b = [r for r in records_b if r.get("experiment") == experiment]
        current_a = [r for r in mine_a if str(r.get("version")) == version]
        current_b = [r for r in mine_b if str(r.get("version")) == version]
        if len(current_a) < len(mine_a) or len(current_b) < len(mine_b):
            older[experiment] = (len(mine_a) - len(current_a), len(mine_b) - len(current_b))
        frame_a, frame_b = instance_frame(current_a, experiment), instance_frame(current_b, experiment)
        if frame_a.empty or frame_b.empty:
            continue
        item = ITEM_FIELDS[experiment][1] if experiment in ITEM_FIELDS else None
        pairs = _pairs(frame_a, frame_b, item)
        for metric in [c for c in frame_a.columns if c in frame_b.columns and c not in _NOT_METRICS]:
            a, b = _numeric(frame_a[metric]), _numeric(frame_b[metric])
            if a is None or b is None or not (np.isfinite(a).any() and np.isfinite(b).any()):
                continue
            rows.append({"experiment": experiment, "metric": metric, **_test(a, b, pairs)})
    tested = [i for i, row in enumerate(rows) if row["p_value"] is not None]
    adjusted = dict(zip(tested, holm([rows[i]["p_value"] for i in tested])))
    changes = []
    for i, row in enumerate(rows):
        median_a, median_b = row["median_a"], row["median_b"]
        large = median_a is not None and median_b is not None and _large(median_a, median_b, factor)
        p_holm = adjusted.get(i)
        flagged = large and p_holm is not None and p_holm < alpha
        verdict = _direction(row["metric"], median_b > median_a) if flagged else "~"
        ratio = None if not median_a or median_b is None else median_b / median_a
        changes.append(MetricChange(ratio=ratio, p_holm=p_holm, large=large, verdict=verdict, **row))
    changes.sort(key=lambda c: (not c.significant, 2.0 if c.p_holm is None else c.p_holm,
                                -abs(math.log(c.ratio)) if c.ratio and c.ratio > 0 else 0.0, c.experiment, c.metric))
    return Comparison(store_a, store_b, float(alpha), float(factor), tuple(changes), older)


def _read_store(path: str | os.PathLike[str], option: str) -> list[dict[str, Any]]:
    from usnet_opt.campaign import ResultStore

    path = Path(path)
    if not path.is_file():  # ResultStore would create an empty store there
        raise DataFileError(f"The result store {str(path)!r} ({option}) does not exist or is not a file.")
    with ResultStore(path) as store:
        return store.records(status="ok")


def compare_stores(
    store_a: str | os.PathLike[str],
    store_b: str | os.PathLike[str],
    *,
    only: Sequence[str] | None = None,
    alpha: float = 0.05,
    factor: float = 1.1,
) -> Comparison:
    """Compare the ok trials of two result stores (B against the baseline A), every profile's.

    Parameters
    ----------
    store_a, store_b : str or os.PathLike
        Existing result stores.
    only, alpha, factor
        As for :func:`compare_records`.

    Returns
    -------
    Comparison

    Raises
    ------
    DataFileError
        If a store does not exist or is not a result store.
    InvalidParameterError
        If an option is out of range.

    Examples
    --------
    >>> comparison = compare_stores("before.sqlite", "after.sqlite")  # doctest: +SKIP
    >>> print(comparison.text_table())  # doctest: +SKIP
    """
    records_a, records_b = _read_store(store_a, "store A"), _read_store(store_b, "store B")
    return compare_records(records_a, records_b, store_a=str(Path(store_a).resolve()), store_b=str(Path(store_b).resolve()),
                           only=only, alpha=alpha, factor=factor)


def write_comparison(comparison: Comparison, out_dir: str | os.PathLike[str]) -> dict[str, Path]:
    """Write ``compare.html`` (self-contained) and ``compare.csv`` into ``out_dir``.

    Returns
    -------
    dict
        ``{"html": Path, "csv": Path}``.
    """
    import datetime as _dt

    import jinja2

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path, html_path = out / "compare.csv", out / "compare.html"
    comparison.to_pandas().to_csv(csv_path, index=False)
    environment = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(Path(__file__).with_name("templates"))),
        autoescape=jinja2.select_autoescape(["html", "j2"]),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    environment.filters["number"] = _number
    html = environment.get_template("compare.html.j2").render(
        comparison=comparison,
        generated=_dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        paired=_PAIRED, unpaired=_UNPAIRED,
    )
    html_path.write_text(html, encoding="utf-8")
    return {"html": html_path, "csv": csv_path}
