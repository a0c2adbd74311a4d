"""Tests of the method registry and the common method interface."""

from __future__ import annotations

import numpy as np
import pytest

from usnet_opt.errors import NoSuchMethodError
from usnet_opt.links import DEFAULT_LINK_MODEL
from usnet_opt.methods.base import checked_plan, unit_directions
from usnet_opt.methods.registry import available_methods, get_method, register_method
from usnet_opt.methods.cen import CEN


def test_unknown_method_names_the_choices():
    with pytest.raises(NoSuchMethodError, match="'cen'"):
        get_method("no-such-method")


def test_paper_methods_are_registered():
    for name in ("cen", "gco", "crmgc", "gcn2017", "hero", "sidr", "csds", "crmgcm", "crmgcm-glob", "mst-socp", "misocp", "nlp"):
        assert name in available_methods()


def test_register_a_callable():
    register_method("my-cen", CEN)
    assert isinstance(get_method("my-cen"), CEN)


def test_checked_plan_recomputes_connectivity_and_displacement():
    positions = np.array([[0, 0, 0], [300, 0, 0.0]])
    # A plan that claims nothing: the core code decides it is disconnected.
    plan = checked_plan(
        positions, positions + [[10, 0, 0], [-10, 0, 0]], method="x", link_model=DEFAULT_LINK_MODEL, wall_time_s=0.0
    )
    assert not plan.connected and plan.max_displacement == pytest.approx(10.0)
    with pytest.raises(ValueError, match="shape"):
        checked_plan(positions, positions[:1], method="x", link_model=DEFAULT_LINK_MODEL, wall_time_s=0.0)


def test_unit_directions_guard_zero_length():
    directions = unit_directions(np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 0.0]]))
    assert np.allclose(directions, [[0.6, 0.8, 0.0], [0.0, 0.0, 0.0]])
