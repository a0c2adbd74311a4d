"""Tests of usnet_opt.json_ready.to_json_ready, the toolkit's one JSON sanitiser."""

from __future__ import annotations

import enum
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from usnet_opt.errors import InvalidParameterError
from usnet_opt.json_ready import to_json_ready

#: Leaves as the toolkit meets them: Python and NumPy scalars, non-finite floats included.
_leaves = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**53), 2**53),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.floats(allow_nan=True, allow_infinity=True).map(np.float64),
    st.floats(width=32, allow_nan=True, allow_infinity=True).map(np.float32),
    st.integers(-(2**31), 2**31 - 1).map(np.int64),
    st.booleans().map(np.bool_),
)
_values = st.recursive(
    _leaves,
    lambda children: st.one_of(
        st.lists(children, max_size=4),
        st.lists(children, max_size=4).map(tuple),
        st.dictionaries(st.text(max_size=4), children, max_size=4),
        st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4).map(np.array),
    ),
    max_leaves=20,
)


def _finite_everywhere(value) -> bool:
    if isinstance(value, dict):
        return all(_finite_everywhere(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return all(_finite_everywhere(v) for v in value)
    if isinstance(value, np.ndarray):
        return bool(np.all(np.isfinite(value)))
    if isinstance(value, (float, np.floating)):
        return math.isfinite(float(value))
    return True


@given(_values)
def test_output_is_strict_json_and_a_fixed_point(value):
    ready = to_json_ready(value)
    text = json.dumps(ready, allow_nan=False)  # no NaN, no infinity, only JSON types
    assert json.loads(text) == ready
    assert to_json_ready(ready) == ready


@given(_values)
def test_strict_mode_agrees_or_refuses_non_finite_numbers(value):
    if _finite_everywhere(value):
        assert to_json_ready(value, strict=True) == to_json_ready(value)
    else:
        with pytest.raises(InvalidParameterError, match="finite numbers"):
            to_json_ready(value, strict=True, where="parameters")


def test_conversions():
    class Colour(enum.Enum):
        RED = "red"

    @dataclass
    class Point:
        x: float
        y: float

    class WithToDict:
        def to_dict(self):
            return {"a": np.int32(1)}

    assert to_json_ready({"c": Colour.RED, "p": Point(1.0, float("nan")), "t": WithToDict()}) == {
        "c": "red", "p": {"x": 1.0, "y": None}, "t": {"a": 1}
    }
    assert to_json_ready(Path("a") / "b.csv") == str(Path("a") / "b.csv")
    assert to_json_ready({3, 1, 2}) == [1, 2, 3]
    assert to_json_ready({1: "x", np.int64(2): "y"}) == {"1": "x", "2": "y"}
    assert to_json_ready(np.zeros((2, 2), dtype=np.float32)) == [[0.0, 0.0], [0.0, 0.0]]
    assert type(to_json_ready(np.int64(3))) is int and type(to_json_ready(np.float32(0.5))) is float


def test_unknown_types_are_refused():
    with pytest.raises(TypeError, match="object is not JSON serializable|Object of type object"):
        to_json_ready(object())
    for value, pattern in [
        (object(), "must be JSON-ready .* Got a value of type object"),
        ({1: 2}, "must have string keys. Got the key 1"),
        (Path("x"), "type PosixPath|type WindowsPath"),
        (float("inf"), "The trial key must hold finite numbers"),
    ]:
        with pytest.raises(InvalidParameterError, match=pattern):
            to_json_ready(value, strict=True, where="trial key")
