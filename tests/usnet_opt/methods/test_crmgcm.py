"""Tests of CR-MGCM and CR-MGCM_glob (Algorithm 3) with a fast GCO planner, and once with CR-MGC."""

from __future__ import annotations

import numpy as np
import pytest

from usnet_opt.errors import InvalidParameterError
from usnet_opt.graph import is_connected, number_of_clusters
from usnet_opt.methods.base import Planner
from usnet_opt.methods.crmgcm import CRMGCM, CRMGCMGlobal
from usnet_opt.methods.gco import GCOPlanner
from usnet_opt.methods.registry import get_method
from usnet_opt.sim.simulator import simulate
from usnet_opt.sim.ued import DestructionEvent, Scenario
from usnet_opt.swarm import generate_connected_swarm


class CountingGCO(Planner):
    """GCO planner that records every call (positions and seed)."""

    name = "counting-gco"

    def __init__(self):
        self.inner = GCOPlanner()
        self.calls = []

    def _targets(self, positions, *, link_model, seed):
        self.calls.append((positions.copy(), seed))
        return self.inner._targets(positions, link_model=link_model, seed=seed)


def line(xs) -> np.ndarray:
    return np.array([[float(x), 0.0, 0.0] for x in xs])


@pytest.fixture(scope="module")
def small_case():
    swarm = generate_connected_swarm(30, box=(500.0, 500.0, 50.0), seed=0)
    scenario = Scenario("two-events", (DestructionEvent(step=5, count=8), DestructionEvent(step=60, count=4)), horizon=150)
    return swarm, scenario


def test_two_clusters_on_a_line_one_plan_then_stop():
    # Two clusters with global information: the whole swarm shares one view, one plan (GCO
    # targets, connected by construction), then the UAVs stop as soon as they are connected.
    swarm = line([0, 100, 400, 500])
    planner = CountingGCO()
    controller = CRMGCMGlobal(planner=planner, inertia=1000)
    result = simulate(swarm, controller, horizon=400, record_trajectory=True)
    assert result.healed and len(planner.calls) == 1
    info = result.method_info
    assert info["planner_runs"] == 1 and info["distinct_views_per_replan"] == [1]
    assert info["planning_uavs_per_replan"] == [4]
    # Symmetric targets: the two inner UAVs move towards each other at 1 m/step.
    step = result.trajectory[1] - result.trajectory[0]
    assert step[1, 0] > 0 > step[2, 0]
    np.testing.assert_allclose(np.linalg.norm(step[[1, 2]], axis=1), 1.0)
    np.testing.assert_allclose(result.trajectory[-1], result.trajectory[result.steps_to_connect])


def test_monitoring_reconnects_and_plans_once_per_distinct_view(small_case):
    swarm, scenario = small_case
    planner = CountingGCO()
    result = simulate(swarm, CRMGCM(planner=planner, inertia=20), scenario=scenario, seed=0, information="monitoring")
    info = result.method_info
    assert 0.0 <= result.J_c <= 1.0
    # Disconnected after the first event, connected again later (and at the end).
    assert result.clusters_per_step[5] > 1
    assert np.any(result.clusters_per_step[6:60] == 1) or np.any(result.clusters_per_step[61:] == 1)
    assert result.clusters_per_step[-1] == 1
    # One planner call per distinct view at each replan, far fewer than the UAVs that replanned.
    assert len(planner.calls) == info["planner_runs"] == sum(info["distinct_views_per_replan"])
    assert info["planner_runs"] < sum(info["planning_uavs_per_replan"])
    # At the first replan (right after the split) the distinct views are the true clusters.
    first = info["replan_steps"][0]
    remaining = 30 - 8
    assert info["planning_uavs_per_replan"][0] == remaining
    assert info["distinct_views_per_replan"][0] == result.clusters_per_step[first]
    # Identical views at one step get the same seed (hence the same plan).
    seeds_at_first = {seed for _, seed in planner.calls[: info["distinct_views_per_replan"][0]]}
    assert len(seeds_at_first) == 1


