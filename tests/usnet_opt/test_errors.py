"""Tests of usnet_opt.errors and of the shared input checks in usnet_opt._validation."""

from __future__ import annotations

import numpy as np
import pytest

from usnet_opt import errors
from usnet_opt._validation import as_positions, check_in_range, check_int, check_positive

BUILTIN = {
    "InvalidParameterError": ValueError,
    "InvalidPositionsError": ValueError,
    "TooFewUAVsError": ValueError,
    "NoSuchMethodError": KeyError,
    "DestructionNotFoundError": RuntimeError,
    "DataFileError": OSError,
    "ConvergenceError": RuntimeError,
    "SolverError": RuntimeError,
    "SolverUnavailableError": ImportError,
}


@pytest.mark.parametrize("name, builtin", sorted(BUILTIN.items()))
def test_hierarchy(name, builtin):
    cls = getattr(errors, name)
    assert issubclass(cls, errors.UsnetError)
    assert issubclass(cls, builtin)
    assert name in errors.__all__


def test_solver_unavailable_is_a_solver_error():
    assert issubclass(errors.SolverUnavailableError, errors.SolverError)


def test_no_such_method_message_is_not_quoted():
    error = errors.NoSuchMethodError("No restoration method called 'x'.")
    assert str(error) == "No restoration method called 'x'."
    assert str(errors.NoSuchMethodError()) == ""


def test_parameter_message_template():
    assert (
        errors.parameter_message("eta", "virtual_graph", "in [0, 1]", 1.5)
        == "The 'eta' parameter of virtual_graph must be in [0, 1]. Got 1.5 instead."
    )
    assert errors.parameter_message("form", "f", "one of x", "y").endswith("Got 'y' instead.")


def test_option_message_template():
    assert (
        errors.option_message("--n", "swarm", "an integer >= 1", 0)
        == "The '--n' option of usnet-opt swarm must be an integer >= 1. Got 0 instead."
    )
    assert "option_message" in errors.__all__


def test_as_positions_accepts_and_converts():
    out = as_positions([[1, 2, 3]], "owner")
    assert out.dtype == float and out.shape == (1, 3)
    assert as_positions(np.zeros((0, 3)), "owner").shape == (0, 3)


@pytest.mark.parametrize(
    "value, error, pattern",
    [
        (np.zeros((2, 4)), errors.InvalidPositionsError, r"'positions' parameter of owner must be an array of shape \(n, 3\). Got 'shape \(2, 4\)'"),
        (np.zeros((2, 3, 1)), errors.InvalidPositionsError, "shape"),
        ([[1, 2, None]], errors.InvalidPositionsError, "finite"),
        ({"a": 1}, errors.InvalidPositionsError, "numbers|shape"),
        (np.array([[0, 0, 0], [0, np.nan, 0]]), errors.InvalidPositionsError, r"row 1 \(counted from 0\)"),
    ],
)
def test_as_positions_rejects(value, error, pattern):
    with pytest.raises(error, match=pattern):
        as_positions(value, "owner")


def test_as_positions_min_count_and_custom_name():
    with pytest.raises(errors.TooFewUAVsError, match="'targets' parameter of owner must be at least 3 UAVs. Got '2 UAVs'"):
        as_positions(np.zeros((2, 3)), "owner", name="targets", min_count=3)


def test_check_in_range_bounds():
    assert check_in_range(0, "eta", "f", 0, 1) == 0.0
    assert check_in_range(1, "eta", "f", 0, 1) == 1.0
    with pytest.raises(errors.InvalidParameterError, match=r"must be in \(0, 1\]"):
        check_in_range(0, "eta", "f", 0, 1, low_open=True)
    with pytest.raises(errors.InvalidParameterError, match=r"must be in \[0, 1\)"):
        check_in_range(1, "eta", "f", 0, 1, high_open=True)
    for bad in (float("nan"), "x", None, 2):
        with pytest.raises(errors.InvalidParameterError, match="'eta' parameter of f"):
            check_in_range(bad, "eta", "f", 0, 1)


def test_check_positive_and_int():
    assert check_positive(2, "x", "f") == 2.0
    assert check_positive(0, "x", "f", allow_zero=True) == 0.0
    for bad in (0, -1, float("inf"), float("nan"), "a", None):
        with pytest.raises(errors.InvalidParameterError, match="'x' parameter of f must be a finite number > 0"):
            check_positive(bad, "x", "f")
    assert check_int(3, "k", "f") == 3 and check_int(np.int64(3), "k", "f") == 3 and check_int(4.0, "k", "f") == 4
    for bad in (True, 2.5, "3", -1):
        with pytest.raises(errors.InvalidParameterError, match="'k' parameter of f must be an integer >= 0"):
            check_int(bad, "k", "f")
