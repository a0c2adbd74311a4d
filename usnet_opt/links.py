"""Link models behind one interface: ``linked(distances) -> bool array`` and ``range``.

* :class:`DistanceThreshold` -- the paper's simplification (Sec. V): linked iff l <= 120 m.
  This is the default link model everywhere.
* :class:`CLECLink` -- the CLEC of eq. (CL) evaluated exactly (small-scale term as printed or in
  the standard Rician form); its ``range`` is found by root finding.

Graph code builds candidate pairs with ``range`` (a KD-tree radius query for large swarms) and
then keeps those for which ``linked`` holds, so a model must link no pair beyond its ``range``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Protocol, runtime_checkable

import numpy as np

from usnet_opt._validation import check_positive
from usnet_opt.channel import SmallScaleForm, clec_holds, clec_link_range
from usnet_opt.params import PAPER_LINK_RANGE_M, ChannelParameters

__all__ = ["LinkModel", "DistanceThreshold", "CLECLink", "DEFAULT_LINK_MODEL", "link_model_from_name"]


@runtime_checkable
class LinkModel(Protocol):
    """What every link model offers."""

    @property
    def range(self) -> float:
        """Largest distance at which two UAVs are linked (every shorter distance links too)."""

    def linked(self, distances: np.ndarray) -> np.ndarray:
        """Elementwise: True where UAVs at these distances can establish a link."""

    def describe(self) -> dict:
        """A JSON-ready description (kind and parameters) for provenance."""


@dataclass(frozen=True)
class DistanceThreshold:
    """Linked iff the distance is at most ``radius`` (the paper's 120 m by default).

    Examples
    --------
    >>> DistanceThreshold().linked(np.array([119.9, 120.0, 120.1])).tolist()
    [True, True, False]
    """

    radius: float = PAPER_LINK_RANGE_M

    def __post_init__(self) -> None:
        check_positive(self.radius, "radius", "DistanceThreshold")

    @property
    def range(self) -> float:
        return float(self.radius)

    def linked(self, distances: np.ndarray) -> np.ndarray:
        return np.asarray(distances, dtype=float) <= self.radius

    def describe(self) -> dict:
        return {"kind": "threshold", "radius_m": float(self.radius)}


@dataclass(frozen=True)
class CLECLink:
    """The communication link establish condition (eq. CL) evaluated exactly.

    Parameters
    ----------
    channel : ChannelParameters
        Table II values by default.
    form : {"printed", "rician", "none"}
        Small-scale term as printed (I0(2 K l)), in the standard Rician form (I0(l rho /
        sigma_0^2)), or dropped.

    Notes
    -----
    With Table II the printed form links only below 0.86 m (the term is astronomically large
    around 100 m); the Rician form and the path-loss-only form give 114.7 m. Neither gives the
    120 m of the paper, which comes from rounding 32 pi l to 96 l.
    """

    channel: ChannelParameters = field(default_factory=ChannelParameters)
    form: SmallScaleForm = "rician"

    @cached_property
    def _range(self) -> float:
        return clec_link_range(self.channel, form=self.form)

    @property
    def range(self) -> float:
        return self._range

    def linked(self, distances: np.ndarray) -> np.ndarray:
        distances = np.asarray(distances, dtype=float)
        # Beyond the first crossing nothing may link (graph code queries pairs within
        # `range`), so a far distance where the printed term happens to be small again is
        # cut off explicitly; inside it the exact CLEC decides.
        return (distances <= self.range) & clec_holds(distances, self.channel, form=self.form)

    def describe(self) -> dict:
        return {"kind": "clec", "form": self.form, "range_m": self.range}


DEFAULT_LINK_MODEL = DistanceThreshold()


def link_model_from_name(name: str) -> LinkModel:
    """Build a link model from a short name: ``threshold``, ``threshold:R``, ``clec-printed``,
    ``clec-rician`` or ``clec-none``."""
    from usnet_opt.errors import InvalidParameterError, parameter_message

    if name == "threshold":
        return DistanceThreshold()
    if name.startswith("threshold:"):
        try:
            return DistanceThreshold(float(name.split(":", 1)[1]))
        except ValueError as exc:
            raise InvalidParameterError(
                parameter_message("link_model", "link_model_from_name", "'threshold:<metres>'", name)
            ) from exc
    if name in ("clec-printed", "clec-rician", "clec-none"):
        return CLECLink(form=name.split("-", 1)[1])  # type: ignore[arg-type]
    raise InvalidParameterError(
        parameter_message(
            "link_model",
            "link_model_from_name",
            "one of 'threshold', 'threshold:R', 'clec-printed', 'clec-rician', 'clec-none'",
            name,
        )
    )
