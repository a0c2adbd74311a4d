"""The interface every restoration method implements (see the architecture note).

Two kinds share it, so the simulator and campaigns treat them alike:

* a :class:`Planner` answers a one-off destruction with target positions for every remaining
  UAV (CEN, GCO, CR-MGC, GCN-2017, and the solvers of ``solvers/`` through adapters);
* a :class:`Controller` chooses a velocity for every remaining UAV at every time step from what
  each UAV knows (HERO, SIDR, CSDS, CR-MGCM, CR-MGCM_glob).

A planner becomes a controller by flying each UAV straight to its target at speed v_0
(:class:`PlannerController`). Every plan is re-checked for connectivity by the core graph code
(:func:`checked_plan`): a plan that fails the check is never reported as healed.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np

from usnet_opt._validation import as_positions
from usnet_opt.graph import is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

__all__ = [
    "Plan",
    "Observation",
    "RestorationMethod",
    "Planner",
    "Controller",
    "PlannerController",
    "checked_plan",
    "unit_directions",
]

InformationModel = Literal["global", "monitoring"]


@dataclass
class Plan:
    """A planner's answer to a one-off destruction.

    Attributes
    ----------
    targets : ndarray (n, 3)
        Target position of each remaining UAV, in the order of the input.
    connected : bool
        Whether the targets form one connected network under the link model, as re-checked by
        ``usnet_opt.graph`` (never taken from the method's own claim).
    max_displacement : float
        J_s of problem P1 in metres: max_i ||target_i - p_i||.
    wall_time_s : float
    method : str
    info : dict
        Method-specific facts (k*, whether a fallback was used, solver status, bounds, ...),
        JSON-ready.
    """

    targets: np.ndarray
    connected: bool
    max_displacement: float
    wall_time_s: float
    method: str
    info: dict[str, Any] = field(default_factory=dict)

    def to_dict(self, *, include_targets: bool = False) -> dict[str, Any]:
        """JSON-ready summary (targets as a list of [x, y, z] when asked)."""
        out: dict[str, Any] = {
            "method": self.method,
            "max_displacement_m": float(self.max_displacement),
            "connected": bool(self.connected),
            "wall_time_s": float(self.wall_time_s),
            **self.info,
        }
        if include_targets:
            out["targets"] = np.asarray(self.targets).tolist()
        return out


def checked_plan(
    positions: np.ndarray,
    targets: np.ndarray,
    *,
    method: str,
    link_model: LinkModel,
    wall_time_s: float,
    info: dict[str, Any] | None = None,
) -> Plan:
    """Build a :class:`Plan`, re-checking connectivity of ``targets`` with the core graph code."""
    positions = as_positions(positions, method)
    targets = as_positions(targets, method, name="targets")
    if targets.shape != positions.shape:
        raise ValueError(
            f"The 'targets' of {method} must have the shape of the positions {positions.shape}. "
            f"Got {targets.shape} instead."
        )
    displacement = float(np.linalg.norm(targets - positions, axis=1).max()) if len(positions) else 0.0
    return Plan(
        targets=targets,
        connected=is_connected(targets, link_model),
        max_displacement=displacement,
        wall_time_s=wall_time_s,
        method=method,
        info=dict(info or {}),
    )


@dataclass
class Observation:
    """What the simulator hands a controller at one time step.

    Attributes
    ----------
    step : int
        Time step t (1-based; the destruction of a one-off UED happens at t = 0).
    positions : ndarray (N, 3)
        True positions of all N UAVs (destroyed ones frozen where they died).
    alive : ndarray (N,) of bool
        Membership of I_t.
    destroyed_now : ndarray of int
        Indices destroyed at this step (empty most steps).
    connected : bool
        Whether the remaining UAVs form a CCN on true positions (the oracle check).
    link_model : LinkModel
    speed : float
        v_0 in metres per step.
    rng : numpy.random.Generator
        The run's seeded generator, for methods that need randomness.
    information : {"global", "monitoring"}
    databases : object or None
        The monitoring mechanism's individual databases when ``information == "monitoring"``.
    """

    step: int
    positions: np.ndarray
    alive: np.ndarray
    destroyed_now: np.ndarray
    connected: bool
    link_model: LinkModel
    speed: float
    rng: np.random.Generator
    information: InformationModel = "global"
    databases: Any = None


def unit_directions(vectors: np.ndarray, *, minimum_length: float = 1e-12) -> np.ndarray:
    """Rows of ``vectors`` scaled to unit length; rows shorter than ``minimum_length`` become 0.

    Guards the zero-length direction (the published CEN returns NaN there).
    """
    vectors = np.asarray(vectors, dtype=float)
    lengths = np.linalg.norm(vectors, axis=-1, keepdims=True)
    safe = np.where(lengths > minimum_length, lengths, 1.0)
    return np.where(lengths > minimum_length, vectors / safe, 0.0)


class RestorationMethod(ABC):
    """Common base: a name, a kind and the information the method's UAVs use."""

    name: ClassVar[str] = "method"
    kind: ClassVar[Literal["planner", "controller"]] = "planner"
    #: One sentence on what a UAV knows when it decides (documented per method).
    information_used: ClassVar[str] = "global positions of the remaining UAVs"

    def describe(self) -> dict[str, Any]:
        """JSON-ready description for provenance (name, kind, options)."""
        return {"name": self.name, "kind": self.kind}


class Planner(RestorationMethod):
    """A method that maps the remaining UAVs' positions to target positions (problem P1)."""

    kind: ClassVar[Literal["planner", "controller"]] = "planner"

    def plan(
        self,
        positions: np.ndarray,
        *,
        link_model: LinkModel = DEFAULT_LINK_MODEL,
        seed: int | None = 0,
    ) -> Plan:
        """Plan targets for ``positions`` (n, 3); the result is re-checked for connectivity."""
        positions = as_positions(positions, f"{self.name}.plan")
        start = time.perf_counter()
        targets, info = self._targets(positions, link_model=link_model, seed=seed)
        return checked_plan(
            positions,
            targets,
            method=self.name,
            link_model=link_model,
            wall_time_s=time.perf_counter() - start,
            info=info,
        )

    @abstractmethod
    def _targets(
        self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Return (targets, info) for validated positions."""


class Controller(RestorationMethod):
    """A method that picks a velocity per UAV per step (problem P2)."""

    kind: ClassVar[Literal["planner", "controller"]] = "controller"

    def reset(self, initial_positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> None:
        """Forget any state; called by the simulator before a run with the initial layout."""

    @abstractmethod
    def velocities(self, observation: Observation) -> np.ndarray:
        """Velocities (N, 3) for all UAVs at this step; rows of destroyed UAVs are ignored."""


class PlannerController(Controller):
    """Fly a planner's targets: replan at each destruction, fly straight at v_0, stop on arrival
    (within ``arrival_tolerance``) or as soon as the remaining UAVs are connected.

    With global information the planner sees the remaining UAVs' true positions. With the
    monitoring mechanism every group of UAVs sharing one view (identical databases, e.g. one
    cluster after broadcasting) gets one plan computed on that view (its IISR at its individual
    positions), and each UAV flies to its own row of it; groups replan at each destruction and
    every ``replan_interval`` steps while the swarm is disconnected (the published comparison's
    global inertia counter of 100 steps). The stop is the oracle of the published comparison:
    every UAV stops once the true remaining swarm is connected. A UAV closer to its target than
    one step lands on it exactly (``exact_landing=True``), or, as in the published comparison,
    stops once within ``arrival_tolerance`` (``exact_landing=False``).
    """

    information_used = (
        "global: true positions of the remaining UAVs at each destruction; monitoring: the "
        "group's shared database (IISR and individual positions)"
    )

    def __init__(
        self,
        planner: Planner,
        *,
        arrival_tolerance: float = 0.55,
        replan_interval: int = 100,
        exact_landing: bool = True,
    ) -> None:
        self.planner = planner
        self.arrival_tolerance = arrival_tolerance
        self.exact_landing = exact_landing
        self.replan_interval = replan_interval
        self.name = planner.name  # type: ignore[misc]
        self.targets: np.ndarray | None = None
        self.plans: list[Plan] = []
        self._seed: int | None = 0
        self._since_plan = 0

    def describe(self) -> dict[str, Any]:
        return {**self.planner.describe(), "kind": "planner", "flown_as": "controller"}

    def reset(self, initial_positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> None:
        self.targets = None
        self.plans = []
        self._seed = seed
        self._since_plan = 0

    def _plan_global(self, observation: Observation) -> None:
        positions = observation.positions
        alive = np.flatnonzero(observation.alive)
        plan = self.planner.plan(positions[alive], link_model=observation.link_model, seed=self._seed)
        self.plans.append(plan)
        self.targets = positions.copy()
        self.targets[alive] = plan.targets

    def _plan_per_view(self, observation: Observation) -> None:
        databases = observation.databases
        positions = observation.positions
        self.targets = positions.copy()
        for group in databases.distinct_views(observation.alive):
            indices, view = databases.view_of(int(group[0]))
            if indices.size < 2 or is_connected(view, observation.link_model):
                continue  # this group believes the swarm is connected: it holds position
            plan = self.planner.plan(view, link_model=observation.link_model, seed=self._seed)
            self.plans.append(plan)
            rows = np.searchsorted(indices, group)
            self.targets[group] = plan.targets[rows]

    def velocities(self, observation: Observation) -> np.ndarray:
        positions = observation.positions
        velocity = np.zeros_like(positions)
        if observation.connected:
            return velocity
        monitoring = observation.information == "monitoring" and observation.databases is not None
        self._since_plan += 1
        due = monitoring and self._since_plan > self.replan_interval
        if self.targets is None or observation.destroyed_now.size or due:
            self._since_plan = 0
            if monitoring:
                self._plan_per_view(observation)
            else:
                self._plan_global(observation)
        alive = np.flatnonzero(observation.alive)
        offset = self.targets[alive] - positions[alive]
        distance = np.linalg.norm(offset, axis=1, keepdims=True)
        # Plans that are tight at the link range (the solvers' are) only connect when every UAV
        # lands on its target, so by default the last step lands exactly; the published
        # comparison instead stops within the arrival tolerance (exact_landing=False).
        threshold = 1e-12 if self.exact_landing else self.arrival_tolerance
        moving = distance[:, 0] > threshold
        step = np.where(distance > observation.speed, unit_directions(offset) * observation.speed, offset)
        velocity[alive] = np.where(moving[:, None], step, 0.0)
        return velocity
