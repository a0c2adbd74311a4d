"""Plain helpers of the claims ledger (:mod:`validation.claims`): trends, curve means, and the
fairness rule that combines the verdicts of one claim under several CR-MGC settings.

The fairness rule (issue 16): a verdict that a method fails must hold with that method at its
best. A claim about CR-MGC or CR-MGCM is therefore checked under every setting of the network
(the paper's, the authors' code's, the toolkit's fair default) and fails only if it fails under
each of them; when it holds under some settings only, the overall verdict is "holds with
correction" and the corrected statement names them (:func:`verdict_over_settings`).
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np
from scipy import stats

__all__ = [
    "VERDICT_RANK",
    "verdict_over_settings",
    "settings_sentence",
    "column_means",
    "spearman",
    "is_non_decreasing",
    "relative_difference",
    "linear_coefficient",
]

#: Best first: the verdict of a claim at its best setting is the lowest rank among the settings.
#: "not checkable" has no rank: a setting where the check could not decide does not vote.
VERDICT_RANK = {"holds": 0, "holds with correction": 1, "not reproducible": 2, "fails": 3}


def verdict_over_settings(by_setting: Mapping[str, str]) -> str:
    """Overall verdict of a claim checked under several settings (the fairness rule).

    Parameters
    ----------
    by_setting : mapping setting -> verdict
        Verdicts from ``validation.claims.VERDICTS`` (at least one).

    Returns
    -------
    str
        "holds" when every setting that could decide holds; "holds with correction" when the
        best setting holds (with or without correction) but not every one holds; otherwise the
        best verdict among the settings (so "fails" only when every deciding setting fails);
        "not checkable" when no setting could decide.

    Examples
    --------
    >>> verdict_over_settings({"paper": "fails", "reference-code": "holds"})
    'holds with correction'
    >>> verdict_over_settings({"paper": "fails", "reference-code": "not reproducible"})
    'not reproducible'
    >>> verdict_over_settings({"paper": "fails", "reference-code": "fails"})
    'fails'
    """
    if not by_setting:
        raise ValueError("verdict_over_settings needs at least one setting")
    unknown = [v for v in by_setting.values() if v not in VERDICT_RANK and v != "not checkable"]
    if unknown:
        raise ValueError(f"unknown verdicts {unknown}")
    deciding = [v for v in by_setting.values() if v in VERDICT_RANK]
    if not deciding:
        return "not checkable"
    best = min(deciding, key=VERDICT_RANK.__getitem__)
    if best == "holds" and any(v != "holds" for v in deciding):
        return "holds with correction"
    return best


def settings_sentence(by_setting: Mapping[str, str], labels: Mapping[str, str] | None = None) -> str:
    """One sentence saying under which settings a claim holds, e.g. for a corrected statement.

    Examples
    --------
    >>> settings_sentence({"paper": "fails", "reference-code": "holds"})
    'It holds under reference-code only (paper: fails).'
    >>> settings_sentence({"paper": "fails", "reference-code": "fails"})
    'It holds under no setting (paper: fails; reference-code: fails).'
    >>> settings_sentence({"paper": "holds with correction", "reference-code": "holds"})
    'It holds under every setting (paper (with correction), reference-code).'
    """
    labels = labels or {}

    def name(key: str) -> str:
        # A setting where the claim holds only in part says so.
        return labels.get(key, key) + (" (with correction)" if by_setting[key] == "holds with correction" else "")

    holding = [k for k, v in by_setting.items() if v in ("holds", "holds with correction")]
    others = "; ".join(f"{labels.get(k, k)}: {v}" for k, v in by_setting.items() if k not in holding)
    if not holding:
        return f"It holds under no setting ({others})."
    if not others:
        return f"It holds under every setting ({', '.join(map(name, holding))})."
    return f"It holds under {', '.join(map(name, holding))} only ({others})."


def column_means(table: Sequence[Sequence[float | None]]) -> list[float | None]:
    """Mean of each column over the rows, skipping None and NaN (None where nothing is left).

    Used for the curves of Figs. 7-8, whose rows are the destroyed counts and whose cells are
    None where no run converged.

    Examples
    --------
    >>> column_means([[1.0, None], [3.0, None]])
    [2.0, None]
    """
    if not table:
        return []
    out: list[float | None] = []
    for j in range(len(table[0])):
        column = [float(row[j]) for row in table if row[j] is not None and not math.isnan(float(row[j]))]
        out.append(float(np.mean(column)) if column else None)
    return out


def _pairs(x: Sequence[float], y: Sequence[float | None]) -> tuple[np.ndarray, np.ndarray]:
    keep = [(float(a), float(b)) for a, b in zip(x, y) if b is not None and not math.isnan(float(b))]
    if not keep:
        return np.empty(0), np.empty(0)
    a, b = zip(*keep)
    return np.asarray(a), np.asarray(b)


def spearman(x: Sequence[float], y: Sequence[float | None]) -> float | None:
    """Spearman rank correlation of y with x over the pairs where y is known (None if < 3 or constant).

    Examples
    --------
    >>> spearman([0, 1, 2, 3], [9.0, 5.0, None, 1.0])
    -1.0
    """
    a, b = _pairs(x, y)
    if a.size < 3 or np.ptp(b) == 0 or np.ptp(a) == 0:
        return None
    return float(stats.spearmanr(a, b).statistic)


def is_non_decreasing(values: Sequence[float | None]) -> bool:
    """Whether the known values never drop (None is skipped).

    Examples
    --------
    >>> is_non_decreasing([1.0, None, 2.0, 2.0])
    True
    """
    known = [float(v) for v in values if v is not None]
    return all(b >= a for a, b in zip(known, known[1:]))


def relative_difference(value: float, reference: float) -> float:
    """(value - reference) / reference.

    Examples
    --------
    >>> relative_difference(105.0, 100.0)
    0.05
    """
    return float((value - reference) / reference)


def linear_coefficient(f0: float, f1: float, target: float) -> float:
    """The t with (1 - t) f0 + t f1 = target, for f linear in t with f(0) = f0 and f(1) = f1.

    Used to express the authors' code's virtual distance in the eta of either reading of
    eq. (15), both of which are linear in eta.

    Examples
    --------
    >>> linear_coefficient(1000.0, 100.0, 325.0)
    0.75
    """
    return float((target - f0) / (f1 - f0))
