"""Parameters of the system model (Table II of the paper) and the two presets.

The defaults are the paper's values. The ``reference-code`` preset gathers the choices of the
authors' published code where they differ from the paper (see ``docs`` of each field).

References
----------
Table II ("Parameter settings of UAVs in the Simulations") and Sec. V of the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

from usnet_opt._validation import check_in_range, check_int, check_positive
from usnet_opt.errors import InvalidParameterError, parameter_message

__all__ = [
    "EtaReading",
    "ETA_READINGS",
    "DEFAULT_ETA_READING",
    "check_eta_reading",
    "ChannelParameters",
    "SwarmParameters",
    "MotionParameters",
    "GCOParameters",
    "Preset",
    "PRESETS",
    "get_preset",
    "PAPER_LINK_RANGE_M",
    "DEFAULT_HORIZON_STEPS",
]

#: The paper's simplification of the CLEC: two UAVs are linked iff their distance is <= 120 m.
PAPER_LINK_RANGE_M = 120.0

#: The simulations' horizon T of Sec. V (450 time steps): the one place this number is written.
DEFAULT_HORIZON_STEPS = 450


@dataclass(frozen=True)
class ChannelParameters:
    """Air-to-air channel of Sec. II-A with the values of Table II.

    Attributes
    ----------
    transmit_power_dbm : float
        P, transmitting signal power (30 dBm = 1 W).
    receive_threshold_dbm : float
        P_0, receiving signal power threshold (1.38 dBm).
    gain_receive_dbi, gain_transmit_dbi : float
        G_1 and G_2, antenna gains (6 dBi each).
    path_loss_exponent : float
        alpha in eq. (cl_3) (1).
    carrier_frequency_hz : float
        f_c (2.4 GHz).
    speed_of_light_m_s : float
        v_c (3e8 m/s).
    scattered_power : float
        sigma_0^2, strength of the scattered path (5).
    rice_factor : float
        K = rho^2 / (2 sigma_0^2) (10), so rho^2 = 2 K sigma_0^2 = 100.
    """

    transmit_power_dbm: float = 30.0
    receive_threshold_dbm: float = 1.38
    gain_receive_dbi: float = 6.0
    gain_transmit_dbi: float = 6.0
    path_loss_exponent: float = 1.0
    carrier_frequency_hz: float = 2.4e9
    speed_of_light_m_s: float = 3.0e8
    scattered_power: float = 5.0
    rice_factor: float = 10.0

    def __post_init__(self) -> None:
        owner = "ChannelParameters"
        check_positive(self.path_loss_exponent, "path_loss_exponent", owner)
        check_positive(self.carrier_frequency_hz, "carrier_frequency_hz", owner)
        check_positive(self.speed_of_light_m_s, "speed_of_light_m_s", owner)
        check_positive(self.scattered_power, "scattered_power", owner)
        check_positive(self.rice_factor, "rice_factor", owner, allow_zero=True)
        for name in ("transmit_power_dbm", "receive_threshold_dbm", "gain_receive_dbi", "gain_transmit_dbi"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InvalidParameterError(parameter_message(name, owner, "a finite number (dB)", value))

    @property
    def link_budget_db(self) -> float:
        """P + G_1 + G_2 - P_0, the right-hand side of the CLEC (eq. CL): 40.62 dB by default."""
        return (
            self.transmit_power_dbm
            + self.gain_receive_dbi
            + self.gain_transmit_dbi
            - self.receive_threshold_dbm
        )

    @property
    def dominant_power(self) -> float:
        """rho^2 = 2 K sigma_0^2, the strength of the dominant path (100 by default)."""
        return 2.0 * self.rice_factor * self.scattered_power


@dataclass(frozen=True)
class SwarmParameters:
    """Initial swarm of Sec. V: N UAVs uniform in a box (1000 m x 1000 m x 100 m)."""

    n_uavs: int = 200
    box_m: tuple[float, float, float] = (1000.0, 1000.0, 100.0)

    def __post_init__(self) -> None:
        check_int(self.n_uavs, "n_uavs", "SwarmParameters", minimum=1)
        if len(self.box_m) != 3:
            raise InvalidParameterError(parameter_message("box_m", "SwarmParameters", "3 sides", self.box_m))
        for side in self.box_m:
            check_positive(side, "box_m", "SwarmParameters")


@dataclass(frozen=True)
class MotionParameters:
    """Motion and horizon of the simulations: v_0 = 1 m/step, T = 450, arrival within 0.55 m.

    The horizon's default is :data:`DEFAULT_HORIZON_STEPS`.
    """

    speed_m_per_step: float = 1.0
    horizon_steps: int = DEFAULT_HORIZON_STEPS
    arrival_tolerance_m: float = 0.55

    def __post_init__(self) -> None:
        owner = "MotionParameters"
        check_positive(self.speed_m_per_step, "speed_m_per_step", owner)
        check_int(self.horizon_steps, "horizon_steps", owner, minimum=1)
        check_positive(self.arrival_tolerance_m, "arrival_tolerance_m", owner, allow_zero=True)


EtaReading = Literal["printed", "swapped"]
#: The two readings of eq. (d_range): "printed", d_v = eta d_min + (1 - eta) d_max, and
#: "swapped", d_v = (1 - eta) d_min + eta d_max (see :func:`usnet_opt.graph.virtual_distance`).
ETA_READINGS: tuple[str, ...] = ("printed", "swapped")
#: The reading the evidence supports (Sec. V-B's trends; the claims ledger's ``eta-reading``).
DEFAULT_ETA_READING: EtaReading = "swapped"


def check_eta_reading(reading: str, owner: str) -> str:
    """Return ``reading`` if it is one of :data:`ETA_READINGS`, else raise InvalidParameterError."""
    if reading not in ETA_READINGS:
        raise InvalidParameterError(parameter_message("eta_reading", owner, f"one of {list(ETA_READINGS)}", reading))
    return reading


@dataclass(frozen=True)
class GCOParameters:
    """Hyper-parameters of the virtual graph and the GCO (Sec. III-A).

    Attributes
    ----------
    eta : float
        VRG weight of eq. (d_range); paper eta* = 0.3.
    epsilon : float
        H = epsilon / ||A_v||_inf; paper epsilon* = 1, stated convergence range (0, 1].
    max_iterations : int
        Bound on the GCO iteration to k* (the reference code uses 10,000).
    eta_reading : {"printed", "swapped"}
        Reading of eq. (d_range): ``swapped``, d_v = (1 - eta) d_min + eta d_max (the one Sec. V-B's
        trends support), or ``printed``, d_v = eta d_min + (1 - eta) d_max.
    """

    eta: float = 0.3
    epsilon: float = 1.0
    max_iterations: int = 10_000
    eta_reading: str = DEFAULT_ETA_READING

    def __post_init__(self) -> None:
        owner = "GCOParameters"
        check_in_range(self.eta, "eta", owner, 0.0, 1.0)
        check_eta_reading(self.eta_reading, owner)
        check_positive(self.epsilon, "epsilon", owner)
        check_int(self.max_iterations, "max_iterations", owner, minimum=1)


@dataclass(frozen=True)
class Preset:
    """A named bundle of parameters: ``paper`` (the default) or ``reference-code``."""

    name: str
    channel: ChannelParameters = field(default_factory=ChannelParameters)
    swarm: SwarmParameters = field(default_factory=SwarmParameters)
    motion: MotionParameters = field(default_factory=MotionParameters)
    gco: GCOParameters = field(default_factory=GCOParameters)
    link_range_m: float = PAPER_LINK_RANGE_M
    eigen_tolerance: float = 1e-6
    variant: Literal["paper", "published"] = "paper"

    def with_changes(self, **changes: object) -> "Preset":
        """Return a copy with some fields replaced (dataclasses.replace)."""
        return replace(self, **changes)


PRESETS: dict[str, Preset] = {
    "paper": Preset(name="paper"),
    # The authors' code: d_v = d_min + 0.25 (d_max - d_min), eta = 0.25 in the swapped reading of
    # eq. (d_range) (0.75 in the printed one); H = 0.99 / ||A_v||_inf.
    "reference-code": Preset(
        name="reference-code",
        gco=GCOParameters(eta=0.25, epsilon=0.99, max_iterations=10_000, eta_reading="swapped"),
        variant="published",
    ),
}


def get_preset(name: str) -> Preset:
    """Return the preset called ``name`` ("paper" or "reference-code").

    Raises
    ------
    InvalidParameterError
        When no preset has that name.
    """
    try:
        return PRESETS[name]
    except KeyError:
        raise InvalidParameterError(
            parameter_message("preset", "get_preset", f"one of {sorted(PRESETS)}", name)
        ) from None
