"""CSDS baseline: critical UAVs get backups that replace them when they are destroyed.

Source (authors and title not confirmed): "critical sensor determination and substitution",
Int. J. Distributed Sensor Networks, 2015, article 404651. Each sensor decides whether it is a
cut vertex; each critical sensor gets a nearby non-critical backup; when a critical sensor fails
its backup moves to its position; designed for isolated failures. The paper's comparison
(Sec. V-D, V-E) blends it with CEN: ``v = 0.95 CSDS + 0.05 CEN`` (not renormalised), and all UAVs
stop once connected (the oracle stop on true positions).

Variants (constructor option ``variant``)
-----------------------------------------
``"published"`` (default; what produced the paper's figures)
    In the comparison code the call that tells CSDS about a destruction is commented out, so the
    CSDS term is always zero and the published CSDS is CEN at 0.05 m per step. Its other bugs
    (the nearest-backup search never updates its running minimum, so every backup is the last
    non-critical UAV; the backup's velocity is written at the critical UAV's index in the
    critical list; after one substitution a stale destroyed list stalls it) sit behind that dead
    call and cannot change the motion, so this variant reproduces the motion exactly without
    running them (nor the brute-force critical-UAV search, whose result is never used).
``"fixed"``
    Before each destruction the critical UAVs of the remaining swarm are its cut vertices
    (networkx articulation points: the same set the comparison's brute force "remove each UAV
    and recount the clusters" finds); each destroyed critical UAV gets the nearest remaining
    non-critical UAV not already dispatched as its backup, which flies to the destroyed UAV's
    last position (landing on it) and then stops; everyone keeps the 0.05 CEN creep.

Information used: global positions for the critical-UAV test and the backup choice (as in the
comparison code); the CEN term from global positions or the UAV's own database.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from usnet_opt._validation import check_in_range
from usnet_opt.graph import adjacency
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import Controller, Observation, unit_directions
from usnet_opt.methods.hero import cen_directions, check_variant

__all__ = ["CSDS", "critical_uavs"]


def critical_uavs(positions: np.ndarray, link_model: LinkModel) -> np.ndarray:
    """Indices (into ``positions``) of the cut vertices of the link graph: the UAVs whose removal
    increases the number of clusters."""
    import networkx as nx

    graph = nx.from_numpy_array(np.asarray(adjacency(positions, link_model, representation="dense"), dtype=np.int8))
    return np.asarray(sorted(nx.articulation_points(graph)), dtype=int)


class CSDS(Controller):
    """CSDS blended with CEN, ``v = w CSDS + (1 - w) CEN``.

    Parameters
    ----------
    variant : {"published", "fixed"}
        See the module docstring.
    csds_weight : float
        w in [0, 1] (0.95 in the comparison).
    arrival_tolerance : float
        A backup closer than this to its goal has arrived (0.55 m).
    """

    name = "csds"
    label = "CSDS"
    colour = "#8c564b"
    display_order = 70
    information_used = (
        "global positions for the critical-UAV test and the backup choice; the CEN term from "
        "global positions or the UAV's own database (published: only the CEN term acts)"
    )

    def __init__(self, *, variant: str = "published", csds_weight: float = 0.95, arrival_tolerance: float = 0.55) -> None:
        self.variant = check_variant(variant, "CSDS")
        self.csds_weight = check_in_range(csds_weight, "csds_weight", "CSDS", 0.0, 1.0)
        self.arrival_tolerance = check_in_range(arrival_tolerance, "arrival_tolerance", "CSDS", 0.0, np.inf)
        self._goals: np.ndarray | None = None
        self._previous_alive: np.ndarray | None = None
        self.substitutions: list[tuple[int, int, int]] = []  # (step, destroyed critical UAV, backup)

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "kind": self.kind, "variant": self.variant, "csds_weight": self.csds_weight}

    def reset(self, initial_positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> None:
        n = np.asarray(initial_positions).shape[0]
        self._goals = np.full((n, 3), np.nan)
        self._previous_alive = np.ones(n, dtype=bool)
        self.substitutions = []

    def run_info(self) -> dict[str, Any]:
        return {"variant": self.variant, "substitutions": [list(s) for s in self.substitutions]}

    def velocities(self, observation: Observation) -> np.ndarray:
        positions, alive = observation.positions, observation.alive
        if self._goals is None:
            self.reset(positions, link_model=observation.link_model, seed=None)
        velocity = np.zeros_like(positions)
        csds = np.zeros_like(positions)
        if self.variant == "fixed":
            self._dispatch(observation)
            csds = self._backup_steps(positions, alive, observation.speed)
        self._previous_alive = alive.copy()
        if observation.connected:
            return velocity
        blended = self.csds_weight * csds + (1.0 - self.csds_weight) * cen_directions(observation)
        velocity[alive] = blended[alive]
        return velocity

    def _dispatch(self, observation: Observation) -> None:
        destroyed = np.asarray(observation.destroyed_now, dtype=int)
        if destroyed.size == 0:
            return
        positions, alive = observation.positions, observation.alive
        # The swarm just before this step's destructions (positions do not change on destruction).
        before = np.flatnonzero(self._previous_alive | np.isin(np.arange(alive.size), destroyed))
        critical = before[critical_uavs(positions[before], observation.link_model)] if before.size > 2 else np.zeros(0, int)
        lost_critical = np.intersect1d(critical, destroyed)
        candidates = np.setdiff1d(np.flatnonzero(alive), critical)
        candidates = candidates[~np.isfinite(self._goals[candidates, 0])]  # not already dispatched
        for j in lost_critical:
            if candidates.size == 0:
                break
            nearest = int(candidates[np.argmin(np.linalg.norm(positions[candidates] - positions[j], axis=1))])
            self._goals[nearest] = positions[j]
            self.substitutions.append((int(observation.step), int(j), nearest))
            candidates = candidates[candidates != nearest]

    def _backup_steps(self, positions: np.ndarray, alive: np.ndarray, speed: float) -> np.ndarray:
        offset = self._goals - positions
        distance = np.linalg.norm(offset, axis=1)
        active = np.isfinite(distance) & alive
        arrived = active & (distance <= self.arrival_tolerance)
        self._goals[arrived | ~alive] = np.nan
        active &= ~arrived
        safe = np.where(active[:, None], offset, 0.0)
        # Land on the goal when it is closer than one step.
        steps = np.where((distance > speed)[:, None], unit_directions(safe), safe / max(speed, 1e-12))
        return np.where(active[:, None], steps, 0.0)
