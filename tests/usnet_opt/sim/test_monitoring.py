"""Tests of the monitoring mechanism (Sec. IV-A, eqs. id_1, id_3, id_4) and the remarks of Sec. IV-C."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csgraph

from usnet_opt.errors import InvalidParameterError, InvalidPositionsError
from usnet_opt.methods.base import Controller
from usnet_opt.methods.cen import CEN
from usnet_opt.sim.monitoring import (
    MonitoringState,
    check_remarks,
    matches_global_information,
    remaining_in_every_iisr,
)
from usnet_opt.sim.simulator import simulate
from usnet_opt.sim.ued import DestructionEvent, Scenario
from usnet_opt.swarm import generate_connected_swarm


def line(xs) -> np.ndarray:
    return np.array([[float(x), 0.0, 0.0] for x in xs])


def mask(n, dead) -> np.ndarray:
    alive = np.ones(n, dtype=bool)
    alive[list(dead)] = False
    return alive


# ---------------------------------------------------------------- hand-made sequences
def test_stale_position_and_undetected_destruction_are_corrected_after_reconnection():
    # 0 - 1 - 2 - 3 - 4 - 5 on a line, 100 m apart: one cluster.
    positions = line([0, 100, 200, 300, 400, 500])
    state = MonitoringState(positions)
    # t = 1: UAV 3 is destroyed -> clusters {0, 1, 2} and {4, 5}; its neighbours 2 and 4 notice
    # and share the news within their clusters (eq. id_3 then eq. id_4).
    alive = mask(6, [3])
    state.update(positions, alive, np.array([3]))
    assert not state.iisr[[0, 1, 2, 4, 5], 3].any()
    # t = 2: UAV 5 moves 10 m away from the others and UAV 0 is destroyed: only UAV 1 (its
    # neighbour) notices; cluster {4, 5} keeps 0 in its IISR and {1, 2} keeps 5's old position.
    positions = positions.copy()
    positions[5, 0] = 510.0
    alive = mask(6, [0, 3])
    state.update(positions, alive, np.array([0]))
    assert not state.iisr[1, 0] and not state.iisr[2, 0]
    assert state.iisr[4, 0] and state.iisr[5, 0]
    np.testing.assert_array_equal(state.known_positions[1, 5], [500.0, 0, 0])
    np.testing.assert_array_equal(state.known_positions[2, 5], [500.0, 0, 0])
    np.testing.assert_array_equal(state.known_positions[4, 5], [510.0, 0, 0])
    assert remaining_in_every_iisr(state, alive)
    report = check_remarks(state, positions, alive)
    assert report == {"subset": True, "connected": False, "positions_global": None, "iisr_global": None}
    # t = 3: UAV 4 flies to x = 310 and joins {1, 2}: one cluster, everything corrected.
    positions[4, 0] = 310.0
    positions[5, 0] = 410.0
    state.update(positions, alive, np.zeros(0, dtype=int))
    np.testing.assert_array_equal(state.known_positions[1, 5], [410.0, 0, 0])
    assert not state.iisr[4, 0] and not state.iisr[5, 0]
    report = check_remarks(state, positions, alive)
    assert report == {"subset": True, "connected": True, "positions_global": True, "iisr_global": True}
    match = matches_global_information(state, positions, alive)
    assert match["uavs"].tolist() == [1, 2, 4, 5] and match["positions"].all() and match["iisr"].all()


def test_destroyed_uav_without_surviving_neighbour_is_never_noticed():
    # 3 is linked only to 2; destroying 2 and 3 together leaves nobody to notice 3 (eq. id_3),
    # so the IISR part of the "global at a connected step" remark fails; the positions hold.
    positions = line([0, 100, 200, 300])
    state = MonitoringState(positions)
    alive = mask(4, [2, 3])
    state.update(positions, alive, np.array([2, 3]))
    assert not state.iisr[0, 2] and not state.iisr[1, 2]
    assert state.iisr[0, 3] and state.iisr[1, 3]
    report = check_remarks(state, positions, alive)
    assert report["connected"] and report["subset"]
    assert report["positions_global"] is True and report["iisr_global"] is False


def test_ghost_relays_carry_broadcasts_and_destruction_news_across_dead_uavs():
    positions = line([0, 100, 200, 300, 400, 500])
    paper, published = MonitoringState(positions), MonitoringState(positions, ghost_relays=True)
    alive = mask(6, [3])
    moved = positions.copy()
    moved[5, 0] = 505.0
    for state in (paper, published):
        state.update(positions, alive, np.array([3]))
        state.update(moved, alive, np.zeros(0, dtype=int))
    # Without ghosts cluster {0, 1, 2} keeps 5's old position; the frozen UAV 3 relays it.
    np.testing.assert_array_equal(paper.known_positions[0, 5], [500.0, 0, 0])
    np.testing.assert_array_equal(published.known_positions[0, 5], [505.0, 0, 0])
    # A destruction far from 3's neighbours: paper -- only the neighbours' cluster notices;
    # published -- every UAV connected to it over the graph of all UAVs notices.
    alive = mask(6, [3, 5])
    for state in (paper, published):
        state.update(moved, alive, np.array([5]))
    assert paper.iisr[0, 5] and not paper.iisr[4, 5]
    assert not published.iisr[0, 5] and not published.iisr[4, 5]
    # Through the ghosts both clusters hold the same database: one distinct view, not two.
    assert len(paper.distinct_views(alive)) == 2
    assert [members.tolist() for members in published.distinct_views(alive)] == [[0, 1, 2, 4]]


def test_own_position_always_known_and_destroyed_rows_frozen():
    positions = line([0, 100, 500])
    state = MonitoringState(positions)
    alive = mask(3, [1])
    state.update(positions, alive, np.array([1]))
    frozen = state.known_positions[1].copy()
    moved = positions + np.array([3.0, 4.0, 0.0])
    state.update(moved, alive, np.zeros(0, dtype=int))
    for i in (0, 2):
        np.testing.assert_array_equal(state.known_positions[i, i], moved[i])
    np.testing.assert_array_equal(state.known_positions[1], frozen)
    # 0 and 2 are in different clusters: each keeps the other's old position.
    np.testing.assert_array_equal(state.known_positions[0, 2], positions[2])


def test_view_of_and_distinct_views_follow_clusters():
    swarm = generate_connected_swarm(40, box=(500.0, 500.0, 50.0), seed=3)
    state = MonitoringState(swarm)
    # Destroy a block of UAVs: the remaining split into clusters; right after broadcasting every
    # cluster holds one view, and the views are as many as the clusters.
    dead = np.argsort(swarm[:, 0])[15:25]
    alive = mask(40, dead)
    state.update(swarm, alive, dead)
    _, labels = csgraph.connected_components(
        (np.linalg.norm(swarm[alive][:, None] - swarm[alive][None], axis=-1) <= 120.0).astype(int), directed=False
    )
    views = state.distinct_views(alive)
    assert len(views) == labels.max() + 1
    for members in views:
        indices, seen = state.view_of(int(members[0]))
        for other in members[1:]:
            other_indices, other_seen = state.view_of(int(other))
            np.testing.assert_array_equal(indices, other_indices)
            np.testing.assert_array_equal(seen, other_seen)
        assert set(np.flatnonzero(alive)) <= set(indices.tolist())


def test_heard_from_and_hears_whole_iisr_follow_the_broadcasts():
    # 0 - 1 - 2 - 3 - 4, 100 m apart, then 3 and 4 fly 50 m away: clusters {0, 1, 2} and {3, 4}.
    # {0, 1, 2} keep 3 and 4 at x = 300, 400, so their view still looks connected, but they know
    # they did not hear 3 and 4 at this step (eq. id_1 reaches the whole cluster at once).
    state = MonitoringState(line([0, 100, 200, 300, 400]))
    assert state.hears_whole_iisr().all()  # D_i,0 = D_G,0 at the CCN of t = 0
    moved = line([0, 100, 200, 350, 450])
    alive = np.ones(5, dtype=bool)
    state.update(moved, alive, np.zeros(0, dtype=int))
    assert state.heard_from(0).tolist() == [0, 1, 2] and state.heard_from(4).tolist() == [3, 4]
    indices, view = state.view_of(0)
    assert indices.tolist() == [0, 1, 2, 3, 4] and view[:, 0].tolist() == [0, 100, 200, 300, 400]
    assert not state.hears_whole_iisr().any()
    # Reconnected: everybody hears everybody again.
    state.update(line([0, 100, 200, 300, 400]), alive, np.zeros(0, dtype=int))
    assert state.hears_whole_iisr().all() and state.heard_from(2).tolist() == [0, 1, 2, 3, 4]
    # A destroyed UAV hears nothing and is heard by nobody.
    alive = mask(5, [4])
    state.update(line([0, 100, 200, 300, 400]), alive, np.array([4]))
    assert state.heard_from(4).size == 0 and state.heard_group[4] == -1
    assert state.hears_whole_iisr().tolist() == [True, True, True, True, False]
    with pytest.raises(InvalidParameterError, match="'i' parameter"):
        state.heard_from(9)


def test_unnoticed_destruction_is_never_heard_and_ghost_relays_carry_broadcasts():
    # 3 is linked only to 2; destroying both leaves 3 in the IISR of 0 and 1 (nobody noticed it):
    # the swarm is connected, but 0 and 1 cannot know it.
    positions = line([0, 100, 200, 300])
    state = MonitoringState(positions)
    state.update(positions, mask(4, [2, 3]), np.array([2, 3]))
    assert state.iisr[0, 3] and not state.hears_whole_iisr()[[0, 1]].any()
    # Through the ghost of 3 the two clusters of 0 - 1 - 2 - [3] - 4 - 5 hear each other.
    positions = line([0, 100, 200, 300, 400, 500])
    paper, published = MonitoringState(positions), MonitoringState(positions, ghost_relays=True)
    for state in (paper, published):
        state.update(positions, mask(6, [3]), np.array([3]))
    assert paper.heard_from(0).tolist() == [0, 1, 2] and not paper.hears_whole_iisr()[0]
    assert published.heard_from(0).tolist() == [0, 1, 2, 4, 5] and published.hears_whole_iisr()[0]


# ---------------------------------------------------------------- against a per-pair reference
def _reference_update(known, iisr, positions, alive, destroyed, radius=120.0):
    """Eqs. id_3, id_1, id_4 written per UAV and per pair, with a breadth-first search."""
    n = positions.shape[0]
    linked = np.linalg.norm(positions[:, None] - positions[None], axis=-1) <= radius
    for j in destroyed:
        for i in range(n):
            if alive[i] and linked[i, j]:
                iisr[i, j] = False
    cluster_of = {}
    for start in range(n):
        if not alive[start] or start in cluster_of:
            continue
        frontier, members = [start], {start}
        while frontier:
            u = frontier.pop()
            for v in range(n):
                if alive[v] and v not in members and linked[u, v] and u != v:
                    members.add(v)
                    frontier.append(v)
        for u in members:
            cluster_of[u] = frozenset(members)
    for i in range(n):
        if alive[i]:
            for j in cluster_of[i]:
                known[i, j] = positions[j]
    for members in set(cluster_of.values()):
        common = np.ones(n, dtype=bool)
        for u in members:
            common &= iisr[u]
        for u in members:
            iisr[u] = common
    return cluster_of


@pytest.mark.parametrize("seed", range(6))
def test_vectorised_update_matches_per_pair_reference(seed):
    rng = np.random.default_rng(seed)
    n = 25
    positions = generate_connected_swarm(n, box=(400.0, 400.0, 40.0), seed=seed)
    state = MonitoringState(positions)
    known = np.broadcast_to(positions, (n, n, 3)).copy()
    iisr = np.ones((n, n), dtype=bool)
    alive = np.ones(n, dtype=bool)
    for _ in range(12):
        destroyed = np.zeros(0, dtype=int)
        if rng.random() < 0.5 and alive.sum() > 3:
            destroyed = rng.choice(np.flatnonzero(alive), size=int(rng.integers(1, 4)), replace=False)
            alive[destroyed] = False
        moved = positions.copy()
        moved[alive] += rng.normal(scale=15.0, size=(int(alive.sum()), 3))
        positions = moved
        state.update(positions, alive, destroyed)
        cluster_of = _reference_update(known, iisr, positions, alive, destroyed)
        np.testing.assert_array_equal(state.iisr, iisr)
        np.testing.assert_array_equal(state.known_positions[alive], known[alive])
        assert remaining_in_every_iisr(state, alive)
        # Whom each UAV heard (eq. id_1) is its cluster; it heard its whole IISR iff the IISR
        # lies within that cluster.
        for i in np.flatnonzero(alive):
            assert set(state.heard_from(int(i)).tolist()) == set(cluster_of[int(i)])
            assert state.hears_whole_iisr()[i] == (set(np.flatnonzero(iisr[i]).tolist()) <= cluster_of[int(i)])
        assert not state.hears_whole_iisr()[~alive].any()


# ---------------------------------------------------------------- inside the simulator
class _Checking(Controller):
    """CEN that records the Sec. IV-C remarks at every step."""

    name = "checking-cen"

    def __init__(self):
        self.inner = CEN()
        self.reports = []
        self.unnoticeable = False

    def velocities(self, observation):
        positions, alive = observation.positions, observation.alive
        destroyed = np.asarray(observation.destroyed_now, dtype=int)
        if destroyed.size:
            gaps = np.linalg.norm(positions[destroyed][:, None] - positions[alive][None], axis=-1)
            self.unnoticeable |= bool(np.any((gaps <= 120.0).sum(axis=1) == 0))
        report = check_remarks(observation.databases, positions, alive)
        report["unnoticeable"] = self.unnoticeable
        self.reports.append(report)
        return self.inner.velocities(observation)


def test_remarks_hold_along_a_monitored_general_ued():
    swarm = generate_connected_swarm(30, box=(500.0, 500.0, 50.0), seed=1)
    scenario = Scenario("two-events", (DestructionEvent(step=2, count=8), DestructionEvent(step=40, count=4)), horizon=120)
    checker = _Checking()
    result = simulate(swarm, checker, scenario=scenario, seed=0, information="monitoring")
    assert len(checker.reports) == 120
    assert all(report["subset"] for report in checker.reports)
    connected = [report for report in checker.reports if report["connected"]]
    assert connected and all(report["positions_global"] for report in connected)
    assert all(report["iisr_global"] for report in connected if not report["unnoticeable"])
    assert 0.0 <= result.J_c <= 1.0


class _Recording(Controller):
    """Still UAVs; records each UAV's IISR row at every step."""

    name = "recording"

    def __init__(self):
        self.iisr = []

    def velocities(self, observation):
        self.iisr.append(observation.databases.iisr.copy())
        return np.zeros_like(observation.positions)


