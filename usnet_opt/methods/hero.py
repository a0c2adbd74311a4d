"""HERO baseline: neighbours of a destroyed UAV head to where it was, the others follow.

Source (likely; not confirmed): Mi, Yang and Liu, "HERO: A hybrid connectivity restoration
framework for mobile multi-agent networks", IEEE ICRA 2011. Agents that lose a neighbour move
towards its last position; every other agent follows its neighbours' average displacement
("motion synchronisation"), which cascades outwards; 1-hop information; stop when connected.
The paper's comparison (Sec. V-D, V-E) blends the HERO direction with CEN:
``v = 0.8 HERO + 0.2 CEN`` (unit vectors, not renormalised, so |v| <= 1 m per step).

Variants (constructor option ``variant``)
-----------------------------------------
``"published"`` (default; what produced the paper's figures)
    The neighbour graph and each UAV's mean of its neighbours' positions are taken from the
    INITIAL layout once. A remaining UAV that lost at least one initial neighbour heads (unit
    direction) to the mean initial position of its destroyed initial neighbours (zero within
    0.01 m); a UAV that lost none heads along the change of its surviving neighbours' mean
    initial position, which is always zero (both means come from the initial layout). Evident
    bugs reproduced here: the second rule never fires (such UAVs only creep to the centroid at
    0.2 m/step), later destructions still target initial positions, the graph is never updated.
``"fixed"``
    At each destruction, the remaining UAVs linked (on current positions) to a destroyed UAV
    head to the mean of those destroyed neighbours' last positions (landing exactly on it);
    every other remaining UAV moves with the average displacement of its current neighbours at
    the previous step (the cascade of motion synchronisation); same 0.8/0.2 blend with CEN.

Both variants freeze every UAV once the remaining UAVs are connected (the oracle stop on true
positions, as in the comparison).

The CEN term (constructor option ``centering``)
-----------------------------------------------
``"centroid"`` (default)
    Unit direction to the (believed) centroid of the remaining UAVs
    (:func:`cen_directions`).
``"morphica"``
    What MORPHICA's benchmark blends in (lytxzt/morphica-swarm-repair at b151586,
    ``Swarm.take_actions`` mode 1: ``0.2 * centering_fly_v2 + 0.8 * hero``): the direction to
    the point (c, c, c) of :func:`usnet_opt.methods.cen.morphica_centre` (the flattened-array
    "centre" of its ``centering_fly_v2``), zero within 1 m of it. Where the published code
    differs: MORPHICA's HERO module itself is not in the repository's stored files; the HERO
    term it blends is taken to be the group's published one (``variant="published"``, the
    same class in the MDSG and Physics-informed-GAIL repositories), so the benchmark's HERO is
    ``HERO(variant="published", centering="morphica")``. Global information only. That
    assumption is borne out: flown over all 50 cases at D = 50, 100 and 150 (the counts where
    not every run fails) it gives the published HERO cells exactly (benchmarks/RESULTS.md,
    "MORPHICA fidelity"; a slow test pins D = 50).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from usnet_opt._validation import as_positions, check_in_range, check_positive
from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.graph import adjacency
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import Controller, Observation, unit_directions
from usnet_opt.methods.cen import Centering, believed_centroids, check_centering, morphica_centering_directions

__all__ = ["HERO", "believed_alive", "cen_directions", "check_variant"]

Variant = Literal["published", "fixed"]


def believed_alive(observation: Observation) -> np.ndarray:
    """(N, N) bool: row i is the set of UAVs that UAV i believes remain (its IISR under the
    monitoring mechanism, the true I_t otherwise)."""
    if observation.information == "monitoring" and observation.databases is not None:
        return np.asarray(observation.databases.iisr, dtype=bool)
    n = observation.alive.shape[0]
    return np.broadcast_to(observation.alive, (n, n))


def cen_directions(observation: Observation) -> np.ndarray:
    """Unit direction of every UAV towards the centroid it believes in (the CEN term of the
    blended baselines; zero at the centroid)."""
    return unit_directions(believed_centroids(observation) - observation.positions)


def check_variant(variant: Any, owner: str) -> str:
    if variant not in ("published", "fixed"):
        raise InvalidParameterError(parameter_message("variant", owner, "'published' or 'fixed'", variant))
    return str(variant)


class HERO(Controller):
    """HERO blended with CEN, ``v = w HERO + (1 - w) CEN``.

    Parameters
    ----------
    variant : {"published", "fixed"}
        See the module docstring for what each does and which bugs ``published`` keeps.
    hero_weight : float
        w in [0, 1] (0.8 in the comparison).
    arrival_radius : float
        Distance in metres under which the published HERO direction is zero (0.01 m).
    centering : {"centroid", "morphica"}
        The CEN term: the centroid of the remaining UAVs (default) or MORPHICA's benchmark rule
        (see the module docstring).

    Raises
    ------
    InvalidParameterError
        For an unknown variant or centering, or a weight or radius out of range.

    Examples
    --------
    >>> HERO(centering="morphica").describe()["centering"]
    'morphica'
    >>> "centering" in HERO().describe()
    False
    """

    name = "hero"
    label = "HERO"
    colour = "#2ca02c"
    display_order = 50
    information_used = (
        "published: the initial layout (neighbour graph, positions) and which initial neighbours "
        "the UAV believes destroyed (true I_t, or its IISR under monitoring); fixed: its current "
        "1-hop neighbours' positions and last displacements and the last positions of destroyed "
        "neighbours; both add the CEN term from global positions or the UAV's own database "
        "(centering morphica: from the true positions of all UAVs)"
    )

    def __init__(self, *, variant: Variant = "published", hero_weight: float = 0.8, arrival_radius: float = 0.01,
                 centering: Centering = "centroid") -> None:
        self.variant = check_variant(variant, "HERO")
        self.centering = check_centering(centering, "centering", "HERO")
        self.hero_weight = check_in_range(hero_weight, "hero_weight", "HERO", 0.0, 1.0)
        self.arrival_radius = check_positive(arrival_radius, "arrival_radius", "HERO", allow_zero=True)
        self._initial: np.ndarray | None = None
        self._initial_neighbours: np.ndarray | None = None
        self._targets: np.ndarray | None = None
        self._last_velocity: np.ndarray | None = None
        self._published_cache: tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None

    def describe(self) -> dict[str, Any]:
        description = {"name": self.name, "kind": self.kind, "variant": self.variant, "hero_weight": self.hero_weight}
        # The default centring keeps the description of before the option existed.
        return description if self.centering == "centroid" else {**description, "centering": self.centering}

    def reset(self, initial_positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> None:
        initial = as_positions(initial_positions, "HERO.reset", name="initial_positions")
        self._initial = initial.copy()
        self._initial_neighbours = np.asarray(adjacency(initial, link_model, representation="dense"), dtype=bool)
        n = initial.shape[0]
        self._targets = np.full((n, 3), np.nan)
        self._last_velocity = np.zeros((n, 3))
        self._published_cache = None

    def velocities(self, observation: Observation) -> np.ndarray:
        if self._initial is None:
            self.reset(observation.positions, link_model=observation.link_model, seed=None)
        positions = observation.positions
        velocity = np.zeros_like(positions)
        if observation.connected:
            # Nothing to restore: forget goals of destructions that left the swarm connected.
            self._targets[:] = np.nan
            self._last_velocity = velocity.copy()
            return velocity
        if self.variant == "fixed":
            self._record_destructions(observation)
        hero = self._published(observation) if self.variant == "published" else self._fixed(observation)
        centring = (cen_directions(observation) if self.centering == "centroid"
                    else morphica_centering_directions(observation))
        blended = self.hero_weight * hero + (1.0 - self.hero_weight) * centring
        alive = observation.alive
        velocity[alive] = blended[alive]
        self._last_velocity = velocity.copy()
        return velocity

    def _published(self, observation: Observation) -> np.ndarray:
        has_lost, mean_lost, change = self._published_goals(observation)
        towards_lost = mean_lost - observation.positions
        close = np.linalg.norm(towards_lost, axis=1) <= self.arrival_radius
        direction = np.where(close[:, None], 0.0, unit_directions(towards_lost))
        return np.where(has_lost[:, None], direction, change)

    def _published_goals(self, observation: Observation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Who lost an initial neighbour, the mean initial position of the lost ones, and the
        (always zero) synchronisation direction: functions of the initial layout and of who is
        believed alive only, so they are recomputed only when that belief changes (three
        (N, N) x (N, 3) products per step otherwise dominate a 1,000-UAV run)."""
        monitoring = observation.information == "monitoring" and observation.databases is not None
        key = np.asarray(observation.databases.iisr if monitoring else observation.alive, dtype=bool)
        if self._published_cache is not None and np.array_equal(self._published_cache[0], key):
            return self._published_cache[1]
        initial, neighbours = self._initial, self._initial_neighbours
        believed = believed_alive(observation)
        lost = neighbours & ~believed
        kept = neighbours & believed
        lost_count = lost.sum(axis=1)
        mean_lost = (lost.astype(float) @ initial) / np.maximum(lost_count, 1)[:, None]
        # The published "motion synchronisation": change of the surviving neighbours' mean
        # INITIAL position against the mean initial position of all initial neighbours. For a
        # UAV that lost no neighbour both are the same mean, so this is exactly zero (the bug).
        degree = np.maximum(neighbours.sum(axis=1), 1)[:, None]
        mean_all = (neighbours.astype(float) @ initial) / degree
        mean_kept = (kept.astype(float) @ initial) / np.maximum(kept.sum(axis=1), 1)[:, None]
        change = unit_directions(mean_kept - mean_all)
        goals = (lost_count > 0, mean_lost, change)
        self._published_cache = (key.copy(), goals)
        return goals

    def _record_destructions(self, observation: Observation) -> None:
        destroyed = np.asarray(observation.destroyed_now, dtype=int)
        if destroyed.size == 0:
            return
        positions, alive = observation.positions, observation.alive
        remaining = np.flatnonzero(alive)
        gaps = np.linalg.norm(positions[remaining][:, None, :] - positions[destroyed][None, :, :], axis=-1)
        noticed = np.asarray(observation.link_model.linked(gaps), dtype=float)  # (remaining, destroyed)
        counts = noticed.sum(axis=1)
        movers = counts > 0
        # Head to the mean last position of the neighbours destroyed now (replaces older goals).
        self._targets[remaining[movers]] = (noticed[movers] @ positions[destroyed]) / counts[movers][:, None]

    def _fixed(self, observation: Observation) -> np.ndarray:
        positions, alive = observation.positions, observation.alive
        speed = observation.speed
        offset = self._targets - positions
        distance = np.linalg.norm(offset, axis=1)
        has_target = np.isfinite(distance) & alive
        arrived = has_target & (distance <= self.arrival_radius)
        self._targets[arrived] = np.nan
        has_target &= ~arrived
        safe_offset = np.where(has_target[:, None], offset, 0.0)
        # Land on the goal instead of overshooting when it is closer than one step.
        towards = np.where((distance > speed)[:, None], unit_directions(safe_offset), safe_offset / max(speed, 1e-12))
        # Motion synchronisation over the current 1-hop graph of the remaining UAVs.
        linked = np.asarray(adjacency(positions, observation.link_model, representation="dense"), dtype=bool)
        linked &= alive[None, :] & alive[:, None]
        degree = linked.sum(axis=1)
        follow = (linked.astype(float) @ self._last_velocity) / np.maximum(degree, 1)[:, None]
        return np.where(has_target[:, None], towards, follow)
