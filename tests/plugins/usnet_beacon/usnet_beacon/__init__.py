"""The beacon planner: an example of a method that another package adds to usnet-opt.

Every remaining UAV flies towards the swarm's centroid, all by the same fraction of their
distance to it: the smallest fraction (found by bisection) at which the contracted swarm is
connected under the link model. Contracting everyone to the centroid connects any swarm, so the
planner always heals; it is a simple, certified-feasible baseline, not a good one.

Installing this package (its ``pyproject.toml`` declares the entry point
``usnet_opt.methods: beacon``) makes ``usnet-opt plan --method beacon`` and
``usnet-opt report --method beacon`` work, with the label, colour and order below.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from usnet_opt.graph import is_connected
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import Planner, Proposal

__all__ = ["BeaconPlanner"]


class BeaconPlanner(Planner):
    """Contract the swarm towards its centroid by the least fraction that connects it.

    Parameters
    ----------
    tolerance : float
        Width of the fraction's bisection interval at the end (0 < tolerance < 1).
    """

    name: ClassVar[str] = "beacon"
    label: ClassVar[str] = "Beacon (plugin)"
    colour: ClassVar[str] = "#00a087"
    display_order: ClassVar[int] = 500
    information_used: ClassVar[str] = "global positions of the remaining UAVs"

    def __init__(self, *, tolerance: float = 1e-4) -> None:
        if not 0.0 < float(tolerance) < 1.0:
            raise ValueError(f"The 'tolerance' parameter of BeaconPlanner must be in (0, 1). Got {tolerance!r} instead.")
        self.tolerance = float(tolerance)

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "tolerance": self.tolerance}

    def _targets(self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> Proposal:
        centre = positions.mean(axis=0)

        def contracted(fraction: float) -> np.ndarray:
            return centre + (1.0 - fraction) * (positions - centre)

        low, high, steps = 0.0, 1.0, 0
        if is_connected(positions, link_model):
            high = 0.0
        while high - low > self.tolerance:
            middle = 0.5 * (low + high)
            if is_connected(contracted(middle), link_model):
                high = middle
            else:
                low = middle
            steps += 1
        # `high` always connects (1.0 puts every UAV on the centroid).
        return Proposal(contracted(high), {"fraction": high, "bisection_steps": steps})
