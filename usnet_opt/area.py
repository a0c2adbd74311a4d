"""The area a swarm flies in, onto which the learned methods map their networks' frame.

CR-MGC, GCN-2017, MDSG-GC and DEMD (and SIDR's rally point) were written for the paper's area,
1000 m x 1000 m x 100 m (Sec. V; the published codes' ``config_width``, ``config_length`` and
``config_height``): their networks read raw metres and the box-output methods write
0.5 box (tanh(z) + 1). Used as they are on a larger swarm, every target lies in that box and the
plan collapses (issue 28: at N = 2,000 at the paper's density, 3,162 m across, the targets'
median pairwise distance was 0.7 m). So each of them takes an ``area`` option and maps it onto its
network's frame, the paper's area :data:`PAPER_AREA_M`:

* inputs ``(p - lower) * (frame / sides)``, i.e. the swarm as the network would see it in the
  paper's area, so the network works in the regime it was designed (and meta-trained) for;
* box outputs ``lower + 0.5 sides (tanh(z) + 1)``, metre outputs mapped back the same way;
* losses, link tests and J_s stay in metres of the real positions.

``area=None`` (every method's default) derives the area from the positions the method sees
(:func:`swarm_area`): the smallest box that holds the paper's area and every one of them. Why
that default: at the paper's sizes (every swarm drawn in the paper's box, every stored result)
it *is* the paper's area, the map is the identity and the plans are bit for bit those of the
published setting; a swarm that extends beyond it (a larger N at the paper's density, or an
instance set in a larger area) extends the area to hold it, so the targets can reach every place
the swarm occupies. The alternatives: the bounding box of the positions alone would change every
stored plan at 200 UAVs, and the paper-density box sqrt(N/200) x 1000 m needs the swarm's size
before the destruction, which a planner of the remaining UAVs does not see. An instance set with a published area (MORPHICA's N = 1,000
benchmark: 2,250 x 2,250 x 100 m) passes it explicitly: ``area=(2250, 2250, 100)``.

Examples
--------
>>> import numpy as np
>>> swarm_area(np.array([[10.0, 20, 5], [900, 990, 95]])).sides
(1000.0, 1000.0, 100.0)
>>> swarm_area(np.array([[10.0, 20, 5], [3000, 990, 95]])).sides
(3000.0, 1000.0, 100.0)
>>> swarm_area(np.zeros((2, 3)), area=(2250, 2250, 100)).centre
(1125.0, 1125.0, 50.0)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from usnet_opt.errors import InvalidParameterError, parameter_message

__all__ = ["PAPER_AREA_M", "Area", "check_area", "swarm_area"]

#: The paper's area [m] (Sec. V), the frame of every learned method's network.
PAPER_AREA_M: tuple[float, float, float] = (1000.0, 1000.0, 100.0)

_EXPECTED = "None, three positive side lengths [m] (the area [0, x] x [0, y] x [0, z]) or two corners (lower, upper)"


@dataclass(frozen=True)
class Area:
    """An axis-aligned box [lower, upper] in metres.

    Attributes
    ----------
    lower, upper : tuple of 3 floats
        Opposite corners, ``upper > lower`` on every axis.
    """

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]

    @property
    def sides(self) -> tuple[float, float, float]:
        """Side lengths upper - lower."""
        return tuple(float(b - a) for a, b in zip(self.lower, self.upper))  # type: ignore[return-value]

    @property
    def centre(self) -> tuple[float, float, float]:
        """The centre (lower + upper) / 2 (the published codes' central point in the paper's area)."""
        return tuple(float(0.5 * (a + b)) for a, b in zip(self.lower, self.upper))  # type: ignore[return-value]

    def frame_scale(self, frame: tuple[float, float, float] = PAPER_AREA_M) -> np.ndarray:
        """frame / sides per axis: metres of the area to metres of the network's ``frame``."""
        return np.asarray(frame, dtype=float) / np.asarray(self.sides, dtype=float)

    def is_frame(self, frame: tuple[float, float, float] = PAPER_AREA_M) -> bool:
        """Whether the area is the box [0, frame] itself (the map to the frame is the identity)."""
        return all(a == 0.0 for a in self.lower) and all(float(b) == float(f) for b, f in zip(self.upper, frame))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready copy."""
        return {"lower": list(self.lower), "upper": list(self.upper)}


def check_area(value: Any, owner: str) -> tuple[tuple[float, float, float], tuple[float, float, float]] | None:
    """``value`` as the corners ((lower), (upper)) of an area, or None (derive it from the positions).

    Parameters
    ----------
    value : None, Area, 3 side lengths or 2 corners
        Three lengths give [0, x] x [0, y] x [0, z] (the swarm generator's and the instance sets'
        convention); two corners give [lower, upper].
    owner : str
        The function or class named in the error message.

    Raises
    ------
    InvalidParameterError
        For anything else: lengths that are not finite and positive, corners with upper <= lower.

    Examples
    --------
    >>> check_area([2250, 2250, 100], "CRMGC")
    ((0.0, 0.0, 0.0), (2250.0, 2250.0, 100.0))
    >>> check_area(None, "CRMGC") is None
    True
    """
    if value is None:
        return None
    if isinstance(value, Area):
        value = (value.lower, value.upper)
    if isinstance(value, (str, bytes)):
        raise InvalidParameterError(parameter_message("area", owner, _EXPECTED, value))
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError(parameter_message("area", owner, _EXPECTED, value)) from None
    if array.shape == (3,):
        array = np.vstack([np.zeros(3), array])
    if array.shape != (2, 3) or not np.all(np.isfinite(array)) or not np.all(array[1] > array[0]):
        raise InvalidParameterError(parameter_message("area", owner, _EXPECTED, value))
    lower, upper = (tuple(float(v) + 0.0 for v in row) for row in array)
    return lower, upper  # type: ignore[return-value]


def swarm_area(positions: np.ndarray, area: Any = None, *, owner: str = "swarm_area") -> Area:
    """The area of a method's map: ``area`` when given, else derived from ``positions``.

    Parameters
    ----------
    positions : array (k, 3)
        The positions the method sees (the remaining UAVs; a controller also the destroyed UAVs'
        last positions, or the whole initial swarm).
    area : None, Area, 3 side lengths or 2 corners
        See :func:`check_area`. None: the smallest box that holds the paper's area
        [0, 1000] x [0, 1000] x [0, 100] and every position (the module docstring says why).
    owner : str
        Named in error messages.

    Returns
    -------
    Area

    Raises
    ------
    InvalidParameterError
        For a bad ``area``, or positions that are not finite (k, 3).
    """
    chosen = check_area(area, owner)
    if chosen is not None:
        return Area(*chosen)
    points = np.asarray(positions, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or not np.all(np.isfinite(points)):
        raise InvalidParameterError(parameter_message("positions", owner, "finite coordinates of shape (k, 3)",
                                                      f"an array of shape {points.shape}"))
    lower, upper = np.zeros(3), np.asarray(PAPER_AREA_M, dtype=float)
    if len(points):
        lower, upper = np.minimum(lower, points.min(axis=0)), np.maximum(upper, points.max(axis=0))
    return Area(tuple(float(v) + 0.0 for v in lower), tuple(float(v) for v in upper))  # type: ignore[arg-type]
