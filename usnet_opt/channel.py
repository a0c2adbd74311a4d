"""Air-to-air link budget of Sec. II-A: path loss, small-scale term, CLEC and link range.

The CLEC (eq. CL) reads

    10 alpha log10(4 pi l f_c / v_c) + p_xi(l) <= P + G_1 + G_2 - P_0,

with the small-scale term of eq. (cl_4). Two forms of that term are offered:

* ``"printed"``: exactly as printed, (l / sigma_0^2) exp((-l^2 - rho^2) / (2 sigma_0^2)) I0(2 K l);
* ``"rician"``: the standard Rice density, whose Bessel argument is l rho / sigma_0^2.

With Table II's values the printed term peaks near exp(990) at l = 100 m, so it is anything but
negligible; the Rician form peaks below 0.2 dB. Both are evaluated in log space with the
exponentially scaled Bessel function ``scipy.special.i0e`` so that no intermediate overflows.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.params import ChannelParameters

__all__ = [
    "SmallScaleForm",
    "path_loss_db",
    "small_scale_term_log",
    "small_scale_term_db",
    "clec_margin_db",
    "clec_holds",
    "clec_link_range",
    "path_loss_only_range",
]

SmallScaleForm = Literal["printed", "rician", "none"]
_FORMS = ("printed", "rician", "none")
# exp() of anything above this overflows float64; the term is then "infinitely" large.
_LOG_FLOAT_MAX = float(np.log(np.finfo(float).max))


def _check_form(form: str, owner: str) -> None:
    if form not in _FORMS:
        raise InvalidParameterError(parameter_message("form", owner, f"one of {_FORMS}", form))


def path_loss_db(distance: np.ndarray | float, params: ChannelParameters = ChannelParameters()) -> np.ndarray:
    """Large-scale fading L(l) = 10 alpha log10(4 pi l f_c / v_c) of eq. (cl_3), in dB.

    Distance 0 gives -inf (no loss), which keeps coincident UAVs linked.
    """
    distance = np.asarray(distance, dtype=float)
    with np.errstate(divide="ignore"):
        return 10.0 * params.path_loss_exponent * np.log10(
            4.0 * np.pi * distance * params.carrier_frequency_hz / params.speed_of_light_m_s
        )


def small_scale_term_log(
    distance: np.ndarray | float,
    params: ChannelParameters = ChannelParameters(),
    *,
    form: SmallScaleForm = "printed",
) -> np.ndarray:
    """Natural logarithm of the small-scale term p_xi(l) of eq. (cl_4).

    ``log p = log(l / s) - (l^2 + rho^2) / (2 s) + x + log(i0e(x))`` with s = sigma_0^2 and
    x = 2 K l (printed) or x = l rho / s (Rician); I0(x) = i0e(x) exp(x) keeps it finite.
    Distance 0 gives -inf. For ``form="none"`` the result is -inf everywhere.
    """
    _check_form(form, "small_scale_term_log")
    distance = np.asarray(distance, dtype=float)
    if form == "none":
        return np.full(distance.shape, -np.inf)
    sigma2 = params.scattered_power
    rho2 = params.dominant_power
    if form == "printed":
        argument = 2.0 * params.rice_factor * distance
    else:
        argument = distance * np.sqrt(rho2) / sigma2
    # SciPy's special functions and root finders cost about a second of start-up on this
    # project's machine, and only the fading link models need them: imported where they are used.
    from scipy import special

    with np.errstate(divide="ignore"):
        return (
            np.log(distance / sigma2)
            - (distance**2 + rho2) / (2.0 * sigma2)
            + argument
            + np.log(special.i0e(argument))
        )


def small_scale_term_db(
    distance: np.ndarray | float,
    params: ChannelParameters = ChannelParameters(),
    *,
    form: SmallScaleForm = "printed",
) -> np.ndarray:
    """The small-scale term p_xi(l) itself (the paper adds it in dB); +inf where it overflows."""
    log_term = small_scale_term_log(distance, params, form=form)
    with np.errstate(over="ignore"):
        return np.where(log_term > _LOG_FLOAT_MAX, np.inf, np.exp(np.minimum(log_term, _LOG_FLOAT_MAX)))


def clec_margin_db(
    distance: np.ndarray | float,
    params: ChannelParameters = ChannelParameters(),
    *,
    form: SmallScaleForm = "printed",
) -> np.ndarray:
    """Budget minus the left-hand side of the CLEC (eq. CL); >= 0 means linked.

    Examples
    --------
    >>> float(clec_margin_db(100.0, form="rician")) > 0
    True
    >>> float(clec_margin_db(100.0, form="printed")) == -np.inf
    True
    """
    return params.link_budget_db - path_loss_db(distance, params) - small_scale_term_db(distance, params, form=form)


def clec_holds(
    distance: np.ndarray | float,
    params: ChannelParameters = ChannelParameters(),
    *,
    form: SmallScaleForm = "printed",
) -> np.ndarray:
    """Elementwise CLEC (eq. CL): True where two UAVs at that distance can link."""
    return clec_margin_db(distance, params, form=form) >= 0.0


def path_loss_only_range(params: ChannelParameters = ChannelParameters()) -> float:
    """Closed-form range when the small-scale term is dropped: 10 alpha log10(4 pi l f_c/v_c) = budget.

    With Table II this is 114.7 m; the paper's 120 m comes from writing 4 pi * 8 as 96.
    """
    return float(
        10.0 ** (params.link_budget_db / (10.0 * params.path_loss_exponent))
        * params.speed_of_light_m_s
        / (4.0 * np.pi * params.carrier_frequency_hz)
    )


def clec_link_range(
    params: ChannelParameters = ChannelParameters(),
    *,
    form: SmallScaleForm = "printed",
    scan_points: int = 20_000,
) -> float:
    """Largest l such that the CLEC holds at every distance in (0, l] (found by root finding).

    The margin is scanned on a log-spaced grid from 1e-6 m to twice the path-loss-only range,
    the first sign change is bracketed and refined with ``scipy.optimize.brentq``.

    Raises
    ------
    InvalidParameterError
        When the CLEC fails even at 1e-6 m (no link at any distance).
    """
    _check_form(form, "clec_link_range")
    upper = 2.0 * path_loss_only_range(params)
    grid = np.geomspace(1e-6, upper, scan_points)
    holds = clec_holds(grid, params, form=form)
    if not holds[0]:
        raise InvalidParameterError(
            "The channel parameters of clec_link_range must allow a link at short range. "
            "Got a CLEC that fails at 1e-6 m instead."
        )
    failing = np.flatnonzero(~holds)
    if failing.size == 0:
        return float(upper)
    first_fail = int(failing[0])
    low, high = grid[first_fail - 1], grid[first_fail]

    def margin(value: float) -> float:
        # brentq needs finite values of opposite sign; clip the overflowed side.
        result = float(clec_margin_db(value, params, form=form))
        return max(result, -1e6)

    from scipy import optimize

    return float(optimize.brentq(margin, low, high, xtol=1e-12, rtol=1e-12))
