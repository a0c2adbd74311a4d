"""Tests of MORPHICA's controller: the published per-case steps, a plain reading of its rules,
reconnection, speed, determinism and option checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usnet_opt.errors import InvalidParameterError
from usnet_opt.links import DistanceThreshold
from usnet_opt.methods.base import Observation
from usnet_opt.methods.morphica import ABLATIONS, MORPHICA, morphica_directions
from usnet_opt.methods.registry import available_methods, get_method, method_style
from usnet_opt.params import MotionParameters
from usnet_opt.sim.instance_sets import instance_set
from usnet_opt.sim.simulator import simulate

LINK = DistanceThreshold(120.0)
EPS = 1e-4


# -- a straightforward reading of the published rules, one UAV at a time --------------------------

def _components(n: int, linked) -> list[list[int]]:
    seen, components = [False] * n, []
    for start in range(n):
        if seen[start]:
            continue
        seen[start], stack, members = True, [start], []
        while stack:
            i = stack.pop()
            members.append(i)
            for j in range(n):
                if not seen[j] and linked(i, j):
                    seen[j] = True
                    stack.append(j)
        components.append(sorted(members))
    return components


def _plain_directions(positions, anchor, n_total, ablation="full", reach=120.0, margin=20.0, gate_floor=0.01, closest=3,
                      dropped=frozenset()):
    positions, anchor = np.asarray(positions, float), np.asarray(anchor, float)
    n = len(positions)

    def linked(i, j):
        return i != j and (min(i, j), max(i, j)) not in dropped and np.linalg.norm(positions[i] - positions[j]) <= reach

    force = np.zeros((n, 3))
    for members in _components(n, linked):
        member_positions = positions[members]
        centre = member_positions.mean(axis=0)
        distance = np.linalg.norm(anchor - centre)
        if ablation != "no-R":
            pull = min(distance, reach) * (anchor - centre) / (distance + EPS)
            weight = min(max(np.median([np.linalg.norm(anchor - p) for p in member_positions]) / (distance + EPS), 0), 1)
            for i in members:
                force[i] += weight * pull
        if ablation != "no-P":
            by_distance = sorted(members, key=lambda i: np.linalg.norm(positions[i] - anchor))
            for i in by_distance[: 3 if ablation == "multi-bearer" else 1]:
                r = np.linalg.norm(positions[i] - anchor)
                if r >= EPS:
                    force[i] += len(members) / n_total * min(r, reach) * (anchor - positions[i]) / r
        for i in members:
            neighbours = [j for j in members if linked(i, j)]
            if len(neighbours) < 2:
                continue
            if ablation == "vector-scout":
                total = np.zeros(3)
                for j in neighbours:
                    d = np.linalg.norm(positions[j] - positions[i])
                    if d > EPS:
                        total -= (positions[j] - positions[i]) / d
                if np.linalg.norm(total) >= EPS:
                    force[i] += reach * total / np.linalg.norm(total)
                continue
            if ablation == "no-S":
                continue
            contacts = []
            for j in neighbours:
                d = np.linalg.norm(positions[j] - positions[i])
                clearance = min(max((reach - d - margin) / (reach - margin), 0.0), 1.0)
                if clearance > EPS:
                    delta = positions[j] - positions[i]
                    contacts.append((d, clearance, math.atan2(delta[1], delta[0])))
            if len(contacts) < 2:
                continue
            angles = sorted(a for _, _, a in contacts)
            gaps = [b - a for a, b in zip(angles, angles[1:])] + [2 * math.pi - (angles[-1] - angles[0])]
            largest = max(gaps)
            where = gaps.index(largest)
            gate = min(max((largest - math.pi) / math.pi, 0.0), 1.0)
            if gate < gate_floor:
                continue
            middle = (angles[where] if where < len(gaps) - 1 else angles[-1]) + largest / 2
            clearances = [c for _, c, _ in sorted(contacts)[:closest]]
            amplitude = reach * gate * sum(clearances) / len(clearances)
            force[i] += amplitude * np.array([math.cos(middle), math.sin(middle), 0.0])
    out = force.copy()
    for i in range(n):
        length = np.linalg.norm(force[i])
        if length > EPS:
            out[i] = force[i] / length
    return out


def _scattered(seed: int, n: int, width: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(0, width, (n, 2)), rng.uniform(0, 100, n)])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 40), width=st.floats(150.0, 900.0),
       ablation=st.sampled_from(ABLATIONS))
def test_vectorised_directions_agree_with_a_plain_reading(seed, n, width, ablation):
    positions = _scattered(seed, n, width)
    anchor = np.array([0.5 * width, 0.5 * width, 50.0])
    n_total = n + 7
    expected = _plain_directions(positions, anchor, n_total, ablation)
    found = morphica_directions(positions, anchor, n_total=n_total, link_model=LINK, ablation=ablation)
    np.testing.assert_allclose(found, expected, atol=1e-9)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 30), loss=st.floats(0.05, 0.9))
def test_lost_links_follow_the_upper_triangle_of_one_uniform_draw(seed, n, loss):
    positions = _scattered(seed, n, 400.0)
    anchor = np.array([200.0, 200.0, 50.0])
    draw = np.random.default_rng(seed).random((n, n))
    dropped = frozenset((i, j) for i in range(n) for j in range(i + 1, n) if draw[i, j] < loss)
    expected = _plain_directions(positions, anchor, n, dropped=dropped)
    found = morphica_directions(positions, anchor, n_total=n, link_model=LINK, packet_loss=loss,
                                rng=np.random.default_rng(seed))
    np.testing.assert_allclose(found, expected, atol=1e-9)


def test_a_symmetric_ring_needs_its_bearer():
    # The code's symmetry diagnostic: 8 UAVs on a 150 m ring (neighbours 114.8 m apart: one
    # component with no contacts closer than 100 m) around one UAV at the anchor. Both centroids
    # sit on the anchor, so without polarization nothing moves; the ring's bearer breaks it.
    anchor = np.array([500.0, 500.0, 50.0])
    angles = 2 * np.pi * np.arange(8) / 8
    ring = np.tile(anchor, (9, 1))
    ring[1:, :2] += 150 * np.column_stack((np.cos(angles), np.sin(angles)))
    still = simulate(ring, MORPHICA(anchor=anchor, ablation="no-P"), horizon=50, link_model=LINK, record_trajectory=True)
    assert not still.healed and np.array_equal(still.trajectory[-1], ring)
    moving = simulate(ring, MORPHICA(anchor=anchor), horizon=50, link_model=LINK)
    assert moving.healed and moving.steps_to_connect == 30


def test_spreading_pushes_an_edge_uav_into_its_free_side():
    # Contacts 50 m away (clearance 0.5) at azimuths 90 and 270 degrees: both gaps are pi, the
    # gate is 0 and nothing pushes. At 150 and 210 degrees the free gap is 5 pi / 3 around 0
    # degrees (gate 2/3): the push is R (2/3) 0.5 = 40 along +x, the contacts get theirs too.
    centre = np.array([500.0, 500.0, 50.0])
    opposite = np.array([centre, centre + [0, 50, 0], centre - [0, 50, 0]])
    quiet = morphica_directions(opposite, centre, n_total=3, link_model=LINK, ablation="no-R")
    assert np.allclose(quiet[0], 0.0)
    side = 50.0 * np.array([math.cos(math.radians(150)), math.sin(math.radians(150)), 0.0])
    one_sided = np.array([centre, centre + side, centre + side * [1, -1, 1]])
    moved = morphica_directions(one_sided, centre, n_total=3, link_model=LINK, ablation="no-R")
    np.testing.assert_allclose(moved[0], [1.0, 0.0, 0.0], atol=1e-12)


def test_every_uav_of_a_component_retracts_along_its_centroid_pull():
    positions = np.array([[0.0, 0, 50], [100, 0, 50], [1000, 0, 50]])
    directions = morphica_directions(positions, [500, 0, 50], n_total=10, link_model=LINK, ablation="no-P")
    np.testing.assert_allclose(directions, [[1, 0, 0], [1, 0, 0], [-1, 0, 0]], atol=1e-12)


# -- flying it ----------------------------------------------------------------------------------

@pytest.mark.parametrize("ablation", ABLATIONS)
def test_reconnects_small_split_swarms(ablation):
    rng = np.random.default_rng(11)
    two_groups = np.vstack([rng.uniform(0, 150, (6, 3)), rng.uniform(0, 150, (6, 3)) + [500, 300, 0]])
    line = np.array([[x, 0.0, 50.0] for x in (0, 100, 200, 300, 400, 500, 600)])
    for swarm, destroyed in ((two_groups, []), (line, [3]), (line, [2, 4])):
        result = simulate(swarm, MORPHICA(ablation=ablation), destroyed=destroyed, horizon=2000, link_model=LINK)
        assert result.healed, (ablation, destroyed)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(3, 30))
def test_every_velocity_is_within_the_speed_and_stops_once_connected(seed, n):
    swarm = _scattered(seed, n, 700.0)
    result = simulate(swarm, MORPHICA(), horizon=300, link_model=LINK, record_trajectory=True,
                      motion=MotionParameters(speed_m_per_step=2.5))
    steps = np.linalg.norm(np.diff(result.trajectory, axis=0), axis=2)
    assert steps.max() <= 2.5 * (1 + 1e-12)
    assert result.speed_clipped_steps == 0
    if result.healed:
        assert np.all(steps[result.steps_to_connect:] == 0.0)


def test_all_moving_uavs_fly_at_full_speed_before_connection():
    swarm = _scattered(3, 25, 900.0)
    result = simulate(swarm, MORPHICA(), horizon=5, link_model=LINK, record_trajectory=True)
    steps = np.linalg.norm(np.diff(result.trajectory, axis=0), axis=2)
    assert result.clusters_per_step[:5].min() > 1
    assert np.allclose(steps[steps > 1e-3], 1.0)


def test_deterministic_with_a_seed_and_noise_uses_it():
    swarm = _scattered(5, 20, 600.0)
    options = {"position_noise": 2.0, "packet_loss": 0.2}
    first = simulate(swarm, MORPHICA(**options), horizon=200, link_model=LINK, seed=4, record_trajectory=True)
    again = simulate(swarm, MORPHICA(**options), horizon=200, link_model=LINK, seed=4, record_trajectory=True)
    other = simulate(swarm, MORPHICA(**options), horizon=200, link_model=LINK, seed=5, record_trajectory=True)
    assert np.array_equal(first.trajectory, again.trajectory)
    assert not np.array_equal(first.trajectory[:3], other.trajectory[:3])
    exact = simulate(swarm, MORPHICA(), horizon=200, link_model=LINK, seed=4, record_trajectory=True)
    assert np.array_equal(exact.trajectory, simulate(swarm, MORPHICA(), horizon=200, link_model=LINK, seed=9,
                                                     record_trajectory=True).trajectory)


def _observation(positions: np.ndarray, step: int) -> Observation:
    return Observation(step=step, positions=positions, alive=np.ones(len(positions), bool), destroyed_now=np.zeros(0, int),
                       connected=False, link_model=LINK, speed=1.0, rng=np.random.default_rng(0))


def test_delay_senses_the_positions_of_tau_steps_before():
    layouts = [_scattered(seed, 12, 500.0) for seed in range(5)]
    delayed = MORPHICA(anchor=(250, 250, 50), delay_steps=2)
    delayed.reset(layouts[0], link_model=LINK, seed=0)
    moves = [delayed.velocities(_observation(layout, step + 1)) for step, layout in enumerate(layouts)]
    for step, move in enumerate(moves):
        sensed = layouts[max(step - 2, 0)]
        np.testing.assert_allclose(move, morphica_directions(sensed, (250, 250, 50), n_total=12, link_model=LINK))


def test_anchor_choices():
    swarm = np.array([[0.0, 0, 0], [300, 100, 100], [30, 20, 10]])
    box, centroid = MORPHICA(), MORPHICA(anchor="centroid")
    area, point = MORPHICA(area=(2250, 2250, 100)), MORPHICA(anchor=[1, 2, 3])
    for controller in (box, centroid, area, point):
        controller.reset(swarm, link_model=LINK, seed=0)
    assert box.run_info()["anchor_m"] == [150.0, 50.0, 50.0]
    np.testing.assert_allclose(centroid.run_info()["anchor_m"], swarm.mean(axis=0))
    assert area.run_info()["anchor_m"] == [1125.0, 1125.0, 50.0]
    assert point.run_info()["anchor_m"] == [1.0, 2.0, 3.0]
    assert area.describe()["area"] == [2250.0, 2250.0, 100.0]


@pytest.mark.parametrize(
    "options, parameter",
    [
        ({"anchor": "middle"}, "anchor"),
        ({"anchor": (1.0, 2.0)}, "anchor"),
        ({"anchor": (1.0, float("nan"), 2.0)}, "anchor"),
        ({"anchor": (1.0, 1.0, 1.0), "area": (10, 10, 10)}, "anchor"),
        ({"area": (100.0, 0.0, 10.0)}, "area"),
        ({"area": "big"}, "area"),
        ({"ablation": "no-X"}, "ablation"),
        ({"contact_margin": -1.0}, "contact_margin"),
        ({"gap_gate": 1.5}, "gap_gate"),
        ({"clearance_neighbours": 0}, "clearance_neighbours"),
        ({"position_noise": float("inf")}, "position_noise"),
        ({"delay_steps": -1}, "delay_steps"),
        ({"packet_loss": 1.0}, "packet_loss"),
    ],
)
def test_bad_options_are_refused_by_name(options, parameter):
    with pytest.raises(InvalidParameterError, match=f"'{parameter}' parameter of MORPHICA"):
        MORPHICA(**options)


def test_a_contact_margin_beyond_the_link_range_is_refused_at_the_first_step():
    with pytest.raises(InvalidParameterError, match="contact_margin.*below the link range 120.0"):
        simulate(np.array([[0.0, 0, 0], [300, 0, 0], [600, 0, 0]]), MORPHICA(contact_margin=120.0), horizon=3,
                 link_model=LINK)


def test_registered_with_its_own_style():
    assert "morphica" in available_methods()
    method = get_method("morphica", ablation="no-S")
    assert isinstance(method, MORPHICA) and method.ablation == "no-S"
    style = method_style("morphica")
    assert style.label == "MORPHICA"
    others = {method_style(name).colour for name in available_methods() if name != "morphica"}
    assert style.colour not in others


# -- the published per-case steps ---------------------------------------------------------------

#: MORPHICA's logged steps (0-based, ``Swarm.solve()``) at D = 500 of the N = 1,000 benchmark for
#: cases 0, 9 and 14 (seed indices 0, 9, 14): ``Logs/manuscript_revision/ablation/full_d500_100cases.txt``
#: and, for the ablations, ``Logs/manuscript_revision/ablation.csv`` (lytxzt/morphica-swarm-repair, b151586).
PUBLISHED_D500 = {"full": {0: 113, 9: 74, 14: 60}, "no-P": {0: 113, 9: 91, 14: 59}, "no-S": {0: 115, 9: 89, 14: 64}}


@pytest.mark.parametrize("ablation", sorted(PUBLISHED_D500))
def test_reproduces_the_published_steps_at_500_destroyed(ablation):
    benchmark = instance_set("morphica-n1000")
    swarm = benchmark.swarm()
    for case, logged in PUBLISHED_D500[ablation].items():
        destroyed = benchmark.case(500, case).destroyed
        result = simulate(swarm, MORPHICA(area=benchmark.area_m, ablation=ablation), destroyed=list(destroyed),
                          horizon=benchmark.horizon, link_model=benchmark.link_model())
        # The published step is the index of the loop iteration after whose move the swarm connected.
        assert result.steps_to_connect - 1 == logged, (ablation, case)


#: The first 50 published steps at D = 500 (seed indices 0-49, the main table's 50 cases).
PUBLISHED_D500_ALL = (
    113, 91, 114, 163, 146, 123, 104, 118, 110, 74, 157, 161, 97, 181, 60, 177, 119, 91, 161, 205, 143, 98, 89,
    120, 143, 151, 100, 96, 79, 97, 98, 76, 60, 100, 135, 86, 124, 126, 110, 138, 92, 140, 108, 110, 147, 127,
    222, 76, 168, 102,
)


def _logged_steps(count: int, cases: int, **options) -> list[int]:
    benchmark = instance_set("morphica-n1000")
    swarm = benchmark.swarm()
    steps = []
    for case in benchmark.cases(count)[:cases]:
        # The code's observation seed is the seed index + 1725 (``tools/run_manuscript_evidence.py``).
        result = simulate(swarm, MORPHICA(area=benchmark.area_m, **options), destroyed=list(case.destroyed),
                          horizon=benchmark.horizon, link_model=benchmark.link_model(), seed=case.seed_index + 1725)
        steps.append(benchmark.censor_step if result.steps_to_connect is None else result.steps_to_connect - 1)
    return steps


@pytest.mark.slow
def test_reproduces_every_published_step_at_500_destroyed():
    assert tuple(_logged_steps(500, 50)) == PUBLISHED_D500_ALL


@pytest.mark.slow
@pytest.mark.parametrize("options, rmst, median", [({"position_noise": 2.0}, 142.6, 139.0),
                                                    ({"packet_loss": 0.05}, 146.8, 143.0),
                                                    ({"delay_steps": 3}, 130.2, 124.0)])
def test_reproduces_the_published_non_ideal_rows_at_500_destroyed(options, rmst, median):
    # Paper/tables/nonideal.csv: 25 cases (seed indices 0-24); the noise and the lost links are
    # the code's own draws when the run is seeded with its observation seed.
    steps = _logged_steps(500, 25, **options)
    assert round(float(np.mean(steps)), 1) == rmst and float(np.median(steps)) == median