def test_destruction_at_step_one_is_noticed():
    # 0 - 1 - 2 - 3: destroying 1 at step 1 must reach the databases at step 1 (eq. id_3 for its
    # neighbours 0 and 2, eq. id_4 for 3), as a destruction at any later step does.
    recorder = _Recording()
    scenario = Scenario("step-one", (DestructionEvent(step=1, indices=(1,)),), horizon=3)
    simulate(line([0, 100, 200, 300]), recorder, scenario=scenario, seed=0, information="monitoring")
    assert not recorder.iisr[0][[0, 2, 3], 1].any()


# ---------------------------------------------------------------- errors
def test_bad_inputs_raise_clear_errors():
    with pytest.raises(InvalidPositionsError):
        MonitoringState(np.zeros((3, 2)))
    with pytest.raises(InvalidParameterError, match="ghost_relays"):
        MonitoringState(np.zeros((3, 3)), ghost_relays="yes")
    state = MonitoringState(line([0, 100, 200]))
    with pytest.raises(InvalidParameterError, match="shape"):
        state.update(line([0, 100]), np.ones(2, dtype=bool), np.zeros(0, dtype=int))
    with pytest.raises(InvalidParameterError, match="destroyed_now"):
        state.update(line([0, 100, 200]), np.ones(3, dtype=bool), np.array([7]))
    with pytest.raises(InvalidParameterError, match="'i' parameter"):
        state.view_of(5)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_distinct_views_equal_keying_every_uav_separately(seed):
    from usnet_opt.swarm import generate_connected_swarm

    rng = np.random.default_rng(seed)
    x = generate_connected_swarm(120, seed=seed)
    state = MonitoringState(x)
    alive = np.ones(120, dtype=bool)
    for step in range(4):
        hit = rng.choice(np.flatnonzero(alive), 15, replace=False)
        alive[hit] = False
        x = x + rng.normal(0.0, 5.0, x.shape) * alive[:, None]
        state.update(x, alive, hit)
        # Perturb one UAV's database so that a broadcast group holds two views.
        member = np.flatnonzero(alive)[step]
        state.known_positions[member, np.flatnonzero(state.iisr[member])[-1]] += 1.0
        expected: dict[bytes, list[int]] = {}
        for i in np.flatnonzero(alive):
            row = state.iisr[i]
            expected.setdefault(row.tobytes() + state.known_positions[i, row].tobytes(), []).append(int(i))
        got = [g.tolist() for g in state.distinct_views(alive)]
        assert got == sorted(expected.values(), key=lambda g: g[0])