def test_shared_computation_gives_the_plan_each_uav_would_compute(small_case):
    # Per-UAV reference: plan on each planning UAV's own view at the first replan, compare its
    # target with the shared plan's.
    swarm, scenario = small_case
    from usnet_opt.sim.monitoring import MonitoringState

    alive = np.ones(30, dtype=bool)
    rng = np.random.default_rng(0)
    state = MonitoringState(swarm)
    state.update(swarm, alive, np.zeros(0, dtype=int))
    dead = scenario.events[0].choose(swarm, alive, rng)
    alive[dead] = False
    state.update(swarm, alive, dead)
    controller = CRMGCM(planner=GCOPlanner(), inertia=20)
    controller.reset(swarm, link_model=__import__("usnet_opt.links").links.DEFAULT_LINK_MODEL, seed=0)
    from usnet_opt.methods.base import Observation

    observation = Observation(
        step=5, positions=swarm, alive=alive, destroyed_now=dead, connected=False,
        link_model=__import__("usnet_opt.links").links.DEFAULT_LINK_MODEL, speed=1.0,
        rng=rng, information="monitoring", databases=state,
    )
    controller.velocities(observation)
    for i in np.flatnonzero(alive):
        indices, view = state.view_of(int(i))
        own = GCOPlanner().plan(view).targets[np.searchsorted(indices, i)]
        np.testing.assert_allclose(controller.targets[i], own)


def test_glob_ignores_databases(small_case):
    swarm, scenario = small_case
    runs = [
        simulate(swarm, CRMGCMGlobal(planner=GCOPlanner(), inertia=20), scenario=scenario, seed=0, information=info)
        for info in ("global", "monitoring")
    ]
    np.testing.assert_array_equal(runs[0].clusters_per_step, runs[1].clusters_per_step)
    assert runs[0].method_info["planner_runs"] == runs[1].method_info["planner_runs"]


def test_inertia_replans_every_kappa_steps_while_disconnected():
    # Two far clusters and a small kappa: with global information the replans come every kappa
    # steps until the swarm connects.
    swarm = line([0, 100, 600, 700])
    controller = CRMGCMGlobal(planner=GCOPlanner(), inertia=7)
    result = simulate(swarm, controller, horizon=300)
    steps = result.method_info["replan_steps"]
    assert steps[0] == 1 and len(steps) > 2
    assert np.all(np.diff(steps) == 7)
    # No replan once connected (the move of the last replanning step may connect the swarm).
    assert all(step <= result.steps_to_connect for step in steps)


def test_published_variant_oracle_stop_replans_and_misrouting(small_case):
    swarm, scenario = small_case
    glob = simulate(swarm, CRMGCMGlobal(planner=GCOPlanner(), variant="published"), scenario=scenario, seed=0)
    # With global information: one plan per destruction event that leaves the swarm split.
    info = glob.method_info
    assert set(info["replan_steps"]) <= {5, 60} and info["misrouted_velocities"] == 0
    assert info["distinct_views_per_replan"] == [1] * len(info["replan_steps"])
    monitored = simulate(
        swarm, CRMGCM(planner=GCOPlanner(), variant="published"), scenario=scenario, seed=0,
        information="monitoring", monitoring_options={"ghost_relays": True}, record_trajectory=True,
    )
    minfo = monitored.method_info
    assert minfo["planner_runs"] == sum(minfo["distinct_views_per_replan"])
    # Replans only at destructions or when the global counter passes 100 steps.
    assert all(step in (5, 60) or step > 100 for step in minfo["replan_steps"])
    # The oracle stop: after a connected step nobody moves unless an event happens.
    trajectory = monitored.trajectory
    for t in range(1, 151):
        if monitored.clusters_per_step[t - 1] == 1 and t not in (5, 60):
            np.testing.assert_array_equal(trajectory[t], trajectory[t - 1])


def test_published_copy_by_position_bug_when_view_differs_from_remaining_list():
    # 0 - [1] - [2] - 3 - 4 - 5 on a line: 0 notices 1, 3 notices 2, nobody notices the other.
    # Cluster {3, 4, 5} sees [0, 1, 3, 4, 5] (1 is a phantom) while the remaining list is
    # [0, 3, 4, 5]: copying the first velocities by position gives UAV 3 the phantom's row,
    # UAV 4 UAV 3's row and UAV 5 UAV 4's row.
    from usnet_opt.links import DEFAULT_LINK_MODEL
    from usnet_opt.methods.base import Observation, unit_directions
    from usnet_opt.sim.monitoring import MonitoringState

    swarm = line([0, 100, 200, 300, 400, 500])
    state = MonitoringState(swarm)
    alive = np.array([True, False, False, True, True, True])
    state.update(swarm, alive, np.array([1, 2]))
    indices, view = state.view_of(3)
    assert indices.tolist() == [0, 1, 3, 4, 5]
    observation = Observation(
        step=1, positions=swarm, alive=alive, destroyed_now=np.array([1, 2]), connected=False,
        link_model=DEFAULT_LINK_MODEL, speed=1.0, rng=np.random.default_rng(0),
        information="monitoring", databases=state,
    )
    published = CRMGCM(planner=GCOPlanner(), variant="published")
    published.reset(swarm, link_model=DEFAULT_LINK_MODEL, seed=0)
    velocity = published.velocities(observation)
    assert published.run_info()["misrouted_velocities"] == 3
    directions = unit_directions(GCOPlanner().plan(view).targets - view)
    np.testing.assert_allclose(velocity[[3, 4, 5]], directions[[1, 2, 3]])
    # The paper's variant routes by id: UAV 3 flies along its own row.
    paper = CRMGCM(planner=GCOPlanner())
    paper.reset(swarm, link_model=DEFAULT_LINK_MODEL, seed=0)
    velocity = paper.velocities(observation)
    np.testing.assert_allclose(velocity[[3, 4, 5]], directions[[2, 3, 4]])


