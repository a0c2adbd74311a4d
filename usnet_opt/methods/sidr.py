"""SIDR baseline: every RUAV cluster flies towards one fixed rally point.

Source: Chen, Wang, Chang and Wei, "SIDR: A Swarm Intelligence-Based Damage-Resilient Mechanism
for UAV Swarm Networks", IEEE Access 8:77089-77105, 2020 (doi 10.1109/ACCESS.2020.2989614): a
potential-field controller that aggregates the surviving sub-networks into one. The paper's
comparison (Sec. V-D, V-E) reduces it to: split the remaining UAVs into clusters under the link
model; every member of a cluster flies a unit step from the cluster's mean position towards the
fixed point (500, 500, 50) (the centre of the paper's area); no CEN blend; all stop once
connected (the oracle stop on true positions).

The rally point is the centre of the swarm's area (:mod:`usnet_opt.area`, option ``area``): by
default the smallest box that holds the paper's area and the initial swarm, read at the start of
each run, so (500, 500, 50) for every swarm inside the paper's area and the middle of a larger
swarm beyond it; an instance set passes its own area (MORPHICA's N = 1,000 benchmark:
``area=(2250, 2250, 100)``, rally point (1125, 1125, 50)); ``rally_point`` fixes the point itself.

Variants (constructor option ``variant``)
-----------------------------------------
``"published"`` (default; what produced the paper's figures)
    The cluster "mean" is taken over all coordinates at once: one number m, not a 3-vector, so
    the direction is ``unit(rally - (m, m, m))``. Every cluster flies in nearly the same
    direction with equal x and y components and a negative z once m exceeds 50: clusters drift
    in parallel, sink below the box and in practice never connect (the evident bug).
``"fixed"``
    The cluster mean is the 3-vector centroid of its members; a cluster whose centroid is within
    one step of the rally point lands its centroid on it.

Information used: the positions of the UAV's own cluster (exact under the monitoring mechanism
as well, since members broadcast to each other every step) and the fixed rally point.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from usnet_opt.area import check_area, swarm_area
from usnet_opt.graph import cluster_labels
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import Controller, Observation, unit_directions
from usnet_opt.methods.hero import check_variant
from usnet_opt.errors import InvalidParameterError, parameter_message

__all__ = ["SIDR"]


class SIDR(Controller):
    """Clusters fly from their mean position towards ``rally_point`` at v_0.

    Parameters
    ----------
    variant : {"published", "fixed"}
        See the module docstring.
    rally_point : sequence of 3 floats, optional
        The point itself (not with ``area``). Default: the centre of the swarm's area.
    area : None, 3 side lengths or 2 corners
        The swarm's area, whose centre is the rally point (:func:`usnet_opt.area.check_area`).
        None: derived from the initial swarm of each run (:func:`usnet_opt.area.swarm_area`;
        (500, 500, 50) for a swarm inside the paper's area).
    """

    name = "sidr"
    label = "SIDR"
    colour = "#ff7f0e"
    display_order = 60
    information_used = (
        "positions of the UAVs of its own cluster (shared by broadcasting, exact also under "
        "monitoring) and a fixed rally point"
    )

    def __init__(self, *, variant: str = "published", rally_point: Sequence[float] | None = None,
                 area: Any = None) -> None:
        self.variant = check_variant(variant, "SIDR")
        self.area = check_area(area, "SIDR")
        if rally_point is not None and self.area is not None:
            raise InvalidParameterError(parameter_message(
                "rally_point", "SIDR", "None when 'area' is given (the rally point is the area's centre)", rally_point))
        self.fixed_point: np.ndarray | None = None
        if rally_point is not None:
            point = np.asarray(rally_point, dtype=float)
            if point.shape != (3,) or not np.all(np.isfinite(point)):
                raise InvalidParameterError(parameter_message("rally_point", "SIDR", "3 finite coordinates", rally_point))
            self.fixed_point = point
        # The point of the current run; before any run, that of a swarm inside the paper's area.
        self.rally_point = self._point_for(np.empty((0, 3)))

    def _point_for(self, swarm: np.ndarray) -> np.ndarray:
        if self.fixed_point is not None:
            return self.fixed_point.copy()
        return np.asarray(swarm_area(swarm, self.area, owner="SIDR").centre, dtype=float)

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "kind": self.kind, "variant": self.variant,
                "rally_point": None if self.fixed_point is None else self.fixed_point.tolist(),
                "area": None if self.area is None else [list(corner) for corner in self.area]}

    def reset(self, initial_positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> None:
        """Fix the run's rally point: the centre of the area of ``initial_positions``."""
        self.rally_point = self._point_for(np.asarray(initial_positions, dtype=float))

    def run_info(self) -> dict[str, Any]:
        """The rally point the run flew towards."""
        return {"rally_point": self.rally_point.tolist()}

    def velocities(self, observation: Observation) -> np.ndarray:
        positions, alive = observation.positions, observation.alive
        velocity = np.zeros_like(positions)
        if observation.connected or not alive.any():
            return velocity
        remaining = np.flatnonzero(alive)
        count, labels = cluster_labels(positions[remaining], observation.link_model)
        sizes = np.bincount(labels, minlength=count).astype(float)
        sums = np.zeros((count, 3))
        np.add.at(sums, labels, positions[remaining])
        centroids = sums / sizes[:, None]
        if self.variant == "published":
            # One number per cluster: the mean over all members and all three coordinates.
            scalar = centroids.mean(axis=1, keepdims=True)
            offset = self.rally_point[None, :] - np.repeat(scalar, 3, axis=1)
            step = unit_directions(offset) * observation.speed
        else:
            offset = self.rally_point[None, :] - centroids
            distance = np.linalg.norm(offset, axis=1, keepdims=True)
            step = np.where(distance > observation.speed, unit_directions(offset) * observation.speed, offset)
        velocity[remaining] = step[labels]
        return velocity
