"""Unit tests of usnet_opt.channel (Sec. II-A: eqs. cl_3, cl_4, CL; Table II)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import special

from usnet_opt import channel as ch
from usnet_opt.errors import InvalidParameterError
from usnet_opt.params import ChannelParameters

TABLE_II = ChannelParameters()


def test_link_budget_of_table_ii():
    assert TABLE_II.link_budget_db == pytest.approx(40.62)
    assert TABLE_II.dominant_power == pytest.approx(100.0)


def test_path_loss_formula_and_zero_distance():
    expected = 10 * math.log10(4 * math.pi * 100 * 2.4e9 / 3e8)
    assert float(ch.path_loss_db(100.0)) == pytest.approx(expected)
    assert float(ch.path_loss_db(0.0)) == -np.inf
    # 4 pi f_c / v_c = 32 pi = 100.5 per metre; the paper's "96 l" gives the 120 m range.
    assert 4 * math.pi * 2.4e9 / 3e8 == pytest.approx(32 * math.pi)


@pytest.mark.parametrize("distance", [0.5, 1.0, 3.0, 10.0, 30.0])
@pytest.mark.parametrize("form", ["printed", "rician"])
def test_small_scale_log_matches_the_direct_formula_where_it_is_finite(distance, form):
    sigma2, rho2, k = 5.0, 100.0, 10.0
    argument = 2 * k * distance if form == "printed" else distance * math.sqrt(rho2) / sigma2
    direct = (distance / sigma2) * math.exp((-(distance**2) - rho2) / (2 * sigma2)) * special.i0(argument)
    if not math.isfinite(direct) or direct == 0:
        raise AssertionError("direct formula overflows: choose a smaller distance")
    assert float(ch.small_scale_term_log(distance, form=form)) == pytest.approx(math.log(direct), rel=1e-9)
    assert float(ch.small_scale_term_db(distance, form=form)) == pytest.approx(direct, rel=1e-9)


def test_printed_term_is_astronomical_near_100_m_and_rician_is_small():
    log_printed = float(ch.small_scale_term_log(100.0, form="printed"))
    assert 900 < log_printed < 1100  # about exp(990): overflows float64
    assert float(ch.small_scale_term_db(100.0, form="printed")) == np.inf
    grid = np.linspace(1, 120, 500)
    assert ch.small_scale_term_db(grid, form="rician").max() < 0.2
    assert np.all(ch.small_scale_term_log(grid, form="none") == -np.inf)


@pytest.mark.parametrize(
    "form, expected", [("printed", 0.861), ("rician", 114.74), ("none", 114.74)]
)
def test_link_range_of_each_form(form, expected):
    value = ch.clec_link_range(TABLE_II, form=form)
    assert value == pytest.approx(expected, abs=5e-3 if form == "printed" else 5e-3)
    # The margin changes sign at the range.
    assert float(ch.clec_margin_db(value * (1 - 1e-6), form=form)) >= 0
    assert float(ch.clec_margin_db(value * (1 + 1e-6), form=form)) < 0
    assert bool(ch.clec_holds(value * 0.5, form=form))


def test_path_loss_only_range_formula():
    budget = TABLE_II.link_budget_db
    expected = 10 ** (budget / 10) * 3e8 / (4 * math.pi * 2.4e9)
    assert ch.path_loss_only_range() == pytest.approx(expected)
    assert ch.path_loss_only_range() == pytest.approx(114.736, abs=1e-3)
    assert ch.clec_link_range(form="none") == pytest.approx(ch.path_loss_only_range(), rel=1e-9)
    # The paper's 120 m: 10 log10(96 l) = 40.62 dB.
    assert 10 ** (budget / 10) / 96 == pytest.approx(120.15, abs=0.01)
    alpha2 = ChannelParameters(path_loss_exponent=2.0)
    assert ch.path_loss_only_range(alpha2) == pytest.approx(10 ** (budget / 20) * 3e8 / (4 * math.pi * 2.4e9))


@given(st.floats(1e-3, 114.0))
def test_rician_clec_holds_inside_the_range(distance):
    assert bool(ch.clec_holds(distance, form="rician"))
    assert float(ch.clec_margin_db(distance, form="none")) > 0


def test_bad_form_and_impossible_channel():
    with pytest.raises(InvalidParameterError, match="'form' parameter of small_scale_term_log"):
        ch.small_scale_term_log(1.0, form="rayleigh")
    with pytest.raises(InvalidParameterError, match="'form' parameter of clec_link_range"):
        ch.clec_link_range(form="x")
    hopeless = ChannelParameters(transmit_power_dbm=-200.0)
    with pytest.raises(InvalidParameterError, match="fails at 1e-6 m"):
        ch.clec_link_range(hopeless, form="none")