def test_crmgc_planner_small_network():
    # An untrained tiny network: only the plumbing is checked (one run per replan, every 30 steps).
    swarm = line([300, 400, 650, 750]) + np.array([0.0, 500.0, 50.0])
    result = simulate(swarm, get_method("crmgcm", width=8, layers=2, episodes=3, inertia=30), horizon=61, information="monitoring")
    info = result.method_info
    assert info["planner"] == "crmgc"
    assert info["replan_steps"] == [1, 31, 61] and info["distinct_views_per_replan"][0] == 1
    assert info["planner_runs"] == sum(info["distinct_views_per_replan"])
    assert 0.0 <= result.J_c <= 1.0


def _pinned_gco() -> GCOPlanner:
    # The GCO settings are pinned so that preset changes elsewhere cannot move these cases.
    return GCOPlanner(eta=0.3, epsilon=1.0, max_iterations=10000, eta_reading="swapped")


def test_uav_that_did_not_hear_its_whole_iisr_does_not_stop():
    # 0 - 1 - 2 - 3 - 4 at 100 m, then 3 and 4 fly 50 m away: clusters {0, 1, 2} and {3, 4}.
    # {0, 1, 2} still hold 3 and 4 at x = 300, 400: their view looks connected, but they did
    # not hear 3 and 4 at this step, so the RUAV graph is not a CCN and they must keep flying.
    from usnet_opt.links import DEFAULT_LINK_MODEL
    from usnet_opt.methods.base import Observation
    from usnet_opt.sim.monitoring import MonitoringState

    start = line([0, 100, 200, 300, 400])
    moved = line([0, 100, 200, 350, 450])
    state = MonitoringState(start)
    alive = np.ones(5, dtype=bool)
    state.update(moved, alive, np.zeros(0, dtype=int))
    assert is_connected(state.view_of(0)[1], DEFAULT_LINK_MODEL)
    observation = Observation(
        step=2, positions=moved, alive=alive, destroyed_now=np.zeros(0, dtype=int), connected=False,
        link_model=DEFAULT_LINK_MODEL, speed=1.0, rng=np.random.default_rng(0),
        information="monitoring", databases=state,
    )

    def mid_flight(test, counter):
        planner = CountingGCO()
        controller = CRMGCM(planner=planner, connectivity_test=test)
        controller.reset(start, link_model=DEFAULT_LINK_MODEL, seed=0)
        controller.targets[[0, 1, 2]] = moved[[0, 1, 2]] + np.array([10.0, 0.0, 0.0])
        controller.counters[[0, 1, 2]] = counter
        return controller, planner, controller.velocities(observation)

    controller, planner, velocity = mid_flight("broadcasts", 5)
    np.testing.assert_allclose(velocity[[0, 1, 2]], [[1.0, 0.0, 0.0]] * 3)
    assert controller.counters[[0, 1, 2]].tolist() == [6, 6, 6]
    # {3, 4} see a disconnected view and plan (one run); the connected-looking view is not rerun.
    assert len(planner.calls) == 1 and np.all(np.linalg.norm(velocity[[3, 4]], axis=1) > 0)
    assert controller.run_info()["views_connected_but_unheard"] == 1
    assert controller.run_info()["uav_steps_stopped_while_split"] == 0
    # Due for a rerun (C_I = 0) on a view that looks connected: CR-MGC would return the view
    # itself, so the UAVs keep their targets rather than stop through the plan.
    controller, planner, velocity = mid_flight("broadcasts", 0)
    np.testing.assert_allclose(velocity[[0, 1, 2]], [[1.0, 0.0, 0.0]] * 3)
    assert len(planner.calls) == 1
    # Algorithm 3 read literally: the stale view looks connected, so 0, 1 and 2 stop.
    controller, _, velocity = mid_flight("positions", 5)
    np.testing.assert_array_equal(velocity[[0, 1, 2]], 0.0)
    assert controller.counters[[0, 1, 2]].tolist() == [0, 0, 0]
    assert controller.run_info()["uav_steps_stopped_while_split"] == 3
    # Once every IISR member is heard again the UAVs know the swarm is a CCN and stop.
    state.update(start, alive, np.zeros(0, dtype=int))
    reconnected = Observation(
        step=3, positions=start, alive=alive, destroyed_now=np.zeros(0, dtype=int), connected=True,
        link_model=DEFAULT_LINK_MODEL, speed=1.0, rng=np.random.default_rng(0),
        information="monitoring", databases=state,
    )
    controller, _, _ = mid_flight("broadcasts", 5)
    np.testing.assert_array_equal(controller.velocities(reconnected), 0.0)
    assert controller.counters.tolist() == [0] * 5


