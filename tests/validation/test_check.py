"""validation.check.check_plan: known answers, broken plans, the exact MISOCP, inputs, the record."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import minimum_spanning_tree
from scipy.spatial.distance import cdist

from usnet_opt.errors import InvalidParameterError, InvalidPositionsError, TooFewUAVsError
from usnet_opt.graph import cluster_labels, is_connected
from usnet_opt.links import DistanceThreshold
from validation import PlanCheck, check_plan
from validation.check import EXACT_MAX_N, MissingLink
from validation.strategies import clustered_positions, swarm_positions

from tests.solvers.conftest import KNOWN_ANSWERS

#: Three components along x: {0, 1}, {2, 3}, {4}; the closest pairs are 1-2 (200 m), 3-4 (350 m)
#: and 1-4 (600 m), so the cheapest join is 1-2 and 3-4.
BROKEN = np.array([[0.0, 0, 0], [100, 0, 0], [300, 0, 0], [350, 0, 0], [700, 0, 0]])


def _brute_force_join(targets: np.ndarray, link_range: float) -> tuple[float, dict[tuple[int, int], float]]:
    """Weight of the minimum spanning tree over components (closest pairs by cdist) and the
    closest distance of every pair of components."""
    count, labels = cluster_labels(targets, DistanceThreshold(link_range))
    members = [np.flatnonzero(labels == c) for c in range(count)]
    closest = {}
    weights = np.zeros((count, count))
    for a, b in itertools.combinations(range(count), 2):
        closest[(a, b)] = weights[a, b] = cdist(targets[members[a]], targets[members[b]]).min()
    return float(minimum_spanning_tree(weights).sum()), closest


def test_two_uavs_moved_inwards_are_healed_optimally():
    positions, optimum = KNOWN_ANSWERS["two-points"]
    record = check_plan(positions, positions + [[40.0, 0, 0], [-40.0, 0, 0]])
    assert isinstance(record, PlanCheck)
    assert record.connected and record.components == ((0, 1),) and record.missing_links == ()
    assert record.J_s_m == pytest.approx(optimum) and record.mean_displacement_m == pytest.approx(40.0)
    assert record.lower_bound_m == pytest.approx(40.0) and record.lower_bound_name == "mst-bottleneck"
    assert record.gap == pytest.approx(0.0, abs=1e-9)
    assert record.verdict.startswith("HEALED: connected; J_s 40.0 m is optimal")


def test_a_plan_above_the_bound_reports_its_gap():
    positions = KNOWN_ANSWERS["three-collinear"][0]
    # The ends move 100 m inwards: connected, J_s 100 against the projection bound 80.
    record = check_plan(positions, positions + [[100.0, 0, 0], [0, 0, 0], [-100.0, 0, 0]])
    assert record.connected and record.lower_bound_name == "projection"
    assert record.gap == pytest.approx(0.25)
    assert record.verdict == (
        "HEALED: connected; J_s 100.0 m is within 25.0% of the certified lower bound 80.0 m (projection)"
    )


def test_a_broken_plan_names_its_components_and_the_cheapest_missing_links():
    record = check_plan(BROKEN, BROKEN)
    assert not record.connected and record.gap is None
    assert record.components == ((0, 1), (2, 3), (4,))
    assert record.labels.tolist() == [0, 0, 1, 1, 2]
    assert record.missing_links == (MissingLink(1, 2, 200.0, 80.0), MissingLink(3, 4, 350.0, 230.0))
    assert record.shortest_missing_link == MissingLink(1, 2, 200.0, 80.0)
    assert record.J_s_m == 0.0 and record.mean_displacement_m == 0.0
    assert record.verdict == "NOT HEALED: 3 components; the shortest missing link is 80.0 m too long (UAV 1 to UAV 2)"


def test_the_missing_links_follow_the_link_model():
    # Under a 250 m range, 0-1-2-3 are one component and only 3-4 (350 m) is missing.
    record = check_plan(BROKEN, BROKEN, link_model=DistanceThreshold(250.0))
    assert record.components == ((0, 1, 2, 3), (4,)) and record.link_range_m == 250.0
    assert record.missing_links == (MissingLink(3, 4, 350.0, 100.0),)


@settings(max_examples=40)
@given(clustered_positions(min_clusters=2, max_clusters=4, max_per_cluster=4, separation=200.0))
def test_the_missing_links_are_the_cheapest_join_of_the_components(targets):
    record = check_plan(targets, targets)
    expected_weight, closest = _brute_force_join(targets, 120.0)
    k = len(record.components)
    assert len(record.missing_links) == k - 1
    assert sum(link.distance_m for link in record.missing_links) == pytest.approx(expected_weight)
    joined = list(range(k))  # union-find over components: the links must join them all

    def root(c):
        while joined[c] != c:
            c = joined[c]
        return c

    for link in record.missing_links:
        a, b = sorted((record.labels[link.uav_i], record.labels[link.uav_j]))
        assert link.distance_m == pytest.approx(closest[(a, b)])
        assert link.distance_m == pytest.approx(np.linalg.norm(targets[link.uav_i] - targets[link.uav_j]))
        assert link.excess_m == pytest.approx(link.distance_m - 120.0) and link.excess_m > 0
        joined[root(a)] = root(b)
    assert len({root(c) for c in range(k)}) == 1
    assert [link.distance_m for link in record.missing_links] == sorted(link.distance_m for link in record.missing_links)


def test_already_connected_uavs_have_optimum_zero():
    positions = KNOWN_ANSWERS["connected"][0]
    still = check_plan(positions, positions)
    assert still.connected and still.lower_bound_name == "connected" and still.gap == 0.0
    assert "already connected" in still.verdict
    moved = check_plan(positions, positions + [5.0, 0, 0])
    assert moved.connected and moved.J_s_m == pytest.approx(5.0) and math.isinf(moved.gap)
    assert moved.to_dict()["gap"] is None  # JSON has no infinity


def test_one_uav_is_connected_and_skips_the_solver():
    record = check_plan([[1.0, 2, 3]], [[4.0, 6, 3]], exact_time_limit=5)
    assert record.connected and record.components == ((0,),) and record.J_s_m == pytest.approx(5.0)
    assert record.lower_bound_m == 0.0 and record.exact is None and "single UAV" in record.exact_skipped


@pytest.mark.solver
def test_the_exact_misocp_certifies_the_collinear_optimum():
    positions, optimum = KNOWN_ANSWERS["three-collinear"]
    record = check_plan(positions, positions + [[80.0, 0, 0], [0, 0, 0], [-80.0, 0, 0]], exact_time_limit=10)
    exact = record.exact
    assert exact is not None and record.exact_skipped is None
    assert exact.status == "optimal" and exact.time_limit_s == 10.0
    assert exact.J_s_m == pytest.approx(optimum, abs=1e-3)
    assert exact.lower_bound_m == pytest.approx(optimum, abs=1e-3) and exact.lower_bound_m <= exact.J_s_m
    assert exact.plan_gap == pytest.approx(0.0, abs=1e-6)
    assert record.verdict == "HEALED: connected; J_s 80.0 m is optimal: it equals the MISOCP's proven optimum 80.0 m"
    assert json.loads(json.dumps(record.to_dict()))["exact"]["status"] == "optimal"


@pytest.mark.solver
def test_the_exact_misocp_on_a_broken_plan_gives_no_plan_gap():
    positions = KNOWN_ANSWERS["three-collinear"][0]
    record = check_plan(positions, positions, exact_time_limit=10)
    assert not record.connected and record.exact.plan_gap is None
    assert record.exact.J_s_m == pytest.approx(80.0, abs=1e-3)


def test_more_than_fifty_uavs_skip_the_exact_solve():
    positions = np.column_stack([np.arange(EXACT_MAX_N + 10) * 100.0, np.zeros((EXACT_MAX_N + 10, 2))])
    record = check_plan(positions, positions, exact_time_limit=1)
    assert record.exact is None and f"{EXACT_MAX_N + 10} UAVs" in record.exact_skipped
    assert f"at most {EXACT_MAX_N}" in record.exact_skipped
    assert record.connected  # 100 m spacing links under the 120 m threshold
    assert check_plan(positions, positions).exact_skipped is None  # not asked for


def test_shape_mismatch_names_both_parameters_and_shapes():
    with pytest.raises(InvalidPositionsError) as caught:
        check_plan(np.zeros((3, 3)), np.zeros((2, 3)))
    message = str(caught.value)
    assert "'targets' parameter of check_plan" in message and "'positions'" in message
    assert "(3, 3)" in message and "(2, 3)" in message


@pytest.mark.parametrize(
    ("positions", "targets", "error", "words"),
    [
        (np.zeros((2, 3)), [[0, 0, 0], [np.nan, 0, 0]], InvalidPositionsError, ("'targets'", "row 1")),
        ([[0, 0, np.inf]], [[0, 0, 0]], InvalidPositionsError, ("'positions'", "row 0")),
        (np.zeros((2, 2)), np.zeros((2, 2)), InvalidPositionsError, ("'positions'", "shape (n, 3)", "(2, 2)")),
        (np.zeros((0, 3)), np.zeros((0, 3)), TooFewUAVsError, ("at least 1 UAVs",)),
    ],
)
def test_bad_positions_are_refused(positions, targets, error, words):
    with pytest.raises(error) as caught:
        check_plan(positions, targets)
    for word in words:
        assert word in str(caught.value)


def test_bad_options_are_refused():
    with pytest.raises(InvalidParameterError, match="'exact_time_limit' parameter of check_plan"):
        check_plan(np.zeros((2, 3)), np.zeros((2, 3)), exact_time_limit=0)
    with pytest.raises(InvalidParameterError, match="'link_model' parameter of check_plan"):
        check_plan(np.zeros((2, 3)), np.zeros((2, 3)), link_model="threshold")


def test_the_inputs_are_not_mutated():
    positions, targets = BROKEN.copy(), BROKEN + 1.0
    check_plan(positions, targets)
    assert np.array_equal(positions, BROKEN) and np.array_equal(targets, BROKEN + 1.0)


def test_to_pandas_has_one_row_per_uav():
    targets = BROKEN + [[10.0, 0, 0]] * 5
    frame = check_plan(BROKEN, targets).to_pandas()
    assert list(frame.columns) == [
        "start_x", "start_y", "start_z", "target_x", "target_y", "target_z", "displacement_m", "component",
    ]
    assert frame.index.name == "uav" and frame.index.tolist() == [0, 1, 2, 3, 4]
    assert frame["start_x"].tolist() == BROKEN[:, 0].tolist() and frame["target_x"].tolist() == targets[:, 0].tolist()
    assert frame["displacement_m"].tolist() == [10.0] * 5 and frame["component"].tolist() == [0, 0, 1, 1, 2]


def test_to_dict_round_trips_through_json():
    record = check_plan(BROKEN, BROKEN)
    payload = record.to_dict()
    assert json.loads(json.dumps(payload, allow_nan=False)) == payload
    assert payload["connected"] is False and payload["clusters"] == 3
    assert payload["components"] == [[0, 1], [2, 3], [4]]
    assert payload["missing_links"][0] == {"uav_i": 1, "uav_j": 2, "distance_m": 200.0, "excess_m": 80.0}
    assert payload["shortest_missing_link"] == payload["missing_links"][0]
    assert payload["verdict"] == record.verdict and payload["link_model"] == {"kind": "threshold", "radius_m": 120.0}
    assert "positions" not in payload
    assert record.to_dict(include_positions=True)["targets"] == BROKEN.tolist()


@st.composite
def _plans(draw):
    """Positions and targets: random targets, or the positions shrunk towards their centroid
    (which often connects them, so the bound is tested on connected plans too)."""
    positions = draw(swarm_positions(min_n=2, max_n=8))
    if draw(st.booleans()):
        targets = draw(swarm_positions(min_n=positions.shape[0], max_n=positions.shape[0]))
    else:
        centre = positions.mean(axis=0)
        targets = centre + draw(st.floats(0.0, 1.0)) * (positions - centre)
    return positions, targets


@settings(max_examples=60)
@given(_plans())
def test_connected_plans_never_beat_the_certified_bound(plan):
    positions, targets = plan
    record = check_plan(positions, targets)
    assert record.connected == is_connected(targets)
    assert record.J_s_m >= 0 and record.J_s_m == pytest.approx(np.linalg.norm(targets - positions, axis=1).max())
    assert sorted(i for members in record.components for i in members) == list(range(positions.shape[0]))
    if record.connected:
        assert record.J_s_m >= record.lower_bound_m - 1e-6
        assert record.missing_links == () and record.verdict.startswith("HEALED")
    else:
        assert len(record.missing_links) == len(record.components) - 1 and record.verdict.startswith("NOT HEALED")
