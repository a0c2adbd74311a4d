"""CEN: every remaining UAV flies straight to the centroid of the remaining UAVs (Sec. V-D,
footnote) and all stop as soon as the swarm is connected.

Information used: with global information, the true positions of the remaining UAVs; with the
monitoring mechanism, UAV i's own database (its individual positions of the UAVs in its IISR).
The zero-length direction at the centroid is guarded (the published code returns NaN there).
CEN is a controller; as a planner (where the UAVs are once connected) it is flown by
:func:`usnet_opt.sim.planning.plan_with`.

Variants (constructor option ``variant``)
-----------------------------------------
``"centroid"`` (default)
    The rule above: unit steps towards the (believed) centroid of the remaining UAVs; a UAV
    closer than one step lands on it.
``"morphica"``
    What MORPHICA's benchmark runs as CEN (lytxzt/morphica-swarm-repair at b151586,
    ``Previous_Algorithm/Centering.py``, ``centering_fly_v2``; called by ``Swarm.take_actions``
    in mode 2, and as the 0.2-weighted term of HERO in mode 1). Where the published code differs
    from its description ("fly to the centre of the swarm"): it gathers the remaining UAVs'
    positions with ``np.take(positions, remain_list)`` without an axis, which indexes the
    flattened (N, 3) array, so the "centre" is one number c, the mean of the flat entries at
    the remaining UAVs' indices -- the x, y and z coordinates of the first ~N/3 UAVs (destroyed
    ones included, frozen where they died) -- and every UAV flies to the point (c, c, c). On
    MORPHICA's 1,000-UAV swarm c is about 780 m: the rally point lies about 500 m off the
    area's centre in the plane and about 730 m above the swarm's mean altitude (50 m). A UAV within
    1 m of (c, c, c) stays put (no landing on it). :func:`morphica_centre` computes c;
    :func:`morphica_centering_directions` the directions. Global information only. Flown by the
    simulator over the benchmark's horizon, its steps (:func:`usnet_opt.sim.morphica_instances.benchmark_step`)
    give the published CEN cells (RMST, median, quartiles, failures) exactly at all 19 destroyed
    counts, all 950 cases flown (benchmarks/RESULTS.md, "MORPHICA fidelity"; a slow test pins
    D = 950).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.methods.base import Controller, Observation, unit_directions

__all__ = ["CEN", "CEN_VARIANTS", "MORPHICA_ARRIVAL_RADIUS_M", "believed_centroids", "morphica_centre",
           "morphica_centering_directions", "check_centering"]

Centering = Literal["centroid", "morphica"]

#: The two centring rules (:class:`CEN`'s ``variant``, :class:`usnet_opt.methods.hero.HERO`'s ``centering``).
CEN_VARIANTS: tuple[str, ...] = ("centroid", "morphica")
#: Distance to (c, c, c) under which MORPHICA's centring rule gives a zero direction.
MORPHICA_ARRIVAL_RADIUS_M = 1.0


def check_centering(value: Any, name: str, owner: str) -> str:
    """``value`` if it is one of :data:`CEN_VARIANTS`, else :class:`InvalidParameterError`."""
    if value not in CEN_VARIANTS:
        raise InvalidParameterError(parameter_message(name, owner, f"one of {list(CEN_VARIANTS)}", value))
    return str(value)


def believed_centroids(observation: Observation) -> np.ndarray:
    """Centroid of the remaining UAVs as each UAV sees it, shape (N, 3).

    Global information: the same true centroid for everyone. Monitoring: row i is the mean of
    UAV i's individual positions over its IISR (vectorised over UAVs with one einsum).
    """
    positions, alive = observation.positions, observation.alive
    n = positions.shape[0]
    if observation.information == "monitoring" and observation.databases is not None:
        databases = observation.databases
        membership = databases.iisr.astype(float)  # (N, N): i believes j remains
        counts = np.maximum(membership.sum(axis=1, keepdims=True), 1.0)
        return np.einsum("ij,ijk->ik", membership, databases.known_positions) / counts
    centre = positions[alive].mean(axis=0) if alive.any() else np.zeros(3)
    return np.broadcast_to(centre, (n, 3)).copy()


def morphica_centre(positions: np.ndarray, alive: np.ndarray) -> float:
    """MORPHICA's CEN "centre" c: the mean of the flattened positions at the remaining indices.

    ``np.mean(np.take(positions, remain_list))`` of ``centering_fly_v2``: ``positions`` holds all
    N UAVs (destroyed ones where they died) and ``remain_list`` the remaining UAVs' indices in
    increasing order, so entry k of the flattened array is coordinate ``k % 3`` of UAV ``k // 3``.

    Parameters
    ----------
    positions : ndarray (N, 3)
        Positions of all UAVs.
    alive : ndarray (N,) of bool

    Returns
    -------
    float
        c; every UAV of the benchmark's CEN flies to (c, c, c).

    Raises
    ------
    InvalidParameterError
        When ``alive`` does not have one flag per UAV or no UAV remains.

    Examples
    --------
    >>> positions = np.array([[0.0, 1.0, 2.0], [3.0, 4.0, 5.0], [6.0, 7.0, 8.0]])
    >>> morphica_centre(positions, np.array([True, False, True]))  # flat entries 0 and 2
    1.0
    """
    positions = np.asarray(positions, dtype=float)
    alive = np.asarray(alive, dtype=bool)
    if alive.shape != (positions.shape[0],) or not alive.any():
        raise InvalidParameterError(parameter_message("alive", "morphica_centre",
                                                      f"{positions.shape[0]} flags with at least one True",
                                                      f"shape {alive.shape}, {int(alive.sum())} True"))
    return float(positions.reshape(-1)[np.flatnonzero(alive)].mean())


def morphica_centering_directions(observation: Observation) -> np.ndarray:
    """MORPHICA's ``centering_fly_v2`` directions, shape (N, 3): unit vectors to (c, c, c).

    Zero for destroyed UAVs and for UAVs within :data:`MORPHICA_ARRIVAL_RADIUS_M` of the point.

    Raises
    ------
    InvalidParameterError
        Under the monitoring mechanism: the published rule reads the true positions of all UAVs.
    """
    if observation.information == "monitoring":
        raise InvalidParameterError(parameter_message(
            "information", "morphica_centering_directions",
            "'global' (MORPHICA's centring rule reads every UAV's true position)", observation.information))
    positions, alive = observation.positions, observation.alive
    directions = np.zeros_like(positions, dtype=float)
    if not alive.any():
        return directions
    offset = morphica_centre(positions, alive) - positions
    distance = np.linalg.norm(offset, axis=1)
    moving = alive & (distance >= MORPHICA_ARRIVAL_RADIUS_M)
    directions[moving] = offset[moving] / distance[moving, None]
    return directions


class CEN(Controller):
    """Fly to the (believed) centroid at v_0; stop on connection (oracle on true positions).

    Parameters
    ----------
    variant : {"centroid", "morphica"}
        ``"centroid"`` (default): the centroid of the remaining UAVs; ``"morphica"``: the rule
        MORPHICA's benchmark runs, the point (c, c, c) of :func:`morphica_centre` (see the
        module docstring for where the published code differs from its description).

    Raises
    ------
    InvalidParameterError
        For an unknown variant.

    Examples
    --------
    >>> CEN().describe()
    {'name': 'cen', 'kind': 'controller'}
    >>> CEN(variant="morphica").describe()["variant"]
    'morphica'
    """

    name = "cen"
    label = "CEN"
    colour = "#7f7f7f"
    display_order = 80
    information_used = (
        "global: true positions of the remaining UAVs; monitoring: the UAV's own database "
        "(individual positions over its IISR); variant morphica: true positions of all UAVs"
    )

    def __init__(self, *, variant: Centering = "centroid") -> None:
        self.variant = check_centering(variant, "variant", "CEN")

    def describe(self) -> dict[str, Any]:
        # The default keeps the description (and so the stored trials' provenance) of before
        # the variant existed.
        base = super().describe()
        return base if self.variant == "centroid" else {**base, "variant": self.variant}

    def velocities(self, observation: Observation) -> np.ndarray:
        positions = observation.positions
        velocity = np.zeros_like(positions)
        if observation.connected:
            return velocity
        if self.variant == "morphica":
            return morphica_centering_directions(observation) * observation.speed
        offset = believed_centroids(observation) - positions
        distance = np.linalg.norm(offset, axis=1, keepdims=True)
        # A UAV closer than one step lands on the centroid instead of overshooting it.
        step = np.where(distance > observation.speed, unit_directions(offset) * observation.speed, offset)
        velocity[observation.alive] = step[observation.alive]
        return velocity
