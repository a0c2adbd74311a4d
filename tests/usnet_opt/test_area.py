"""The swarm's area (usnet_opt.area), and the learned methods that map it onto their networks' frame:
unchanged plans at the paper's sizes, and no collapsed plan on swarms of 1,000 and 2,000 UAVs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import pdist

from usnet_opt.area import PAPER_AREA_M, Area, check_area, swarm_area
from usnet_opt.errors import InvalidParameterError
from usnet_opt.links import DEFAULT_LINK_MODEL
from usnet_opt.methods.registry import get_method
from usnet_opt.sim.ued import destroy_breaking
from usnet_opt.swarm import generate_connected_swarm, paper_density_box

#: Options that train each learned method briefly (a few seconds per plan at N = 1,000), with the
#: fallbacks off, so that the targets are the network's own.
BRIEF = {
    "crmgc": {"episodes": 50, "fallback": None},
    "gcn2017": {"episodes": 50},
    # MDSG-GC narrow and brief: the output box, not the plan's quality, is what these tests check
    # (DEMD at width 16 does collapse: median pairwise 66 m).
    "mdsg-gc": {"width": 16, "episodes": 4, "learning_rate": 1e-3, "hops": (1, 2), "fallback": None},
    "demd": {"width": 64, "episodes": 100, "learning_rate": 1e-3, "fallback": None},
}


@pytest.fixture(scope="module")
def paper_case() -> tuple[np.ndarray, np.ndarray]:
    """(remaining, destroyed positions) of a seeded one-off UED of a 200-UAV swarm in the paper's area."""
    return _remaining_and_destroyed(200, 3, 0.5)


def test_check_area_reads_sides_and_corners_and_refuses_the_rest():
    assert check_area((2250, 2250, 100), "X") == ((0.0, 0.0, 0.0), (2250.0, 2250.0, 100.0))
    assert check_area([[-5, 0, 0], [5, 10, 10]], "X") == ((-5.0, 0.0, 0.0), (5.0, 10.0, 10.0))
    assert check_area(Area((1.0, 1.0, 1.0), (2.0, 2.0, 2.0)), "X") == ((1.0, 1.0, 1.0), (2.0, 2.0, 2.0))
    assert check_area(None, "X") is None
    for bad in ((1000, 1000), (1000, 0, 100), (np.inf, 1, 1), ((0, 0, 0), (1, -1, 1)), "1000", {"x": 1}):
        with pytest.raises(InvalidParameterError, match="'area' parameter of X"):
            check_area(bad, "X")
    with pytest.raises(InvalidParameterError, match="positions"):
        swarm_area(np.array([[0.0, np.nan, 0.0]]))


@given(points=st.lists(st.tuples(*(st.floats(-5000, 5000, allow_nan=False) for _ in range(3))), min_size=1, max_size=30))
@settings(deadline=None, max_examples=100)
def test_the_derived_area_is_the_smallest_box_of_the_paper_area_and_the_positions(points):
    positions = np.array(points)
    area = swarm_area(positions)
    lower, upper = np.array(area.lower), np.array(area.upper)
    assert np.all(lower <= positions.min(axis=0)) and np.all(upper >= positions.max(axis=0))
    assert np.all(lower <= 0.0) and np.all(upper >= PAPER_AREA_M)
    # Smallest: every face touches the paper's area or a position.
    assert np.all((lower == 0.0) | (lower == positions.min(axis=0)))
    assert np.all((upper == PAPER_AREA_M) | (upper == positions.max(axis=0)))
    inside = bool(np.all(positions >= 0.0) and np.all(positions <= PAPER_AREA_M))
    assert area.is_frame() == inside


def test_default_crmgc_and_gcn2017_plans_at_the_papers_sizes_are_the_unmapped_networks(paper_case):
    from usnet_opt.gcn.online import train_online

    remaining, _ = paper_case
    for name in ("crmgc", "gcn2017"):
        planner = get_method(name, width=16, episodes=5, fallback=None)
        plan = planner.plan(remaining, seed=3)
        # The settings as they were before the area existed (area None): the network in its frame.
        unmapped = train_online(remaining, settings=planner.settings, propagation=planner.propagation, seed=3)
        assert planner.settings.area is None and np.array_equal(plan.targets, unmapped.targets)
        framed = get_method(name, width=16, episodes=5, fallback=None, area=PAPER_AREA_M).plan(remaining, seed=3)
        assert np.array_equal(framed.targets, plan.targets)