def test_ghost_relays_hearing_everybody_does_not_stop_a_split_swarm():
    # 0 - 1 - 2 - [3] - 4 - 5: with ghost relays the dead UAV 3 relays, so every UAV hears the
    # whole IISR, yet the two clusters are 200 m apart: the (current) positions must still
    # decide, and the UAVs plan instead of stopping.
    from usnet_opt.links import DEFAULT_LINK_MODEL
    from usnet_opt.methods.base import Observation
    from usnet_opt.sim.monitoring import MonitoringState

    swarm = line([0, 100, 200, 300, 400, 500])
    state = MonitoringState(swarm, ghost_relays=True)
    alive = np.array([True, True, True, False, True, True])
    state.update(swarm, alive, np.array([3]))
    assert state.hears_whole_iisr()[alive].all()
    observation = Observation(
        step=1, positions=swarm, alive=alive, destroyed_now=np.array([3]), connected=False,
        link_model=DEFAULT_LINK_MODEL, speed=1.0, rng=np.random.default_rng(0),
        information="monitoring", databases=state,
    )
    controller = CRMGCM(planner=_pinned_gco())
    controller.reset(swarm, link_model=DEFAULT_LINK_MODEL, seed=0)
    velocity = controller.velocities(observation)
    assert np.all(np.linalg.norm(velocity[alive], axis=1) > 0)
    assert controller.run_info()["uav_steps_stopped_while_split"] == 0


@pytest.mark.parametrize(("swarm_seed", "count", "seed"), [(5, 9, 2), (4, 12, 0)])
def test_monitoring_reconnects_after_a_split(swarm_seed, count, seed):
    # A 30-UAV swarm split at step 5. Under the paper's text (no ghost relays) the small
    # clusters miss most destructions and keep the others at stale positions; read literally,
    # Algorithm 3 stops them as soon as those stale views look connected and the swarm never
    # reconnects. With the broadcasts test no UAV stops while the swarm is split, and it
    # reconnects.
    swarm = generate_connected_swarm(30, box=(500.0, 500.0, 50.0), seed=swarm_seed)
    scenario = Scenario("split", (DestructionEvent(step=5, count=count),), horizon=150)
    result = simulate(swarm, CRMGCM(planner=_pinned_gco(), inertia=50), scenario=scenario, seed=seed, information="monitoring")
    clusters = result.clusters_per_step
    assert clusters[5] > 1
    assert np.any(clusters[6:] == 1) and clusters[-1] == 1
    assert result.method_info["uav_steps_stopped_while_split"] == 0
    literal = simulate(
        swarm, CRMGCM(planner=_pinned_gco(), inertia=50, connectivity_test="positions"),
        scenario=scenario, seed=seed, information="monitoring",
    )
    assert not np.any(literal.clusters_per_step[5:] == 1)
    assert literal.method_info["uav_steps_stopped_while_split"] > 0
    assert literal.method_info["views_connected_but_unheard"] > 0


def test_monitoring_reconnects_after_a_split_with_crmgc():
    options = dict(preset="reference-code", width=16, episodes=10, inertia=50)
    swarm = generate_connected_swarm(30, box=(500.0, 500.0, 50.0), seed=5)
    scenario = Scenario("split", (DestructionEvent(step=5, count=9),), horizon=150)
    result = simulate(swarm, CRMGCM(**options), scenario=scenario, seed=2, information="monitoring")
    assert result.clusters_per_step[5] > 1 and result.clusters_per_step[-1] == 1
    assert result.method_info["uav_steps_stopped_while_split"] == 0


