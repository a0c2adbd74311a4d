"""Tests of usnet_opt.campaign.trial: trial normalisation and the content key."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from usnet_opt.campaign.trial import KEY_SCHEME, Trial, canonical_json, trial_key
from usnet_opt.errors import InvalidParameterError


def test_key_is_sha256_of_canonical_description():
    trial = Trial("exp", {"b": 2, "a": [1, 2.5]}, seed=7, version="v3")
    text = json.dumps(
        {"scheme": KEY_SCHEME, "experiment": "exp", "parameters": {"a": [1, 2.5], "b": 2}, "seed": 7, "version": "v3"},
        sort_keys=True,
        separators=(",", ":"),
    )
    assert trial.key == hashlib.sha256(text.encode()).hexdigest()


def test_key_depends_on_each_result_changing_input():
    base = Trial("exp", {"x": 1}, seed=0)
    variants = [
        Trial("exp2", {"x": 1}, seed=0),
        Trial("exp", {"x": 2}, seed=0),
        Trial("exp", {"x": 1, "y": None}, seed=0),
        Trial("exp", {"x": 1}, seed=1),
        Trial("exp", {"x": 1}, seed=0, version="2"),
    ]
    keys = {base.key} | {variant.key for variant in variants}
    assert len(keys) == len(variants) + 1


def test_normalisation_of_numpy_and_tuples():
    plain = Trial("exp", {"x": 3, "box": [1.0, 2.0], "flag": True}, seed=4)
    numpy = Trial("exp", {"x": np.int64(3), "box": np.array([1.0, 2.0]), "flag": np.bool_(True)}, seed=np.int64(4))
    as_tuple = Trial("exp", {"flag": True, "box": (1.0, 2.0), "x": 3}, seed=4)
    assert plain.key == numpy.key == as_tuple.key
    assert numpy.parameters == {"x": 3, "box": [1.0, 2.0], "flag": True}
    assert type(numpy.parameters["x"]) is int and type(numpy.seed) is int
    assert plain == numpy and len({plain, numpy, as_tuple}) == 1


def test_parameters_are_copied_not_shared():
    parameters = {"x": [1, 2]}
    trial = Trial("exp", parameters, seed=0)
    parameters["x"].append(3)
    assert trial.parameters == {"x": [1, 2]}
    assert trial.key == Trial("exp", {"x": [1, 2]}, seed=0).key


def test_preset_and_to_dict():
    trial = Trial("exp", {"preset": "paper", "n": 5}, seed=2)
    assert trial.preset == "paper"
    assert Trial("exp", {"preset": 3}, seed=2).preset is None
    assert trial.to_dict() == {
        "experiment": "exp", "parameters": {"preset": "paper", "n": 5}, "seed": 2, "version": None, "key": trial.key,
    }


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"experiment": "", "parameters": {}, "seed": 0}, "'experiment' parameter of Trial"),
        ({"experiment": 3, "parameters": {}, "seed": 0}, "'experiment' parameter of Trial"),
        ({"experiment": "e", "parameters": [1], "seed": 0}, "'parameters' parameter of Trial"),
        ({"experiment": "e", "parameters": {}, "seed": -1}, "'seed' parameter of Trial must be an integer >= 0"),
        ({"experiment": "e", "parameters": {}, "seed": 1.0}, "'seed' parameter of Trial"),
        ({"experiment": "e", "parameters": {}, "seed": True}, "'seed' parameter of Trial"),
        ({"experiment": "e", "parameters": {}, "seed": 0, "version": 2}, "'version' parameter of Trial"),
        ({"experiment": "e", "parameters": {"x": float("nan")}, "seed": 0}, "finite numbers"),
        ({"experiment": "e", "parameters": {"x": float("inf")}, "seed": 0}, "finite numbers"),
        ({"experiment": "e", "parameters": {1: 2}, "seed": 0}, "string keys"),
        ({"experiment": "e", "parameters": {"x": object()}, "seed": 0}, "JSON-ready"),
    ],
)
def test_bad_trials_are_refused(kwargs, match):
    with pytest.raises(InvalidParameterError, match=match):
        Trial(**kwargs)


def test_canonical_json_is_compact_and_sorted():
    assert canonical_json({"b": [1, {"d": 1, "c": 2}], "a": "é"}) == '{"a":"é","b":[1,{"c":2,"d":1}]}'


json_scalars = (
    st.none() | st.booleans() | st.integers(-10**6, 10**6)
    | st.floats(allow_nan=False, allow_infinity=False) | st.text(max_size=5)
)
json_values = st.recursive(
    json_scalars,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner, max_size=3),
    max_leaves=8,
)


@given(st.dictionaries(st.text(max_size=6), json_values, max_size=6), st.integers(0, 2**40), st.randoms())
def test_key_ignores_key_order(parameters, seed, random):
    items = list(parameters.items())
    random.shuffle(items)
    shuffled = dict(items)
    assert trial_key("e", parameters, seed) == trial_key("e", shuffled, seed)
    assert Trial("e", parameters, seed).parameters == json.loads(json.dumps(parameters))