@pytest.mark.parametrize("name", ["mdsg-gc", "demd"])
def test_default_controller_plans_at_the_papers_sizes_use_the_papers_area(name, paper_case):
    remaining, destroyed = paper_case
    plans = [get_method(name, width=8, episodes=3, **extra).plan_after(remaining, destroyed,
                                                                        link_model=DEFAULT_LINK_MODEL, seed=3)
             for extra in ({}, {"area": PAPER_AREA_M})]
    assert np.array_equal(plans[0].targets, plans[1].targets)
    assert plans[0].info["area"] == {"lower": [0.0, 0.0, 0.0], "upper": list(PAPER_AREA_M)}


def test_a_given_area_holds_mdsg_gc_targets(paper_case):
    remaining, destroyed = paper_case
    wide = get_method("mdsg-gc", width=8, episodes=3, area=(2250, 2250, 100), fallback=None)
    plan = wide.plan_after(remaining, destroyed, link_model=DEFAULT_LINK_MODEL, seed=3)
    assert plan.info["area"] == {"lower": [0.0, 0.0, 0.0], "upper": [2250.0, 2250.0, 100.0]}
    assert np.all(plan.targets >= 0.0) and np.all(plan.targets[:, :2] <= 2250.0)


def _remaining_and_destroyed(n: int, seed: int, share: float) -> tuple[np.ndarray, np.ndarray]:
    swarm = generate_connected_swarm(n, seed=seed, box=paper_density_box(n))
    destroyed = destroy_breaking(swarm, int(round(share * n)), seed=seed)
    alive = np.ones(n, bool)
    alive[destroyed] = False
    return swarm[alive], swarm[~alive]


def _median_spread(points: np.ndarray) -> float:
    return float(np.median(pdist(points)))


def _assert_not_collapsed(name: str, n: int, seed: int, share: float) -> None:
    remaining, destroyed = _remaining_and_destroyed(n, seed, share)
    method = get_method(name, **BRIEF[name])
    if hasattr(method, "plan_after"):
        plan = method.plan_after(remaining, destroyed, link_model=DEFAULT_LINK_MODEL, seed=seed)
    else:
        plan = method.plan(remaining, seed=seed)
    # Collapsed plans (the fixed 1000 m box) put the targets within metres of one corner: a median
    # pairwise distance of 0.7-66 m at these sizes; the swarm's own is over 1,000 m.
    assert _median_spread(plan.targets) > DEFAULT_LINK_MODEL.range


@pytest.mark.parametrize("name", sorted(BRIEF))
@given(seed=st.integers(0, 10_000), share=st.sampled_from([0.3, 0.5, 0.7]))
# One drawn case each: the collapse came from the networks' fixed 1,000 m frame, which every
# 1,000-UAV swarm of the paper's density (2,236 m wide) outgrows, whatever the seed or share;
# the slow 2,000-UAV test draws two.
@settings(deadline=None, max_examples=1)
def test_learned_methods_do_not_collapse_on_1000_uavs(name, seed, share):
    _assert_not_collapsed(name, 1000, seed, share)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(BRIEF))
@given(seed=st.integers(0, 10_000), share=st.sampled_from([0.3, 0.5, 0.7]))
@settings(deadline=None, max_examples=2)
def test_learned_methods_do_not_collapse_on_2000_uavs(name, seed, share):
    _assert_not_collapsed(name, 2000, seed, share)


def test_sidr_rallies_at_the_centre_of_the_swarms_area():
    from usnet_opt.methods.sidr import SIDR

    inside = generate_connected_swarm(200, seed=0)
    sidr = SIDR()
    sidr.reset(inside, link_model=DEFAULT_LINK_MODEL, seed=0)
    assert sidr.rally_point.tolist() == [500.0, 500.0, 50.0]
    wide = generate_connected_swarm(2000, seed=0, box=paper_density_box(2000))
    sidr.reset(wide, link_model=DEFAULT_LINK_MODEL, seed=0)
    np.testing.assert_allclose(sidr.rally_point, 0.5 * np.array([*wide.max(axis=0)[:2], 100.0]))
    given_area = SIDR(area=(2250, 2250, 100))
    given_area.reset(inside, link_model=DEFAULT_LINK_MODEL, seed=0)
    assert given_area.rally_point.tolist() == [1125.0, 1125.0, 50.0]
    with pytest.raises(InvalidParameterError, match="rally_point"):
        SIDR(area=(2250, 2250, 100), rally_point=(1.0, 2.0, 3.0))
