"""Tests of the method registry and the common method interface."""

from __future__ import annotations

import numpy as np
import pytest

from usnet_opt.errors import NoSuchMethodError
from usnet_opt.links import DEFAULT_LINK_MODEL
from usnet_opt.methods.base import RestorationMethod, checked_plan, unit_directions
from usnet_opt.methods.registry import (
    available_methods,
    get_method,
    method_style,
    register_method,
    unregister_method,
)
from usnet_opt.methods.cen import CEN


def test_unknown_method_names_the_choices():
    with pytest.raises(NoSuchMethodError, match="'cen'"):
        get_method("no-such-method")


def test_paper_methods_are_registered():
    for name in ("cen", "gco", "crmgc", "gcn2017", "hero", "sidr", "csds", "crmgcm", "crmgcm-glob", "mst-socp", "misocp", "nlp"):
        assert name in available_methods()


@pytest.fixture
def runtime_name():
    """A method name registered by the test and removed afterwards, whatever the test did."""
    name = "test-registry-my-cen"
    yield name
    if name in available_methods():
        unregister_method(name)


def test_register_a_callable_and_remove_it(runtime_name):
    register_method(runtime_name, CEN)
    assert isinstance(get_method(runtime_name), CEN)
    unregister_method(runtime_name)
    assert runtime_name not in available_methods()
    with pytest.raises(NoSuchMethodError):
        get_method(runtime_name)


def test_a_taken_name_needs_replace(runtime_name):
    with pytest.raises(ValueError, match="'cen'.*taken"):
        register_method("cen", CEN)
    register_method(runtime_name, CEN)
    with pytest.raises(ValueError, match="taken"):
        register_method(runtime_name, CEN)
    register_method(runtime_name, "usnet_opt.methods.hero:HERO", replace=True)
    assert get_method(runtime_name).name == "hero"


def test_core_methods_cannot_be_unregistered():
    with pytest.raises(NoSuchMethodError, match="registered at run time"):
        unregister_method("cen")


def test_solver_planners_come_from_the_entry_point_group():
    from importlib.metadata import entry_points

    installed = {entry.name for entry in entry_points(group="usnet_opt.methods")}
    assert {"mst-socp", "misocp", "nlp"} <= installed
    assert get_method("mst-socp").name == "mst-socp"


def test_an_unloadable_entry_is_a_clear_error(runtime_name):
    register_method(runtime_name, "usnet_opt.no_such_module:Thing")
    with pytest.raises(NoSuchMethodError, match=f"{runtime_name}.*cannot be loaded"):
        get_method(runtime_name)


def test_every_method_has_its_own_style():
    styles = {name: method_style(name) for name in available_methods()}
    assert styles["crmgc"].label == "CR-MGC" and styles["crmgcm-glob"].label == "CR-MGCM_glob"
    labels = [style.label for style in styles.values()]
    orders = [style.order for style in styles.values()]
    assert len(set(labels)) == len(labels) and len(set(orders)) == len(orders)
    assert all(style.order < RestorationMethod.display_order for style in styles.values())


def test_a_plain_function_factory_gets_a_default_style(runtime_name):
    register_method(runtime_name, lambda: CEN())
    style = method_style(runtime_name)
    assert style.label == runtime_name and style.order == RestorationMethod.display_order


def test_checked_plan_recomputes_connectivity_and_displacement():
    positions = np.array([[0, 0, 0], [300, 0, 0.0]])
    # A plan that claims nothing: the core code decides it is disconnected.
    plan = checked_plan(
        positions, positions + [[10, 0, 0], [-10, 0, 0]], method="x", link_model=DEFAULT_LINK_MODEL, wall_time_s=0.0
    )
    assert not plan.connected and plan.J_s_m == pytest.approx(10.0)
    with pytest.raises(ValueError, match="shape"):
        checked_plan(positions, positions[:1], method="x", link_model=DEFAULT_LINK_MODEL, wall_time_s=0.0)


def test_unit_directions_guard_zero_length():
    directions = unit_directions(np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 0.0]]))
    assert np.allclose(directions, [[0.6, 0.8, 0.0], [0.0, 0.0, 0.0]])