def test_registry_names_and_bad_options():
    assert get_method("crmgcm", planner=GCOPlanner()).name == "crmgcm"
    assert get_method("crmgcm-glob", planner=GCOPlanner()).name == "crmgcm-glob"
    with pytest.raises(InvalidParameterError, match="variant"):
        CRMGCM(planner=GCOPlanner(), variant="fixed")
    with pytest.raises(InvalidParameterError, match="inertia"):
        CRMGCM(planner=GCOPlanner(), inertia=0)
    with pytest.raises(InvalidParameterError, match="connectivity_test"):
        CRMGCM(planner=GCOPlanner(), connectivity_test="stale")
    assert CRMGCM(planner=GCOPlanner()).describe()["connectivity_test"] == "broadcasts"
    with pytest.raises(InvalidParameterError, match="planner"):
        CRMGCM(planner="gco")
    with pytest.raises(InvalidParameterError, match="default planner"):
        CRMGCM(planner=GCOPlanner(), width=8)
    assert "database" in CRMGCM.information_used and "global" in CRMGCMGlobal.information_used


def _hub_and_arms(arms: int) -> np.ndarray:
    """A hub (UAV 0) with ``arms`` (<= 5) two-UAV arms at 110 and 210 m: the arms are linked only
    through it (neighbouring inner UAVs are 2 x 110 sin(36 deg) = 129 m > 120 m apart)."""
    angles = 2 * np.pi * np.arange(arms) / arms
    points = [[0.0, 0.0, 0.0]]
    for angle in angles:
        direction = np.array([np.cos(angle), np.sin(angle), 0.0])
        points += [110.0 * direction, 210.0 * direction]
    return np.array(points) + np.array([500.0, 500.0, 50.0])


class StayingPlanner(Planner):
    """Counts its calls and plans that nobody moves: an unchanged view stays unchanged."""

    name = "staying"

    def __init__(self):
        self.calls = []

    def _targets(self, positions, *, link_model, seed):
        self.calls.append((positions.copy(), seed))
        return positions.copy(), {}


@pytest.mark.parametrize("arms", [3, 5])
def test_a_replan_with_k_identical_views_plans_once(arms):
    # Destroying the hub splits the swarm into `arms` clusters; every cluster noticed the hub
    # (each has a UAV linked to it) and the swarm had not moved: k clusters, one identical view.
    swarm = _hub_and_arms(arms)
    scenario = Scenario("hub", (DestructionEvent(step=1, indices=(0,)),), horizon=3)
    planner = CountingGCO()
    result = simulate(swarm, CRMGCM(planner=planner, inertia=50), scenario=scenario, seed=0, information="monitoring")
    info = result.method_info
    assert result.clusters_per_step[1] == arms
    assert len(planner.calls) == info["planner_runs"] == 1
    assert info["replan_steps"] == [1] and info["distinct_views_per_replan"] == [1]
    assert info["planning_uavs_per_replan"] == [2 * arms] and info["plans_reused"] == 0
    # The one plan is the one each cluster would compute on its own view.
    own = GCOPlanner().plan(swarm[1:]).targets
    controller = CRMGCM(planner=GCOPlanner(), inertia=50)
    simulate(swarm, controller, scenario=scenario, seed=0, information="monitoring")
    np.testing.assert_allclose(controller.targets[1:], own)


def test_an_unchanged_view_keeps_its_plan_across_replans():
    # Two clusters that never move (the planner says stay): their views never change, so after
    # the first plan every kappa-step replan reuses it; with reuse off the planner reruns.
    swarm = line([0, 100, 400, 500])
    reused = StayingPlanner()
    result = simulate(swarm, CRMGCMGlobal(planner=reused, inertia=10), horizon=45)
    info = result.method_info
    assert info["replan_steps"] == [1, 11, 21, 31, 41]
    assert len(reused.calls) == info["planner_runs"] == 1 and info["plans_reused"] == 4
    rerun = StayingPlanner()
    again = simulate(swarm, CRMGCMGlobal(planner=rerun, inertia=10, reuse_plans=False), horizon=45)
    assert len(rerun.calls) == again.method_info["planner_runs"] == 5 and again.method_info["plans_reused"] == 0
    # The seeds differ by step, the inputs do not: a seed-free planner gives the same flight.
    assert len({seed for _, seed in rerun.calls}) == 5
    np.testing.assert_array_equal(result.clusters_per_step, again.clusters_per_step)
    with pytest.raises(InvalidParameterError, match="reuse_plans"):
        CRMGCM(reuse_plans="yes")
