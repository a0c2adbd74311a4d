"""CEN: every remaining UAV flies straight to the centroid of the remaining UAVs (Sec. V-D,
footnote) and all stop as soon as the swarm is connected.

Information used: with global information, the true positions of the remaining UAVs; with the
monitoring mechanism, UAV i's own database (its individual positions of the UAVs in its IISR).
The zero-length direction at the centroid is guarded (the published code returns NaN there).
CEN is a controller; as a planner (where the UAVs are once connected) it is flown by
:func:`usnet_opt.sim.planning.plan_with`.
"""

from __future__ import annotations

import numpy as np

from usnet_opt.methods.base import Controller, Observation, unit_directions

__all__ = ["CEN", "believed_centroids"]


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


class CEN(Controller):
    """Fly to the (believed) centroid at v_0; stop on connection (oracle on true positions)."""

    name = "cen"
    label = "CEN"
    colour = "#7f7f7f"
    display_order = 80
    information_used = (
        "global: true positions of the remaining UAVs; monitoring: the UAV's own database "
        "(individual positions over its IISR)"
    )

    def velocities(self, observation: Observation) -> np.ndarray:
        positions = observation.positions
        velocity = np.zeros_like(positions)
        if observation.connected:
            return velocity
        offset = believed_centroids(observation) - positions
        distance = np.linalg.norm(offset, axis=1, keepdims=True)
        # A UAV closer than one step lands on the centroid instead of overshooting it.
        step = np.where(distance > observation.speed, unit_directions(offset) * observation.speed, offset)
        velocity[observation.alive] = step[observation.alive]
        return velocity

