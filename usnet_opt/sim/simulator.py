"""The time-stepped simulator of Sec. II-C: UEDs at their steps, methods called as their kind
requires, clusters recorded per step; J_s for one-off UEDs and J_c (eq. (11)) for
general ones.

J_s in steps is ``steps_to_connect``, the toolkit's one convention; :attr:`SimulationResult.script_js`
gives the published one-off script's count (one less) for comparisons with its tables.

Time convention: step 0 is the layout right after a one-off UED (destruction "at t = 0"); each
step t = 1..T first applies the events scheduled at t, updates the monitoring databases when
they are in use, asks the method for velocities, moves the remaining UAVs and counts the
clusters C_t of the remaining UAVs on their true positions.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable, Literal, Sequence

import numpy as np

from usnet_opt._validation import as_positions, check_int
from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.graph import number_of_clusters
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel
from usnet_opt.methods.base import Controller, Observation, Planner, PlannerController
from usnet_opt.params import MotionParameters
from usnet_opt.sim.ued import DestructionEvent, Scenario

__all__ = ["SimulationResult", "simulate", "as_controller", "RESULT_KEYS", "DEPRECATED_KEYS"]

#: What each key of :meth:`SimulationResult.to_dict` holds (``usnet-opt simulate --json``
#: prints these; its ``--help`` lists them from here).
RESULT_KEYS: dict[str, str] = {
    "method": "the method's registered name",
    "healed": "one-off UED: the remaining UAVs formed one cluster within the horizon; general UED: one cluster at the end",
    "steps_to_connect": "one-off J_s in time steps: the first step, counted after the UAVs' moves, at which the remaining "
                        "UAVs form one cluster (0: the destruction left them connected; null: not healed within the "
                        "horizon, or a general UED)",
    "displacement_at_connection_m": "one-off J_s in metres as flown: the largest distance [m] any remaining UAV is from "
                                    "its start at that step (null when not healed); at most steps_to_connect x the speed "
                                    "(1 m per step) and, for a planner flown straight to its one plan, at most "
                                    "plan_J_s_m: the swarm may connect before the UAVs reach their targets",
    "plan_J_s_m": "a planner's first plan: its J_s [m], the farthest target from its UAV's start (null for "
                               "a controller, which keeps no plan); the plans themselves are in method_info.plans",
    "J_c": "connected time-step ratio (1/T) sum_t 1{C_t = 1} over t = 1..T, eq. (11)",
    "steps_connected": "time steps t in 1..T with one cluster",
    "longest_disconnected_stretch": "the longest run of consecutive time steps with more than one cluster",
    "clusters_at_end": "clusters of the remaining UAVs at step T",
    "remaining_at_end": "UAVs remaining at step T",
    "horizon": "T, the time steps simulated",
    "wall_time_s": "wall time of the whole run [s]",
    "information": "what the UAVs knew: 'global' (true positions) or 'monitoring' (the monitoring mechanism's databases)",
    "seed": "the run's seed",
    "speed_clipped_steps": "time steps at which the method asked for more than the speed limit and was clipped to it",
    "decision_time_total_s": "the method's decision time summed over all steps [s]",
    "online_time_per_step_s": "the method's mean decision time over the disconnected steps [s] (Fig. 17)",
    "events": "the destructions as applied: [{step, destroyed: [UAV indices]}]",
    "clusters_per_step": "C_t for t = 0..T (0 when no UAV remains)",
    "method_info": "facts the method gathered: a planner's plans (each with its J_s_m, the plan's J_s [m]), "
                   "a controller's own counters",
    "deprecated_keys": "keys kept for older readers, each with the key that replaces it",
}

#: Keys :meth:`SimulationResult.to_dict` still writes for older readers, and what replaces each.
DEPRECATED_KEYS: dict[str, str] = {
    "J_s_steps": "steps_to_connect (the same number; J_s_steps will be removed)",
    "J_s_m": "displacement_at_connection_m (the same distance; J_s_m will be removed)",
    "plan_max_displacement_m": "plan_J_s_m (the same distance; plan_max_displacement_m will be removed)",
}

#: Decimal places of the distances in :meth:`SimulationResult.to_dict` (micrometres: the
#: floating-point noise of summed steps, 215.00000000000966 m, is not a measurement).
_DISTANCE_DECIMALS = 6


@dataclass
class SimulationResult:
    """What one simulated run records.

    Attributes
    ----------
    method : str
    clusters_per_step : ndarray (T + 1,) of int
        C_t for t = 0..T (0 when no UAV remains).
    remaining_per_step : ndarray (T + 1,) of int
        |I_t|.
    healed : bool
        One-off: whether the remaining UAVs ever formed one cluster; general UED: whether they
        are one cluster at the horizon.
    steps_to_connect : int or None
        One-off J_s in steps: first t with C_t = 1 (0 when the UED did not disconnect); None
        when never connected, and always None under a general UED.
    J_s_m : float or None
        One-off J_s of problem P1 in metres: max_i ||p_i(t_heal) - p_i(0)|| (None if not healed).
    J_c : float
        Connected time-step ratio (1/T) sum_{t=1..T} 1{C_t = 1} (eq. optimization).
    horizon : int
    wall_time_s : float
    alive : ndarray (N,) of bool
        Final membership of I_T.
    events : list of (step, indices)
        Destructions as applied.
    trajectory : ndarray (T + 1, N, 3) or None
        Positions of all UAVs per step when recorded.
    speed_clipped_steps : int
        Steps at which a method asked for more than v_0 and was clipped to it.
    information : {"global", "monitoring"}
    seed : int or None
    method_info : dict
        Method-specific facts gathered after the run (plans made, replans, ...).
    decision_time_s : ndarray (T,)
        Wall time the method spent deciding the velocities at each step (on-line time, Fig. 17).
    """

    method: str
    clusters_per_step: np.ndarray
    remaining_per_step: np.ndarray
    healed: bool
    steps_to_connect: int | None
    J_s_m: float | None

    @property
    def max_displacement(self) -> float | None:  # rename: keep
        """Deprecated (one release, issue 31): :attr:`J_s_m`."""
        from usnet_opt.methods.solver_result import warn_renamed

        warn_renamed("SimulationResult.max_displacement", "SimulationResult.J_s_m")  # rename: keep
        return self.J_s_m

    J_c: float
    horizon: int
    wall_time_s: float
    alive: np.ndarray
    events: list[tuple[int, list[int]]]
    trajectory: np.ndarray | None = field(default=None, repr=False)
    speed_clipped_steps: int = 0
    information: str = "global"
    seed: int | None = 0
    method_info: dict[str, Any] = field(default_factory=dict)
    decision_time_s: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    @property
    def online_time_per_step_s(self) -> float:
        """Mean decision time over the steps at which the swarm was not connected (the steps
        where the method has work to do; Fig. 17's "on-line execution time at one time step")."""
        if self.decision_time_s.size == 0:
            return 0.0
        busy = self.clusters_per_step[:-1] != 1
        times = self.decision_time_s[busy] if busy.any() else self.decision_time_s
        return float(times.mean())

    @property
    def steps_connected(self) -> int:
        """Number of steps t in 1..T with C_t = 1."""
        return int(np.count_nonzero(self.clusters_per_step[1:] == 1))

    @property
    def longest_disconnected_stretch(self) -> int:
        """Longest run of consecutive steps t in 1..T with C_t > 1."""
        longest = current = 0
        for count in self.clusters_per_step[1:]:
            current = current + 1 if count > 1 else 0
            longest = max(longest, current)
        return longest

    @property
    def script_js(self) -> int:
        """J_s in the published one-off script's convention: disconnected steps counted after
        each move, i.e. steps_to_connect - 1 (0 if connected at once), capped at the horizon."""
        if self.steps_to_connect is None:
            return self.horizon
        return max(self.steps_to_connect - 1, 0)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (without the trajectory): the keys of :data:`RESULT_KEYS`, and the
        deprecated aliases of :data:`DEPRECATED_KEYS`."""
        flown = None if self.J_s_m is None else round(float(self.J_s_m), _DISTANCE_DECIMALS)
        plans = self.method_info.get("plans") or []
        planned = plans[0].get("J_s_m") if plans and isinstance(plans[0], dict) else None
        plan_J_s = None if planned is None else round(float(planned), _DISTANCE_DECIMALS)
        return {
            "method": self.method,
            "healed": bool(self.healed),
            "steps_to_connect": self.steps_to_connect,
            "displacement_at_connection_m": flown,
            "plan_J_s_m": plan_J_s,
            "J_c": float(self.J_c),
            "steps_connected": self.steps_connected,
            "longest_disconnected_stretch": self.longest_disconnected_stretch,
            "clusters_at_end": int(self.clusters_per_step[-1]),
            "remaining_at_end": int(self.remaining_per_step[-1]),
            "horizon": self.horizon,
            "wall_time_s": float(self.wall_time_s),
            "information": self.information,
            "seed": self.seed,
            "speed_clipped_steps": self.speed_clipped_steps,
            "decision_time_total_s": float(self.decision_time_s.sum()),
            "online_time_per_step_s": self.online_time_per_step_s,
            "events": [{"step": step, "destroyed": indices} for step, indices in self.events],
            "clusters_per_step": self.clusters_per_step.astype(int).tolist(),
            "method_info": self.method_info,
            "J_s_steps": self.steps_to_connect,
            "J_s_m": flown,
            "plan_max_displacement_m": plan_J_s,
            "deprecated_keys": dict(DEPRECATED_KEYS),
        }

    def to_pandas(self):
        """Per-step table: step, clusters, remaining, connected."""
        import pandas as pd

        steps = np.arange(self.clusters_per_step.size)
        return pd.DataFrame(
            {
                "step": steps,
                "clusters": self.clusters_per_step,
                "remaining": self.remaining_per_step,
                "connected": self.clusters_per_step == 1,
            }
        )

    def plot(self, ax=None, **kwargs):
        """Clusters versus time step (as in Figs. 12(d), 13 and 14)."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(6, 3.5))
        ax.step(np.arange(self.clusters_per_step.size), self.clusters_per_step, where="post", label=self.method, **kwargs)
        ax.set_xlabel("time step")
        ax.set_ylabel("number of RUAV clusters")
        return ax


def as_controller(method: Controller | Planner, *, arrival_tolerance: float) -> Controller:
    """A controller for ``method``: planners are flown by :class:`PlannerController`."""
    if isinstance(method, Controller):
        return method
    if isinstance(method, Planner):
        return PlannerController(method, arrival_tolerance=arrival_tolerance)
    raise InvalidParameterError(
        parameter_message("method", "simulate", "a Planner, a Controller or a registered name", type(method).__name__)
    )


def simulate(
    initial_positions: np.ndarray,
    method: Controller | Planner | str,
    *,
    destroyed: Sequence[int] | np.ndarray | None = None,
    scenario: Scenario | None = None,
    horizon: int | None = None,
    motion: MotionParameters = MotionParameters(),
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    seed: int | None = 0,
    information: Literal["global", "monitoring"] = "global",
    monitoring_options: dict[str, Any] | None = None,
    record_trajectory: bool = False,
    method_options: dict[str, Any] | None = None,
    progress: Callable[[int], None] | None = None,
) -> SimulationResult:
    """Run one self-healing process.

    Parameters
    ----------
    initial_positions : array (N, 3)
        The swarm before any destruction.
    method : Controller, Planner or str
        A registered name is instantiated with ``method_options``.
    destroyed : sequence of int, optional
        A one-off UED applied at t = 0.
    scenario : Scenario, optional
        A general UED (events at their steps); its horizon is used unless ``horizon`` is given.
    horizon : int, optional
        T (default ``motion.horizon_steps``, i.e. :data:`usnet_opt.params.DEFAULT_HORIZON_STEPS`;
        or the scenario's).
    motion : MotionParameters
        v_0 and the arrival tolerance.
    link_model : LinkModel
    seed : int or None
        Seeds the events' random choices and the method.
    information : {"global", "monitoring"}
        Whether methods see true positions or the monitoring mechanism's databases (Sec. IV-A).
    monitoring_options : dict, optional
        Keyword options of :class:`usnet_opt.sim.monitoring.MonitoringState`.
    record_trajectory : bool
    method_options : dict, optional
    progress : callable, optional
        Called with 1 after each simulated step (e.g. a tqdm bar's ``update``); the run has
        ``horizon`` steps.

    Returns
    -------
    SimulationResult
    """
    start = time.perf_counter()
    positions = as_positions(initial_positions, "simulate").copy()
    controller = _controller_for(method, method_options, information, motion)
    horizon = check_int(
        horizon if horizon is not None else (scenario.horizon if scenario is not None else motion.horizon_steps),
        "horizon",
        "simulate",
        minimum=1,
    )
    swarm = _Swarm(positions, np.ones(positions.shape[0], dtype=bool), link_model, scenario, np.random.default_rng(seed))
    swarm.destroy_at_start(destroyed)
    swarm.apply_events(0)
    controller.reset(swarm.positions.copy(), link_model=link_model, seed=seed)
    databases = _monitoring_databases(information, swarm, monitoring_options)
    # J_s belongs to one-off UEDs; under a general UED "healed" means connected at the end.
    trace = _Trace.start(swarm, horizon, one_off=scenario is None, record_trajectory=record_trajectory)
    current_clusters = trace.clusters[0]
    # Controllers learn of the t = 0 destructions (one-off and scheduled) at their first step.
    pending_destroyed = np.flatnonzero(~swarm.alive)

    for step in range(1, horizon + 1):
        destroyed_now = swarm.apply_events(step)
        if destroyed_now.size:
            current_clusters = swarm.count_clusters()
        # At step 1 nobody has moved since the update at t = 0, but destructions scheduled at
        # step 1 must still be noticed (eq. id_3).
        if databases is not None and (step > 1 or destroyed_now.size):
            databases.update(swarm.positions, swarm.alive, destroyed_now)
        observation = Observation(
            step=step,
            positions=swarm.positions,
            alive=swarm.alive.copy(),
            destroyed_now=pending_destroyed if step == 1 else destroyed_now,
            connected=current_clusters == 1,
            link_model=link_model,
            speed=motion.speed_m_per_step,
            rng=swarm.rng,
            information=information,
            databases=databases,
        )
        decision_start = time.perf_counter()
        velocity = np.asarray(controller.velocities(observation), dtype=float)
        trace.decision_times.append(time.perf_counter() - decision_start)
        velocity, clipped, moved = _limited_velocity(velocity, swarm, motion, controller.name, step)
        trace.clipped_steps += clipped
        if moved:
            swarm.positions = swarm.positions + velocity
            current_clusters = swarm.count_clusters()
        trace.record(step, swarm, current_clusters)
        if progress is not None:
            progress(1)
    return trace.result(controller, swarm, information=information, seed=seed, started=start)


def _controller_for(
    method: Controller | Planner | str, method_options: dict[str, Any] | None, information: str, motion: MotionParameters
) -> Controller:
    """The controller :func:`simulate` runs: a registered name instantiated, a planner flown."""
    if isinstance(method, str):
        from usnet_opt.methods.registry import get_method

        method = get_method(method, **(method_options or {}))
    if information not in ("global", "monitoring"):
        raise InvalidParameterError(parameter_message("information", "simulate", "'global' or 'monitoring'", information))
    return as_controller(method, arrival_tolerance=motion.arrival_tolerance_m)


def _monitoring_databases(information: str, swarm: _Swarm, monitoring_options: dict[str, Any] | None) -> Any:
    """The monitoring mechanism's databases, updated for the t = 0 destructions (None with
    ``information="global"``)."""
    if information != "monitoring":
        return None
    from usnet_opt.sim.monitoring import MonitoringState

    databases = MonitoringState(swarm.positions.copy(), link_model=swarm.link_model, **(monitoring_options or {}))
    initially_destroyed = np.flatnonzero(~swarm.alive)
    databases.update(swarm.positions, swarm.alive, initially_destroyed)
    return databases


def _limited_velocity(
    velocity: np.ndarray, swarm: _Swarm, motion: MotionParameters, name: str, step: int
) -> tuple[np.ndarray, bool, bool]:
    """A method's velocities checked, zero for destroyed UAVs and clipped to the speed v_0.

    Returns the velocities, whether any was clipped, and whether any UAV moves.

    Raises
    ------
    InvalidParameterError
        If the velocities do not have the positions' shape or are not finite for a remaining UAV.
    """
    shape = swarm.positions.shape
    if velocity.shape != shape or not np.all(np.isfinite(velocity[swarm.alive])):
        raise InvalidParameterError(
            f"The velocities of method {name!r} must be finite with shape {shape}. "
            f"Got shape {velocity.shape} (finite: {bool(np.all(np.isfinite(velocity)))}) at step {step} instead."
        )
    velocity[~swarm.alive] = 0.0
    speeds = np.linalg.norm(velocity, axis=1)
    too_fast = speeds > motion.speed_m_per_step * (1.0 + 1e-9)
    clipped = bool(too_fast.any())
    if clipped:
        velocity[too_fast] *= (motion.speed_m_per_step / speeds[too_fast])[:, None]
    return velocity, clipped, bool(np.any(speeds > 0))


@dataclass
class _Swarm:
    """The true swarm during a run: positions, which UAVs remain, and the destructions so far."""

    positions: np.ndarray
    alive: np.ndarray
    link_model: LinkModel
    scenario: Scenario | None
    rng: np.random.Generator
    events: list[tuple[int, list[int]]] = field(default_factory=list)

    def destroy_at_start(self, destroyed: Sequence[int] | np.ndarray | None) -> None:
        """Apply a one-off UED at t = 0 (nothing when ``destroyed`` is None)."""
        if destroyed is None:
            return
        n_total = self.positions.shape[0]
        indices = np.unique(np.asarray(destroyed, dtype=int))
        if indices.size and (indices.min() < 0 or indices.max() >= n_total):
            raise InvalidParameterError(
                parameter_message("destroyed", "simulate", f"indices in [0, {n_total - 1}]", indices.tolist())
            )
        self.alive[indices] = False
        self.events.append((0, indices.tolist()))

    def apply_events(self, step: int) -> np.ndarray:
        """Destroy what the scenario schedules at ``step``; the UAVs destroyed now, sorted."""
        if self.scenario is None:
            return np.zeros(0, dtype=int)
        hit: list[np.ndarray] = []
        for event in self.scenario.events_at(step):
            chosen = event.choose(self.positions, self.alive, self.rng)
            self.alive[chosen] = False
            hit.append(chosen)
        if not hit:
            return np.zeros(0, dtype=int)
        indices = np.unique(np.concatenate(hit))
        self.events.append((step, indices.tolist()))
        return indices

    def count_clusters(self) -> int:
        """C_t: clusters of the remaining UAVs on their true positions (0 when none remains)."""
        remaining = self.positions[self.alive]
        return number_of_clusters(remaining, self.link_model) if remaining.shape[0] else 0


@dataclass
class _Trace:
    """What :func:`simulate` records per step, and the one-off J_s once the swarm connects."""

    clusters: np.ndarray
    remaining: np.ndarray
    trajectory: np.ndarray | None
    origin: np.ndarray
    one_off: bool
    steps_to_connect: int | None
    J_s_m: float | None
    clipped_steps: int = 0
    decision_times: list[float] = field(default_factory=list)

    @classmethod
    def start(cls, swarm: _Swarm, horizon: int, *, one_off: bool, record_trajectory: bool) -> _Trace:
        """The trace at step 0, right after the t = 0 destructions."""
        n_total = swarm.positions.shape[0]
        clusters = np.zeros(horizon + 1, dtype=int)
        remaining = np.zeros(horizon + 1, dtype=int)
        clusters[0] = swarm.count_clusters()
        remaining[0] = int(swarm.alive.sum())
        trajectory = np.empty((horizon + 1, n_total, 3)) if record_trajectory else None
        if trajectory is not None:
            trajectory[0] = swarm.positions
        connected_at_once = one_off and clusters[0] == 1
        return cls(clusters, remaining, trajectory, swarm.positions.copy(), one_off,
                   0 if connected_at_once else None, 0.0 if connected_at_once else None)

    def record(self, step: int, swarm: _Swarm, current_clusters: int) -> None:
        """Step ``step``'s clusters, remaining UAVs and positions; J_s at the first connection."""
        self.clusters[step] = current_clusters
        self.remaining[step] = int(swarm.alive.sum())
        if self.trajectory is not None:
            self.trajectory[step] = swarm.positions
        if self.steps_to_connect is None and current_clusters == 1 and self.one_off:
            self.steps_to_connect = step
            alive = swarm.alive
            self.J_s_m = float(np.linalg.norm(swarm.positions[alive] - self.origin[alive], axis=1).max())

    def result(
        self, controller: Controller, swarm: _Swarm, *, information: str, seed: int | None, started: float
    ) -> SimulationResult:
        """The run's :class:`SimulationResult`, with the facts the method gathered (``started``:
        the run's ``time.perf_counter()`` at its start)."""
        horizon = self.clusters.size - 1
        method_info = {}
        if isinstance(controller, PlannerController):
            method_info["plans"] = [plan.to_dict() for plan in controller.plans]
        elif hasattr(controller, "run_info"):
            method_info = dict(controller.run_info())
        return SimulationResult(
            method=controller.name,
            clusters_per_step=self.clusters,
            remaining_per_step=self.remaining,
            healed=self.steps_to_connect is not None if self.one_off else bool(self.clusters[-1] == 1),
            steps_to_connect=self.steps_to_connect,
            J_s_m=self.J_s_m,
            J_c=float(np.count_nonzero(self.clusters[1:] == 1)) / horizon,
            horizon=horizon,
            wall_time_s=time.perf_counter() - started,
            alive=swarm.alive,
            events=swarm.events,
            trajectory=self.trajectory,
            speed_clipped_steps=self.clipped_steps,
            information=information,
            seed=seed,
            method_info=method_info,
            decision_time_s=np.asarray(self.decision_times),
        )
