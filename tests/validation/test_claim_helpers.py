"""Tests of validation.claim_helpers: the fairness rule, trends and curve means."""

from __future__ import annotations

import math

import pytest

from validation.claim_helpers import (
    column_means,
    is_non_decreasing,
    linear_coefficient,
    relative_difference,
    settings_sentence,
    spearman,
    verdict_over_settings,
)
from validation.claims import VERDICTS


@pytest.mark.parametrize(
    ("by_setting", "expected"),
    [
        ({"paper": "holds", "reference-code": "holds"}, "holds"),
        ({"paper": "holds", "reference-code": "fails"}, "holds with correction"),
        ({"paper": "fails", "reference-code": "holds"}, "holds with correction"),
        ({"paper": "fails", "reference-code": "holds with correction"}, "holds with correction"),
        ({"paper": "not reproducible", "reference-code": "fails"}, "not reproducible"),
        ({"paper": "fails", "reference-code": "fails", "fair": "fails"}, "fails"),
        # A setting that could not decide does not vote either way.
        ({"paper": "not checkable", "reference-code": "fails"}, "fails"),
        ({"paper": "not checkable", "reference-code": "holds"}, "holds"),
        ({"paper": "not checkable"}, "not checkable"),
    ],
)
def test_fairness_rule(by_setting, expected):
    assert verdict_over_settings(by_setting) == expected
    assert expected in VERDICTS


def test_fails_only_when_every_setting_fails():
    for other in VERDICTS:
        verdict = verdict_over_settings({"paper": "fails", "reference-code": other})
        assert (verdict == "fails") == (other in ("fails", "not checkable"))


def test_fairness_rule_refuses_nonsense():
    with pytest.raises(ValueError):
        verdict_over_settings({})
    with pytest.raises(ValueError, match="mostly"):
        verdict_over_settings({"paper": "mostly"})


def test_settings_sentence_names_where_it_holds():
    labels = {"paper": "the paper", "reference-code": "the code"}
    assert settings_sentence({"paper": "fails", "reference-code": "holds"}, labels) == "It holds under the code only (the paper: fails)."
    assert "every setting" in settings_sentence({"paper": "holds"})
    assert "no setting" in settings_sentence({"paper": "fails", "fair": "not reproducible"})
    partial = settings_sentence({"paper": "holds with correction", "fair": "fails"}, labels)
    assert partial == "It holds under the paper (with correction) only (fair: fails)."


def test_column_means_skip_missing_values():
    assert column_means([[1.0, None, 2.0], [3.0, None, math.nan]]) == [2.0, None, 2.0]
    assert column_means([]) == []


def test_spearman_and_monotonicity():
    assert spearman([0, 1, 2, 3, 4], [5.0, 4.0, 3.0, None, 1.0]) == pytest.approx(-1.0)
    assert spearman([0, 1, 2], [1.0, 1.0, 1.0]) is None
    assert spearman([0, 1], [1.0, 2.0]) is None
    assert is_non_decreasing([1.0, 1.0, None, 3.0])
    assert not is_non_decreasing([1.0, 0.5])


def test_linear_coefficient_recovers_the_eta_of_each_reading():
    from usnet_opt.graph import virtual_distance

    d_min, d_max = 150.0, 900.0
    code = d_min + 0.25 * (d_max - d_min)
    for reading, eta in (("swapped", 0.25), ("printed", 0.75)):
        f0 = virtual_distance(d_min, d_max, 0.0, eta_reading=reading)
        f1 = virtual_distance(d_min, d_max, 1.0, eta_reading=reading)
        assert linear_coefficient(f0, f1, code) == pytest.approx(eta)
        assert virtual_distance(d_min, d_max, eta, eta_reading=reading) == pytest.approx(code)
    assert relative_difference(90.0, 100.0) == pytest.approx(-0.1)
