"""CR-MGCM and CR-MGCM_glob (Sec. IV-B, Algorithm 3): CR-MGC run by each UAV on what it knows.

Every remaining UAV i, at every step t (paper's Algorithm 3, ``variant="paper"``, the default):

1. its database D_i,t has been updated by the monitoring mechanism (``usnet_opt.sim.monitoring``);
2. if it cannot tell that the RUAV graph is a CCN (line 4, Omega(lambda = 0 | L_t) > 1; see
   "Reading of the connectivity test" below) and its inertia counter C_I is 0, it runs the
   on-line part of CR-MGC on its view (its individual positions of the UAVs in its IISR) and
   keeps its own row of the output as its target Xi_i;
3. it flies at v_0 towards Xi_i (landing on it, and waiting there, once within one step);
4. C_I counts the steps since the last plan and returns to 0 after kappa steps (the inertia);
5. once it knows the RUAV graph is a CCN it stops and C_I returns to 0.

CR-MGCM_glob is the same with the global information D_G,t in place of every database.

Shared computation. UAVs whose databases are identical (all UAVs of a cluster right after
broadcasting) would compute the same plan from the same seed, so one planner run serves every
UAV of a distinct view; a step costs one run per distinct view among the UAVs that replan, never
one per UAV. With ``reuse_plans=True`` (the default) a view that was planned before, at any
step, bit for bit the same (its IISR and its individual positions over it), keeps that plan
instead of running the planner again: the UAVs keep the plan of a view that has not changed.
For a planner that is a function of its input alone (CR-MGC from the meta initialisation, the
default at n <= 200; the GCO) this is exactly what a rerun would compute; for one that draws from
its seed (a random start, n > 200) a rerun would draw other random parameters for the same
input, which ``reuse_plans=False`` keeps doing. :meth:`CRMGCM.run_info` reports the counts
(``planner_runs``, ``plans_reused``).

Reading of Algorithm 3's counter. As printed, line 10 increments C_I only in the planning
branch, so C_I would stay at 1 and never reach kappa (the UAV would never replan while
disconnected); the text says the UAV "maintains the flying directions kappa steps before
rerunning", so C_I counts every step here. The printed algorithm has no replan at a
destruction: a destruction during the flight is taken into account at the next replan (kappa
steps at most), or at once when the swarm had been connected (C_I is 0 then).

Reading of the connectivity test (option ``connectivity_test``). Line 3 computes L_t from "the
RUAV graph formed by" the individual positions. Read literally (``"positions"``), the graph is
drawn on the view's positions, stale ones and destroyed-but-unnoticed UAVs included. After a
split every cluster keeps the others at the positions they had when last heard, so a cluster's
view soon looks connected while the true swarm is split, and its UAVs stop for good. Measured on
general-01 (200 UAVs, seed 0): the destruction at step 10 leaves a lone UAV that noticed only
its own destroyed neighbours (49 destroyed UAVs stay in its IISR) and holds everybody at step-9
positions; its view looks connected from step 43 (CR-MGC, reference-code preset, width 64) or 26
(GCO), it stops there, and the swarm stays split to the horizon (J_c = 0.02 with both planners;
with the GCO the main cluster's stale view looks connected from step 72 as well). This
contradicts Sec. IV-A itself: a broadcast reaches the sender's whole cluster at step t (eq.
id_1, no delay), so a UAV that did not hear from a member of its IISR knows that member is
outside its cluster, i.e. that the RUAV graph is not a CCN; and the text says that at the steps
when the RUAV graph forms a CCN every UAV holds D_G,t.

The default ``"broadcasts"`` reads line 4 with this knowledge: the UAV takes the else branch
(stop, C_I <- 0) only when it heard every member of its IISR at this step
(:meth:`usnet_opt.sim.monitoring.MonitoringState.hears_whole_iisr`) and its view, then made of
current positions only, is connected (automatic without ghost relays, where the UAVs heard are
the UAV's cluster; with ghost relays broadcasts also cross dead UAVs between clusters, so the
positions still decide). Otherwise it is in the Omega > 1 branch; it reruns CR-MGC when C_I is 0
and its view's positions are disconnected, and keeps its target Xi_i when they look connected
(CR-MGC on a connected input returns the input itself, which would be the same false stop by
another way).

A UAV with a destroyed UAV that no survivor noticed (eq. id_3 needs a surviving neighbour) in
its IISR never hears it, so it never takes the stop branch: it waits at its target and reruns
every kappa steps while that phantom looks disconnected in its view. With global information
both tests coincide.

The published comparison (``variant="published"``) differs; facts from its code:

* an oracle stop: every velocity is zero while the remaining UAVs are connected on true
  positions (instead of each UAV's own view);
* clusters come from true positions; each cluster uses its first member's database for all of
  its members (clusters whose first members hold identical databases share one planner run
  here; the comparison code ran one per cluster, with the same result) and replans (CR-MGC on that whole IISR, UAVs of other clusters included at their
  stale positions, their targets discarded) at every new destruction and whenever a global
  inertia counter exceeds ``inertia`` (100) steps (reset at each destruction); with global
  information it replans only at destructions (one plan for the whole swarm);
* a bug: after a replan the velocities are copied by position in the remaining list instead of
  by UAV id, so the first step after each replan uses another UAV's direction whenever the view
  differs from the remaining list (reproduced here; it cannot occur with global information).

Information used: CR-MGCM, the UAV's own database (its IISR and its individual positions);
CR-MGCM_glob, the true positions of the remaining UAVs at every step.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from usnet_opt._validation import check_int, check_positive
from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.graph import cluster_labels, is_connected
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import Controller, Observation, Planner, unit_directions

__all__ = ["CRMGCM", "CRMGCMGlobal"]


class CRMGCM(Controller):
    """Algorithm 3: each UAV runs CR-MGC on its own database (shared per distinct view).

    Parameters
    ----------
    planner : Planner, optional
        The planner run on each view. Default: ``get_method(planner_name, **planner_options)``,
        i.e. CR-MGC, built once at the first :meth:`reset` and reused across runs.
    planner_name : str
        Registered planner used when ``planner`` is not given ("crmgc").
    inertia : int
        kappa, the number of steps a UAV keeps its direction before replanning (the published
        comparison's global counter is 100 steps; the paper gives no value).
    variant : {"paper", "published"}
        Algorithm 3 (with the readings of the module docstring), or the published comparison's
        behaviour (see the module docstring).
    connectivity_test : {"broadcasts", "positions"}
        How a UAV decides line 4 of Algorithm 3 in the ``"paper"`` variant (see the module
        docstring): ``"broadcasts"`` (default), the RUAV graph is a CCN only when the UAV heard
        every member of its IISR at this step (and their current positions are connected);
        ``"positions"``, Algorithm 3 read literally, the
        graph of its individual positions (stale ones included). Ignored by ``"published"``
        (the oracle stop) and equivalent under global information.
    arrival_tolerance : float
        A UAV within this distance of its target has arrived (0.55 m).
    reuse_plans : bool
        A view planned before (bit for bit) keeps its plan (module docstring).
    **planner_options
        Keyword options of the default planner (e.g. ``preset``, ``width``, ``episodes``).
    """

    name = "crmgcm"
    label = "CR-MGCM"
    colour = "#d62728"
    display_order = 30
    information_used = (
        "its own database: the UAVs in its IISR at its individual positions of them (the true "
        "positions of the remaining UAVs when run with global information)"
    )
    #: CR-MGCM_glob ignores the databases and uses D_G,t.
    uses_global_information = False

    def __init__(
        self,
        *,
        planner: Planner | None = None,
        planner_name: str = "crmgc",
        inertia: int = 100,
        variant: str = "paper",
        connectivity_test: str = "broadcasts",
        arrival_tolerance: float = 0.55,
        reuse_plans: bool = True,
        **planner_options: Any,
    ) -> None:
        if variant not in ("paper", "published"):
            raise InvalidParameterError(parameter_message("variant", type(self).__name__, "'paper' or 'published'", variant))
        if connectivity_test not in ("broadcasts", "positions"):
            raise InvalidParameterError(
                parameter_message("connectivity_test", type(self).__name__, "'broadcasts' or 'positions'", connectivity_test)
            )
        if planner is not None and not isinstance(planner, Planner):
            raise InvalidParameterError(
                parameter_message("planner", type(self).__name__, "a Planner", type(planner).__name__)
            )
        if planner is not None and planner_options:
            raise InvalidParameterError(
                f"The planner options {sorted(planner_options)} of {type(self).__name__} apply to the default "
                f"planner only. Got them together with planner={planner.name!r} instead."
            )
        self.planner = planner
        self.planner_name = planner_name
        self.planner_options = dict(planner_options)
        self.inertia = check_int(inertia, "inertia", type(self).__name__, minimum=1)
        self.variant = variant
        self.connectivity_test = connectivity_test
        self.arrival_tolerance = check_positive(arrival_tolerance, "arrival_tolerance", type(self).__name__, allow_zero=True)
        if not isinstance(reuse_plans, (bool, np.bool_)):
            raise InvalidParameterError(parameter_message("reuse_plans", type(self).__name__, "a bool", reuse_plans))
        self.reuse_plans = bool(reuse_plans)
        self._seed: int | None = 0
        self._link_model: LinkModel | None = None
        self._reset_state(0)

    # ------------------------------------------------------------------ bookkeeping
    def _reset_state(self, n: int) -> None:
        self.targets = np.full((n, 3), np.nan)
        self.counters = np.zeros(n, dtype=int)
        self._global_counter = 0
        self._misrouted: dict[int, np.ndarray] = {}
        self.planner_runs = 0
        self.plans_reused = 0
        # Plans by view (IISR indices and positions over them, as bytes), for reuse_plans.
        self._plans: dict[bytes, np.ndarray] = {}
        self.replan_steps: list[int] = []
        self.distinct_views_per_replan: list[int] = []
        self.planning_uavs_per_replan: list[int] = []
        self.plans_connected = 0
        self.planner_wall_time_s = 0.0
        self.misrouted_velocities = 0
        self.views_connected_but_unheard = 0
        self.uav_steps_stopped_while_split = 0

    def describe(self) -> dict[str, Any]:
        planner = self.planner.describe() if self.planner is not None else {"name": self.planner_name, **self.planner_options}
        return {
            "name": self.name,
            "kind": self.kind,
            "variant": self.variant,
            "connectivity_test": self.connectivity_test,
            "inertia": self.inertia,
            "reuse_plans": self.reuse_plans,
            "planner": planner,
        }

    def reset(self, initial_positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> None:
        if self.planner is None:
            from usnet_opt.methods.registry import get_method

            planner = get_method(self.planner_name, **self.planner_options)
            if not isinstance(planner, Planner):
                raise InvalidParameterError(
                    parameter_message("planner_name", type(self).__name__, "the name of a planner", self.planner_name)
                )
            self.planner = planner
        self._seed = seed
        self._link_model = link_model
        self._reset_state(np.asarray(initial_positions).shape[0])

    def run_info(self) -> dict[str, Any]:
        """Counts of the run: planner runs, replans and distinct views per replan, ...

        ``views_connected_but_unheard`` counts the (step, distinct view) pairs of the paper
        variant whose individual positions looked connected while its holders had not heard
        every member of their IISR (where the two connectivity tests differ: ``"positions"``
        stops there, ``"broadcasts"`` keeps flying); ``uav_steps_stopped_while_split`` counts
        the (step, UAV) pairs at which a remaining UAV was told to stop by the connectivity
        test although the true swarm was split (a diagnostic from the simulator's truth, never
        used for a decision).
        """
        return {
            "variant": self.variant,
            "connectivity_test": self.connectivity_test,
            "inertia": self.inertia,
            "planner": self.planner.name if self.planner is not None else self.planner_name,
            "planner_runs": int(self.planner_runs),
            "plans_reused": int(self.plans_reused),
            "replans": len(self.replan_steps),
            "replan_steps": list(self.replan_steps),
            "distinct_views_per_replan": list(self.distinct_views_per_replan),
            "planning_uavs_per_replan": list(self.planning_uavs_per_replan),
            "plans_connected": int(self.plans_connected),
            "planner_wall_time_s": float(self.planner_wall_time_s),
            "misrouted_velocities": int(self.misrouted_velocities),
            "views_connected_but_unheard": int(self.views_connected_but_unheard),
            "uav_steps_stopped_while_split": int(self.uav_steps_stopped_while_split),
        }

    # ------------------------------------------------------------------ views
    def _monitoring(self, observation: Observation) -> bool:
        """Whether the UAVs decide from their own databases (not D_G,t)."""
        return (
            not self.uses_global_information
            and observation.information == "monitoring"
            and observation.databases is not None
        )

    def _views(self, observation: Observation) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Distinct views among the remaining UAVs: (members, view indices, view positions)."""
        alive = observation.alive
        databases = observation.databases
        if not self._monitoring(observation):
            remaining = np.flatnonzero(alive)
            return [(remaining, remaining, observation.positions[remaining])]
        views = []
        for members in databases.distinct_views(alive):
            indices, positions = databases.view_of(int(members[0]))
            views.append((members, indices, positions))
        return views

    def _heard_whole_iisr(self, observation: Observation) -> np.ndarray | None:
        """Per UAV, whether it heard every member of its IISR at this step (None with global
        information, where the view is the truth and the positions decide)."""
        if not self._monitoring(observation):
            return None
        hears = getattr(observation.databases, "hears_whole_iisr", None)
        if hears is None:
            raise InvalidParameterError(
                f"{type(self).__name__} needs databases that record who heard whom "
                f"(usnet_opt.sim.monitoring.MonitoringState). Got {type(observation.databases).__name__} instead."
            )
        return np.asarray(hears(), dtype=bool)

    def _step_seed(self, step: int) -> int | None:
        # One seed per step: identical views at one step get identical plans.
        if self._seed is None:
            return None
        return int(np.random.SeedSequence([int(self._seed), int(step)]).generate_state(1)[0])

    def _plan(self, indices: np.ndarray, view_positions: np.ndarray, link_model: LinkModel, step: int) -> np.ndarray:
        """The planner's targets for one view (of the UAVs ``indices``), or its earlier plan."""
        key = indices.tobytes() + view_positions.tobytes() if self.reuse_plans else None
        if key is not None and key in self._plans:
            self.plans_reused += 1
            return self._plans[key]
        start = time.perf_counter()
        plan = self.planner.plan(view_positions, link_model=link_model, seed=self._step_seed(step))
        self.planner_wall_time_s += time.perf_counter() - start
        self.planner_runs += 1
        self.plans_connected += int(plan.connected)
        if key is not None:
            self._plans[key] = plan.targets
        return plan.targets

    def _fly(self, members: np.ndarray, positions: np.ndarray, speed: float) -> np.ndarray:
        """Velocities of ``members`` towards their targets at v_0, landing within one step."""
        offset = self.targets[members] - positions[members]
        offset = np.where(np.isfinite(offset), offset, 0.0)
        distance = np.linalg.norm(offset, axis=1, keepdims=True)
        step = np.where(distance > speed, unit_directions(offset) * speed, offset)
        return np.where(distance > self.arrival_tolerance, step, 0.0)

    # ------------------------------------------------------------------ control
    def velocities(self, observation: Observation) -> np.ndarray:
        if self.targets.shape[0] != observation.positions.shape[0]:
            self.reset(observation.positions, link_model=observation.link_model, seed=self._seed)
        if self.variant == "published":
            return self._published(observation)
        return self._paper(observation)

    def _paper(self, observation: Observation) -> np.ndarray:
        """Algorithm 3 for every remaining UAV, one decision per distinct view."""
        positions, link_model = observation.positions, observation.link_model
        velocity = np.zeros_like(positions)
        heard = self._heard_whole_iisr(observation)
        views_planned = 0
        uavs_planned = 0
        for members, indices, view_positions in self._views(observation):
            looks_connected = is_connected(view_positions, link_model)
            if heard is not None and looks_connected and not heard[members].all():
                self.views_connected_but_unheard += 1
            stopping = np.full(members.size, looks_connected)
            if heard is not None and self.connectivity_test == "broadcasts":
                # Heard positions are current ones; without ghost relays the heard UAVs form the
                # UAV's cluster (connected by definition), with them they may span clusters.
                stopping &= heard[members]
            # Line 15: the UAVs that take the RUAV graph for a CCN stop.
            self.counters[members[stopping]] = 0
            if not observation.connected:
                self.uav_steps_stopped_while_split += int(np.count_nonzero(stopping))
            active = members[~stopping]
            if active.size == 0:
                continue
            planners = active[self.counters[active] == 0]
            # A view that looks connected gives CR-MGC nothing to heal (its plan would be the
            # view itself); those UAVs keep their targets instead of stopping through the plan.
            if planners.size and not looks_connected:
                targets = self._plan(indices, view_positions, link_model, observation.step)
                rows = np.searchsorted(indices, planners)
                self.targets[planners] = targets[rows]
                views_planned += 1
                uavs_planned += planners.size
            velocity[active] = self._fly(active, positions, observation.speed)
            counters = self.counters[active] + 1
            self.counters[active] = np.where(counters >= self.inertia, 0, counters)
        if views_planned:
            self._record_replan(observation.step, views_planned, uavs_planned)
        return velocity

    def _record_replan(self, step: int, views: int, uavs: int) -> None:
        self.replan_steps.append(int(step))
        self.distinct_views_per_replan.append(int(views))
        self.planning_uavs_per_replan.append(int(uavs))

    def _published(self, observation: Observation) -> np.ndarray:
        positions, alive, link_model = observation.positions, observation.alive, observation.link_model
        velocity = np.zeros_like(positions)
        monitoring = self._monitoring(observation)
        destroyed = np.asarray(observation.destroyed_now).size > 0
        self._global_counter += 1
        if destroyed:
            self._global_counter = 0
        first = not np.isfinite(self.targets[alive]).all()
        replan = destroyed or first or (monitoring and self._global_counter > self.inertia)
        if observation.connected:  # the oracle stop on true positions
            return velocity
        remaining = np.flatnonzero(alive)
        if replan:
            self._global_counter = 0
            self._misrouted = {}
            if monitoring:
                count, labels = cluster_labels(positions[remaining], link_model)
                groups = [remaining[labels == c] for c in range(count)]
                sources = [observation.databases.view_of(int(members[0])) for members in groups]
            else:
                groups = [remaining]
                sources = [(remaining, positions[remaining])]
            plans: dict[bytes, np.ndarray] = {}
            for members, (indices, view_positions) in zip(groups, sources):
                # Clusters whose first members hold the same database share one computation
                # (same view, same seed: for a stateless planner the plan the comparison code
                # computed once per cluster).
                key = indices.tobytes() + view_positions.tobytes()
                if key not in plans:
                    plans[key] = self._plan(indices, view_positions, link_model, observation.step)
                targets = plans[key]
                rows = np.searchsorted(indices, members)
                self.targets[members] = targets[rows]
                # The comparison's bug: the first velocities after a replan are taken from the
                # view's list by each UAV's position in the remaining list, not by its id.
                directions = unit_directions(targets - view_positions) * observation.speed
                ranks = np.searchsorted(remaining, members)
                wrong = np.zeros((members.size, 3))
                inside = ranks < indices.size
                wrong[inside] = directions[ranks[inside]]
                self.misrouted_velocities += int(np.count_nonzero(indices[np.minimum(ranks, indices.size - 1)] != members))
                self._misrouted.update({int(u): w for u, w in zip(members, wrong)})
            self._record_replan(observation.step, len(plans), remaining.size)
            velocity[remaining] = np.stack([self._misrouted[int(u)] for u in remaining])
            return velocity
        velocity[remaining] = self._fly(remaining, positions, observation.speed)
        return velocity


class CRMGCMGlobal(CRMGCM):
    """CR-MGCM_glob: Algorithm 3 with the global information D_G,t at every step (Sec. IV-C).

    Same options as :class:`CRMGCM`; the monitoring databases are never read.
    """

    name = "crmgcm-glob"
    label = "CR-MGCM_glob"
    colour = "#9467bd"
    display_order = 20
    information_used = "the true positions of the remaining UAVs (global information D_G,t) at every step"
    uses_global_information = True
