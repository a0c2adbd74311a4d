"""The interface every restoration method implements (see the architecture note).

Two kinds share it, so the simulator and campaigns treat them alike:

* a :class:`Planner` answers a one-off destruction with target positions for every remaining
  UAV (CEN, GCO, CR-MGC, GCN-2017, and the solvers of ``solvers/`` through adapters);
* a :class:`Controller` chooses a velocity for every remaining UAV at every time step from what
  each UAV knows (HERO, SIDR, CSDS, CR-MGCM, CR-MGCM_glob).

A planner becomes a controller by flying each UAV straight to its target at speed v_0
(:class:`PlannerController`); a controller becomes a planner by being flown until the swarm
connects (:func:`usnet_opt.sim.planning.plan_with`, which answers "plan with this method" for
either kind). Every plan is re-checked for connectivity by the core graph code
(:func:`checked_plan`): a plan that fails the check is never reported as healed.

A :class:`Plan` keeps three things apart: the core's own facts (targets, re-checked connectivity,
J_s, the planner's wall time), the method's facts (``info``) and, for the optimisation
formulations, the solver's typed account (:class:`~usnet_opt.methods.solver_result.SolverResult`),
so that no layer can overwrite another's numbers.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, Mapping, NamedTuple

import numpy as np

from usnet_opt._validation import as_positions
from usnet_opt.errors import InvalidPositionsError
from usnet_opt.graph import is_connected
from usnet_opt.json_ready import to_json_ready
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel
from usnet_opt.methods.solver_result import SolverResult, Status, warn_renamed

__all__ = [
    "Plan",
    "Proposal",
    "SolverResult",
    "Status",
    "MethodStyle",
    "PLAN_FIELDS",
    "Observation",
    "RestorationMethod",
    "Planner",
    "Controller",
    "PlannerController",
    "FixedTargetsPlanner",
    "checked_plan",
    "unit_directions",
]

InformationModel = Literal["global", "monitoring"]


#: The keys :meth:`Plan.to_dict` writes itself; a method's ``info`` may not use them.
#: ``"J_s_m"`` is the last release's name of ``"J_s_m"`` (issue 31).
PLAN_FIELDS = frozenset({"method", "J_s_m", "max_displacement_m", "connected", "wall_time_s", "solver", "info",  # rename: keep
                         "targets"})


@dataclass
class Plan:
    """A planner's answer to a one-off destruction (problem P1).

    Attributes
    ----------
    targets : ndarray (n, 3)
        Target position of each remaining UAV, in the order of the input.
    connected : bool
        Whether the targets form one connected network under the link model, as re-checked by
        ``usnet_opt.graph`` (never taken from the method's own claim).
    J_s_m : float
        J_s of problem P1 in metres: max_i ||target_i - p_i|| (``max_displacement`` is its
        deprecated name, :mod:`usnet_opt.methods.solver_result` lists them all).
    wall_time_s : float
        The planner's wall time, solver included.
    method : str
    info : dict
        Method-specific facts (k*, whether a fallback was used, ...), JSON-ready.
    solver : SolverResult or None
        The solver's typed account, for the optimisation formulations
        (:mod:`usnet_opt.methods.solver_result`).

    Examples
    --------
    >>> import numpy as np
    >>> from usnet_opt.links import DEFAULT_LINK_MODEL
    >>> plan = checked_plan(np.zeros((2, 3)), np.array([[0, 0, 0], [50, 0, 0.0]]), method="demo",
    ...                     link_model=DEFAULT_LINK_MODEL, wall_time_s=0.0)
    >>> plan.connected, plan.J_s_m
    (True, 50.0)
    >>> Plan.from_dict(plan.to_dict(include_targets=True)).J_s_m
    50.0
    """

    targets: np.ndarray
    connected: bool
    J_s_m: float
    wall_time_s: float
    method: str
    info: dict[str, Any] = field(default_factory=dict)
    solver: SolverResult | None = None

    @property
    def max_displacement(self) -> float:  # rename: keep
        """Deprecated (one release): :attr:`J_s_m`."""
        warn_renamed("Plan.max_displacement", "Plan.J_s_m")  # rename: keep
        return self.J_s_m

    def to_dict(self, *, include_targets: bool = False) -> dict[str, Any]:
        """JSON-ready summary: the core's facts, the method's ``info`` (never overwriting the
        core's) and ``solver`` (the solver's account, or ``None``); targets when asked."""
        out: dict[str, Any] = {
            "method": self.method,
            "J_s_m": float(self.J_s_m),
            "connected": bool(self.connected),
            "wall_time_s": float(self.wall_time_s),
            "info": to_json_ready(dict(self.info)),
            "solver": self.solver.to_dict() if self.solver is not None else None,
        }
        if include_targets:
            out["targets"] = np.asarray(self.targets).tolist()
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Plan":
        """Inverse of ``to_dict(include_targets=True)``."""
        if "targets" not in data:
            raise ValueError("Plan.from_dict needs the targets: write the plan with to_dict(include_targets=True).")
        solver = data.get("solver")
        if "J_s_m" not in data and "max_displacement_m" in data:  # rename: keep
            warn_renamed("the plan key 'max_displacement_m'", "'J_s_m'")  # rename: keep
            data = {**data, "J_s_m": data["max_displacement_m"]}  # rename: keep
        return cls(
            targets=np.asarray(data["targets"], dtype=float).reshape(-1, 3),
            connected=bool(data["connected"]),
            J_s_m=float(data["J_s_m"]),
            wall_time_s=float(data["wall_time_s"]),
            method=str(data["method"]),
            info=dict(data.get("info") or {}),
            solver=SolverResult.from_dict(solver) if solver is not None else None,
        )


class Proposal(NamedTuple):
    """What a planner's ``_targets`` returns: target positions, the method's facts and, for a
    solver, its typed account. A plain ``(targets, info)`` pair is accepted too."""

    targets: np.ndarray
    info: dict[str, Any] = {}
    solver: SolverResult | None = None


def checked_plan(
    positions: np.ndarray,
    targets: np.ndarray,
    *,
    method: str,
    link_model: LinkModel,
    wall_time_s: float,
    info: dict[str, Any] | None = None,
    solver: SolverResult | None = None,
) -> Plan:
    """Build a :class:`Plan`, re-checking connectivity of ``targets`` with the core graph code.

    Parameters
    ----------
    positions, targets : array (n, 3)
        The remaining UAVs and their planned positions.
    method : str
    link_model : LinkModel
        The model under which connectivity is re-checked.
    wall_time_s : float
    info : dict, optional
        The method's facts (:attr:`Plan.info`); keys of :data:`PLAN_FIELDS` are refused.
    solver : SolverResult, optional

    Raises
    ------
    ValueError
        When the targets' shape differs from the positions' or ``info`` uses a reserved key.
    """
    positions = as_positions(positions, method)
    targets = as_positions(targets, method, name="targets")
    if targets.shape != positions.shape:
        raise ValueError(
            f"The 'targets' of {method} must have the shape of the positions {positions.shape}. "
            f"Got {targets.shape} instead."
        )
    details = dict(info or {})
    clash = sorted(PLAN_FIELDS & set(details))
    if clash:
        raise ValueError(
            f"The info of a {method} plan may not use the plan's own keys {clash}: the core computes them."
        )
    displacement = float(np.linalg.norm(targets - positions, axis=1).max()) if len(positions) else 0.0
    return Plan(
        targets=targets,
        connected=is_connected(targets, link_model),
        J_s_m=displacement,
        wall_time_s=wall_time_s,
        method=method,
        info=details,
        solver=solver,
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


@dataclass(frozen=True)
class MethodStyle:
    """How the reports show a method: its display name, its colour and its place in legends."""

    label: str
    colour: str
    order: int


class RestorationMethod(ABC):
    """Common base: a name, a kind, the information the method's UAVs use and how reports show
    it (``label``, ``colour``, ``display_order``; see :meth:`style`)."""

    name: ClassVar[str] = "method"
    kind: ClassVar[Literal["planner", "controller"]] = "planner"
    #: One sentence on what a UAV knows when it decides (documented per method).
    information_used: ClassVar[str] = "global positions of the remaining UAVs"
    #: The display name in reports (the paper's spelling); the registered name when empty.
    label: ClassVar[str] = ""
    #: A matplotlib colour for the method's curves.
    colour: ClassVar[str] = "#444444"
    #: Place in legends and tables (smaller first); methods of other packages default last.
    display_order: ClassVar[int] = 1000

    @classmethod
    def style(cls) -> MethodStyle:
        """The method's :class:`MethodStyle` (label, colour, order) for reports."""
        return MethodStyle(label=cls.label or cls.name, colour=cls.colour, order=cls.display_order)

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
        proposal = Proposal(*self._targets(positions, link_model=link_model, seed=seed))
        return checked_plan(
            positions,
            proposal.targets,
            method=self.name,
            link_model=link_model,
            wall_time_s=time.perf_counter() - start,
            info=proposal.info,
            solver=proposal.solver,
        )

    @abstractmethod
    def _targets(
        self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None
    ) -> Proposal | tuple[np.ndarray, dict[str, Any]]:
        """Return a :class:`Proposal` (or a ``(targets, info)`` pair) for validated positions."""


class FixedTargetsPlanner(Planner):
    """Targets decided in advance (a certified plan, a plan read from a file), flown as any plan.

    Parameters
    ----------
    targets : array (n, 3)
        One target per remaining UAV, in the order of the positions it will be asked to plan for.

    Raises
    ------
    InvalidPositionsError
        For targets that are not finite (n, 3) coordinates, or, when planning, a number of
        remaining UAVs other than n.

    Examples
    --------
    >>> planner = FixedTargetsPlanner([[0.0, 0, 0], [100, 0, 0]])
    >>> planner.plan(np.array([[0.0, 0, 0], [300, 0, 0]])).connected
    True
    """

    name = "fixed-targets"
    label = "Fixed targets"

    def __init__(self, targets: np.ndarray) -> None:
        self.fixed_targets = as_positions(targets, "FixedTargetsPlanner", name="targets")

    def _targets(self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> Proposal:
        if positions.shape != self.fixed_targets.shape:
            raise InvalidPositionsError(
                f"The 'positions' parameter of FixedTargetsPlanner.plan must hold {self.fixed_targets.shape[0]} UAVs, "
                f"one per fixed target. Got {positions.shape[0]} instead.")
        return Proposal(self.fixed_targets.copy(), {})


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


def __getattr__(name: str) -> Any:
    # The last release's name of the solver's account (issue 31): one result type now.
    if name == "SolverOutcome":
        warn_renamed("usnet_opt.methods.base.SolverOutcome", "usnet_opt.methods.solver_result.SolverResult")
        return SolverResult
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
