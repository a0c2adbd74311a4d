"""MDSG-APF: an artificial potential field towards the destroyed UAVs (the ``mdsg-apf`` method).

Source: the MDSG repository (lytxzt/Multi-hop-Differential-Topology-based-Algorithms-for-
Resilient-Network-of-UAV-Swarm, commit 4e66ff9, ``MDSG_Algorithm/MDSG_APF.py``; arXiv 2411.11342).

At a destruction every remaining UAV i gets one constant velocity

    v_i = alpha * mean_{j in N_k(i)} (p_j - p_i) + (1 - alpha) * (c_D - p_i),

with c_D the mean of the destroyed UAVs' positions and N_k(i) the UAVs within k hops of i on the
link graph of *all* UAVs at their positions at the destruction (destroyed ones included, as the
code computes it). The velocities are scaled by one factor so that the fastest UAV flies at v_0,
and every UAV keeps its velocity until the swarm is connected.

Settings (constructor options)
------------------------------
``alpha = 0.1``; ``hops = (1, ..., 8)``: as the logged runs (``Swarm.py`` calls
``mdsg_apf_khop(..., 8)``), every k in ``hops`` is tried by flying the field in simulation for up
to ``max_steps = 500`` steps and the k that connects first is kept (ties: the smallest k, as
``np.argmin`` does). ``hops=(3,)`` is the paper's fixed k = 3 (``mdsg_apf``).

Where the published code differs from its paper: the paper and the notes describe a fixed
k = 3; the logged runs choose k in 1..8 by simulating each. The k-hop "damage" neighbourhood of
the code contains every UAV within k hops, remaining or destroyed, not only destroyed ones.

Other differences of this implementation: the code's neighbourhood loop reads one hop level too
far when a UAV has fewer than k levels (it would raise); here the available levels are used. A
remaining UAV with no neighbour at all keeps only the second term. When no destroyed UAV is
known (``usnet-opt plan`` is handed the remaining UAVs only) c_D is the remaining UAVs'
centroid, which makes the field CEN-like. In the planar setting (one z for every UAV) the field
has no z component, as in the code's 2-D runs.

Information used: global positions of the remaining UAVs and the last positions of the destroyed
ones.

Examples
--------
>>> import numpy as np
>>> from usnet_opt.sim.simulator import simulate
>>> swarm = np.array([[0, 0, 50], [100, 0, 50], [200, 0, 50], [300, 0, 50.0]])
>>> result = simulate(swarm, MDSGAPF(), destroyed=[1], horizon=100)
>>> result.healed, result.steps_to_connect
(True, 78)
"""

from __future__ import annotations

from typing import Any, ClassVar, Sequence

import numpy as np

from usnet_opt.graph import is_connected
from usnet_opt.links import LinkModel
from usnet_opt._validation import check_in_range, check_int
from usnet_opt.methods._mdsg_common import check_hops, hop_counts
from usnet_opt.methods.base import Controller, Observation, Plan, checked_plan

__all__ = ["MDSGAPF", "apf_velocities"]


def apf_velocities(remaining: np.ndarray, destroyed: np.ndarray, *, hops: int, alpha: float,
                   link_model: LinkModel) -> np.ndarray:
    """The MDSG-APF field (n, 3) for one k, scaled so that the fastest UAV moves 1 m per step.

    Parameters
    ----------
    remaining : array (n, 3)
    destroyed : array (m, 3)
        Last positions of the destroyed UAVs (m may be 0: the remaining centroid stands in).
    hops : int
        k of the neighbourhood.
    alpha : float
    link_model : LinkModel

    Returns
    -------
    ndarray (n, 3)
    """
    everything = np.vstack([remaining, destroyed]) if len(destroyed) else remaining
    n = len(remaining)
    target = destroyed.mean(axis=0) if len(destroyed) else remaining.mean(axis=0)
    reach = hop_counts(everything, link_model)[:n]
    within = (reach >= 1) & (reach <= hops)
    counts = within.sum(axis=1, keepdims=True)
    neighbour_mean = np.where(counts > 0, (within @ everything) / np.maximum(counts, 1), remaining)
    field = alpha * (neighbour_mean - remaining) + (1.0 - alpha) * (target[None, :] - remaining)
    largest = float(np.linalg.norm(field, axis=1).max()) if n else 0.0
    return field / largest if largest > 0 else field


class MDSGAPF(Controller):
    """MDSG-APF: constant potential-field velocities towards the destroyed UAVs.

    Parameters
    ----------
    alpha : float
        Weight of the k-hop neighbourhood term, in [0, 1].
    hops : sequence of int
        The k tried; the one whose simulated flight connects first is flown.
    max_steps : int
        Steps of each simulated flight.
    """

    name: ClassVar[str] = "mdsg-apf"
    label = "MDSG-APF"
    colour = "#e377c2"
    display_order = 75
    information_used: ClassVar[str] = "global positions of the remaining UAVs and last positions of the destroyed UAVs"

    def __init__(self, *, alpha: float = 0.1, hops: Sequence[int] = tuple(range(1, 9)),
                 max_steps: int = 500) -> None:
        self.alpha = check_in_range(alpha, "alpha", "MDSGAPF", 0.0, 1.0)
        self.hops = check_hops(hops, "MDSGAPF")
        self.max_steps = check_int(max_steps, "max_steps", "MDSGAPF", minimum=1)
        self._velocity: np.ndarray | None = None
        self._plans: list[Plan] = []

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "kind": self.kind, "alpha": self.alpha, "hops": list(self.hops),
                "max_steps": self.max_steps}

    def reset(self, initial_positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> None:
        self._velocity = None
        self._plans = []

    def choose(self, remaining: np.ndarray, destroyed: np.ndarray, *, link_model: LinkModel,
               speed: float = 1.0) -> tuple[np.ndarray, dict[str, Any], np.ndarray]:
        """(velocity (n, 3), facts, positions where the chosen flight connects or ends)."""
        best = None
        for k in self.hops:
            velocity = apf_velocities(remaining, destroyed, hops=k, alpha=self.alpha, link_model=link_model) * speed
            current = remaining.copy()
            steps = self.max_steps
            for step in range(self.max_steps + 1):
                if is_connected(current, link_model):
                    steps = step
                    break
                current = current + velocity
            if best is None or steps < best[0]:
                best = (steps, k, velocity, current)
        assert best is not None
        steps, k, velocity, final = best
        return velocity, {"hops": k, "simulated_steps": steps, "hops_tried": list(self.hops)}, final

    def velocities(self, observation: Observation) -> np.ndarray:
        positions = observation.positions
        velocity = np.zeros_like(positions)
        if observation.connected:
            return velocity
        alive = observation.alive
        if self._velocity is None or observation.destroyed_now.size:
            import time

            start = time.perf_counter()
            chosen, info, final = self.choose(positions[alive], positions[~alive], link_model=observation.link_model,
                                              speed=observation.speed)
            self._velocity = np.zeros_like(positions)
            self._velocity[alive] = chosen
            self._plans.append(checked_plan(positions[alive], final, method=self.name, link_model=observation.link_model,
                                            wall_time_s=time.perf_counter() - start, info=info))
        velocity[alive] = self._velocity[alive]
        return velocity

    def run_info(self) -> dict[str, Any]:
        """The simulated flight chosen at each destruction, as checked plans (``Plan.to_dict``)."""
        return {"plans": [plan.to_dict() for plan in self._plans]}
