"""Input checks shared by the public functions (private module)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from usnet_opt.errors import (
    InvalidParameterError,
    InvalidPositionsError,
    TooFewUAVsError,
    parameter_message,
)

__all__ = ["COORDINATE_LIMIT_M", "COORDINATE_LIMIT_TEXT", "as_positions", "check_in_range", "check_positive", "check_int"]

#: The largest absolute coordinate (metres) a swarm may have. Every Earth-fixed frame a swarm is
#: given in stays far inside it (Earth-centred coordinates reach 6.4e6 m, UTM northings 1e7 m;
#: 1e9 m is 2.6 times the distance to the Moon), and the solvers give the same plan at an offset
#: of 1e9 m as at the origin. Beyond it precision goes: a double's spacing at 1e9 m is 1.2e-7 m,
#: at 1e15 m 0.125 m, a visible share of the 120 m link range; and from about 1.3e154 m the
#: squared distances of the graph code, the bounds and the solvers overflow to infinity.
COORDINATE_LIMIT_M = 1e9

#: What the errors of :data:`COORDINATE_LIMIT_M` say: the limit and why.
COORDINATE_LIMIT_TEXT = (
    f"coordinates of at most {COORDINATE_LIMIT_M:,.0f} m in absolute value (metres; farther out, distances lose "
    "the precision the link range needs and their squares overflow)"
)


def as_positions(
    positions: Any, owner: str, *, name: str = "positions", min_count: int = 0
) -> np.ndarray:
    """Return ``positions`` as a float array of shape (n, 3) of finite coordinates of at most
    :data:`COORDINATE_LIMIT_M` in absolute value, or raise a clear error."""
    try:
        array = np.asarray(positions, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidPositionsError(
            parameter_message(name, owner, "an array of shape (n, 3) of numbers", type(positions).__name__)
        ) from exc
    if array.ndim != 2 or array.shape[1] != 3:
        raise InvalidPositionsError(
            parameter_message(name, owner, "an array of shape (n, 3)", f"shape {array.shape}")
        )
    if not np.all(np.isfinite(array)):
        bad = int(np.argwhere(~np.isfinite(array))[0][0])
        raise InvalidPositionsError(
            f"The '{name}' parameter of {owner} must hold finite coordinates. "
            f"Got a NaN or infinite value in row {bad} (counted from 0) instead."
        )
    if array.size and np.abs(array).max() > COORDINATE_LIMIT_M:
        row = int(np.argwhere(np.abs(array) > COORDINATE_LIMIT_M)[0][0])
        raise InvalidPositionsError(
            f"The '{name}' parameter of {owner} must hold {COORDINATE_LIMIT_TEXT}. "
            f"Got {np.abs(array[row]).max():g} in row {row} (counted from 0) instead."
        )
    if array.shape[0] < min_count:
        raise TooFewUAVsError(
            parameter_message(name, owner, f"at least {min_count} UAVs", f"{array.shape[0]} UAVs")
        )
    return array


def check_in_range(
    value: Any, name: str, owner: str, low: float, high: float, *, low_open: bool = False, high_open: bool = False
) -> float:
    """Return ``value`` as float if it lies in the interval, else raise InvalidParameterError."""
    left = "(" if low_open else "["
    right = ")" if high_open else "]"
    expected = f"in {left}{low}, {high}{right}"
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(parameter_message(name, owner, expected, value)) from exc
    if math.isnan(number):
        raise InvalidParameterError(parameter_message(name, owner, expected, value))
    too_low = number <= low if low_open else number < low
    too_high = number >= high if high_open else number > high
    if too_low or too_high:
        raise InvalidParameterError(parameter_message(name, owner, expected, value))
    return number


def check_positive(value: Any, name: str, owner: str, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite float > 0 (or >= 0) or raise InvalidParameterError."""
    expected = "a finite number >= 0" if allow_zero else "a finite number > 0"
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(parameter_message(name, owner, expected, value)) from exc
    if not math.isfinite(number) or number < 0 or (number == 0 and not allow_zero):
        raise InvalidParameterError(parameter_message(name, owner, expected, value))
    return number


def check_int(value: Any, name: str, owner: str, *, minimum: int = 0) -> int:
    """Return ``value`` as an int >= minimum or raise InvalidParameterError."""
    expected = f"an integer >= {minimum}"
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise InvalidParameterError(parameter_message(name, owner, expected, value))
    if int(value) < minimum:
        raise InvalidParameterError(parameter_message(name, owner, expected, value))
    return int(value)
