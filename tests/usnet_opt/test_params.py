"""Unit tests of usnet_opt.params (Table II, Sec. V, presets)."""

from __future__ import annotations

import dataclasses

import pytest

from usnet_opt.errors import InvalidParameterError
from usnet_opt.params import (
    PAPER_LINK_RANGE_M,
    PRESETS,
    ChannelParameters,
    GCOParameters,
    MotionParameters,
    Preset,
    SwarmParameters,
    get_preset,
)


def test_table_ii_defaults():
    channel = ChannelParameters()
    assert (channel.transmit_power_dbm, channel.receive_threshold_dbm) == (30.0, 1.38)
    assert (channel.gain_receive_dbi, channel.gain_transmit_dbi) == (6.0, 6.0)
    assert channel.path_loss_exponent == 1.0
    assert channel.carrier_frequency_hz == 2.4e9 and channel.speed_of_light_m_s == 3e8
    assert channel.scattered_power == 5.0 and channel.rice_factor == 10.0
    assert PAPER_LINK_RANGE_M == 120.0


def test_swarm_motion_gco_defaults():
    assert SwarmParameters() == SwarmParameters(200, (1000.0, 1000.0, 100.0))
    motion = MotionParameters()
    assert (motion.speed_m_per_step, motion.horizon_steps, motion.arrival_tolerance_m) == (1.0, 450, 0.55)
    assert GCOParameters() == GCOParameters(eta=0.3, epsilon=1.0, max_iterations=10_000)


def test_presets():
    assert set(PRESETS) == {"paper", "reference-code"}
    paper = get_preset("paper")
    assert paper.gco.eta == 0.3 and paper.gco.epsilon == 1.0 and paper.variant == "paper"
    reference = get_preset("reference-code")
    assert reference.gco.eta == 0.25 and reference.gco.epsilon == 0.99 and reference.variant == "published"
    assert paper.gco.eta_reading == reference.gco.eta_reading == "swapped"
    assert reference.eigen_tolerance == 1e-6 and reference.link_range_m == 120.0
    changed = paper.with_changes(link_range_m=100.0)
    assert changed.link_range_m == 100.0 and paper.link_range_m == 120.0 and isinstance(changed, Preset)
    with pytest.raises(InvalidParameterError, match="'preset' parameter of get_preset must be one of"):
        get_preset("fast")


def test_parameters_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        GCOParameters().eta = 0.5  # type: ignore[misc]


@pytest.mark.parametrize(
    "factory, kwargs, name",
    [
        (GCOParameters, {"eta": 1.5}, "eta"),
        (GCOParameters, {"eta": -0.01}, "eta"),
        (GCOParameters, {"epsilon": 0.0}, "epsilon"),
        (GCOParameters, {"epsilon": -1.0}, "epsilon"),
        (GCOParameters, {"max_iterations": 0}, "max_iterations"),
        (SwarmParameters, {"n_uavs": 0}, "n_uavs"),
        (SwarmParameters, {"n_uavs": 2.5}, "n_uavs"),
        (SwarmParameters, {"box_m": (1.0, 0.0, 1.0)}, "box_m"),
        (SwarmParameters, {"box_m": (1.0, 1.0)}, "box_m"),
        (MotionParameters, {"speed_m_per_step": 0.0}, "speed_m_per_step"),
        (MotionParameters, {"horizon_steps": 0}, "horizon_steps"),
        (MotionParameters, {"arrival_tolerance_m": -1.0}, "arrival_tolerance_m"),
        (ChannelParameters, {"path_loss_exponent": 0.0}, "path_loss_exponent"),
        (ChannelParameters, {"scattered_power": -5.0}, "scattered_power"),
        (ChannelParameters, {"rice_factor": -1.0}, "rice_factor"),
        (ChannelParameters, {"transmit_power_dbm": float("nan")}, "transmit_power_dbm"),
    ],
)
def test_bad_parameters_name_themselves(factory, kwargs, name):
    with pytest.raises(ValueError, match=f"'{name}' parameter of {factory.__name__}"):
        factory(**kwargs)


def test_eta_error_message_template():
    with pytest.raises(InvalidParameterError) as info:
        GCOParameters(eta=1.5)
    assert str(info.value) == "The 'eta' parameter of GCOParameters must be in [0.0, 1.0]. Got 1.5 instead."


def test_zero_rice_factor_and_arrival_tolerance_allowed():
    assert ChannelParameters(rice_factor=0.0).dominant_power == 0.0
    assert MotionParameters(arrival_tolerance_m=0.0).arrival_tolerance_m == 0.0


def test_box_with_wrong_number_of_sides_raises_invalid_parameter_error():
    with pytest.raises(InvalidParameterError, match="'box_m' parameter of SwarmParameters"):
        SwarmParameters(box_m=(1.0, 1.0))


def test_non_finite_dbm_message_does_not_demand_a_positive_value():
    assert ChannelParameters(transmit_power_dbm=-10.0).link_budget_db == pytest.approx(0.62)
    with pytest.raises(InvalidParameterError) as info:
        ChannelParameters(transmit_power_dbm=float("nan"))
    assert "> 0" not in str(info.value)


def test_one_horizon_constant_is_the_default_everywhere():
    from usnet_opt.params import DEFAULT_HORIZON_STEPS
    from usnet_opt.sim.ued import Scenario, load_scenarios

    assert DEFAULT_HORIZON_STEPS == 450  # T of Sec. V
    assert MotionParameters().horizon_steps == DEFAULT_HORIZON_STEPS
    assert Scenario("s", events=()).horizon == DEFAULT_HORIZON_STEPS
    assert {scenario.horizon for scenario in load_scenarios()} == {DEFAULT_HORIZON_STEPS}
