"""Unit tests of usnet_opt.links (the 120 m threshold and the exact CLEC behind one interface)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from usnet_opt.channel import clec_holds
from usnet_opt.errors import InvalidParameterError
from usnet_opt.links import DEFAULT_LINK_MODEL, CLECLink, DistanceThreshold, LinkModel, link_model_from_name


def test_default_is_the_papers_120_m_threshold():
    assert isinstance(DEFAULT_LINK_MODEL, DistanceThreshold)
    assert DEFAULT_LINK_MODEL.range == 120.0
    assert DEFAULT_LINK_MODEL.linked(np.array([0.0, 119.9, 120.0, 120.1])).tolist() == [True, True, True, False]
    assert DEFAULT_LINK_MODEL.describe() == {"kind": "threshold", "radius_m": 120.0}


@pytest.mark.parametrize("radius", [0.0, -1.0, float("nan"), float("inf")])
def test_threshold_radius_must_be_positive(radius):
    with pytest.raises(InvalidParameterError, match="'radius' parameter of DistanceThreshold"):
        DistanceThreshold(radius)


@pytest.mark.parametrize("form, expected", [("printed", 0.861), ("rician", 114.74), ("none", 114.74)])
def test_clec_link_ranges(form, expected):
    model = CLECLink(form=form)
    assert isinstance(model, LinkModel)
    assert model.range == pytest.approx(expected, abs=5e-3)
    description = model.describe()
    assert description["kind"] == "clec" and description["form"] == form
    json.dumps(description)


@given(st.floats(0.0, 400.0))
def test_clec_link_never_links_beyond_its_range_and_agrees_with_the_clec_inside(distance):
    for form in ("printed", "rician", "none"):
        model = CLECLink(form=form)
        linked = bool(model.linked(np.array([distance]))[0])
        if distance > model.range:
            assert not linked
        else:
            assert linked == bool(clec_holds(distance, form=form))


def test_clec_printed_far_distances_are_cut_off():
    # Beyond its first failure the printed CLEC may hold again far away; the model must not link.
    model = CLECLink(form="printed")
    assert not model.linked(np.array([1.0, 5.0, 200.0])).any()
    assert model.linked(np.array([0.5]))[0]


@pytest.mark.parametrize(
    "name, kind, value",
    [("threshold", DistanceThreshold, 120.0), ("threshold:250", DistanceThreshold, 250.0),
     ("clec-rician", CLECLink, 114.74), ("clec-none", CLECLink, 114.74), ("clec-printed", CLECLink, 0.861)],
)
def test_link_model_from_name(name, kind, value):
    model = link_model_from_name(name)
    assert isinstance(model, kind)
    assert model.range == pytest.approx(value, abs=5e-3)


@pytest.mark.parametrize("name", ["threshold:abc", "clec", "radius:3", ""])
def test_link_model_from_bad_name(name):
    with pytest.raises(InvalidParameterError, match="'link_model' parameter of link_model_from_name"):
        link_model_from_name(name)


def test_threshold_zero_radius_via_name_is_rejected():
    with pytest.raises(InvalidParameterError, match="'link_model' parameter .* Got 'threshold:0'"):
        link_model_from_name("threshold:0")
