"""ML-DAGL: the damage-attention graphs and their propagation, the network's start, determinism,
connected plans on small swarms, bad options, and non-degenerate plans at N = 1,000."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import pdist

from usnet_opt.errors import InvalidParameterError, InvalidPositionsError, TooFewUAVsError
from usnet_opt.graph import is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL
from usnet_opt.methods.mdsg_gc import damage_differential_adjacency, gco_propagation
from usnet_opt.methods.ml_dagl import (
    MLDAGL,
    DamageAttentivePropagation,
    build_bipartite_gcn,
    damage_attention_blocks,
    derived_box,
)
from usnet_opt.sim.instance_sets import instance_set
from usnet_opt.sim.planning import plan_with
from usnet_opt.sim.simulator import simulate

#: Cheap settings: the contract is the same as at the defaults.
LIGHT = {"width": 16, "episodes": 8, "hops": (1, 2, 3), "threads": 1}


def _damaged_swarm(n_total: int, destroyed: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    from usnet_opt.sim.ued import destroy_breaking
    from usnet_opt.swarm import generate_connected_swarm, paper_density_box

    swarm = generate_connected_swarm(n_total, seed=seed, box=paper_density_box(n_total))
    lost = destroy_breaking(swarm, destroyed, seed=seed)
    alive = np.ones(n_total, bool)
    alive[lost] = False
    return swarm[alive], swarm[~alive]


def test_blocks_link_destroyed_uavs_within_k_hops_and_leave_unreachable_ones_out():
    remaining = np.array([[0.0, 0, 0], [330, 0, 0]])
    destroyed = np.array([[110.0, 0, 0], [220, 0, 0], [2000, 2000, 0]])  # the last one reaches nobody
    blocks = damage_attention_blocks(remaining, destroyed, np.array([900.0, 900, 0]), hops=(1, 2, 9),
                                     link_model=DEFAULT_LINK_MODEL)
    assert blocks.astype(int).tolist() == [[[1, 0, 0], [0, 1, 0]], [[1, 1, 0], [1, 1, 0]], [[1, 1, 0], [1, 1, 0]]]


def test_propagation_equals_the_dense_gco_matrix_of_mdsg_gc():
    rng = np.random.default_rng(4)
    remaining, destroyed = rng.uniform(0, 400, (9, 3)), rng.uniform(0, 400, (6, 3))
    centre = np.array([200.0, 200, 50])
    hops = (1, 2, 4)
    blocks = damage_attention_blocks(remaining, destroyed, centre, hops=hops, link_model=DEFAULT_LINK_MODEL)
    propagation = DamageAttentivePropagation(blocks)
    expected = np.stack([
        gco_propagation(damage_differential_adjacency(remaining, destroyed, centre, hops=k, link_model=DEFAULT_LINK_MODEL), 0.5)
        for k in hops
    ])
    assert np.allclose(propagation.dense(), expected, atol=1e-12)
    import torch

    x = torch.as_tensor(rng.normal(size=(3, 16, 5)), dtype=torch.float32)
    assert np.allclose(propagation(x).numpy(), expected @ x.numpy(), atol=1e-6)


def test_propagation_without_destroyed_uavs_is_the_star_of_the_centre():
    blocks = np.zeros((2, 4, 0), dtype=bool)
    propagation = DamageAttentivePropagation(blocks)
    assert propagation.dense().shape == (2, 5, 5)
    assert np.allclose(propagation.dense().sum(axis=2), 1.0)


def test_network_has_the_residual_structure_and_dropout_on_in_every_pass():
    import torch

    torch.manual_seed(0)
    network = build_bipartite_gcn(3, 8, 3, dropout=0.5)
    x = torch.ones(1, 4, 3)
    identity = lambda features: features  # noqa: E731
    outputs = [network(x, identity) for _ in range(2)]
    assert len(network.layers) == 8 and outputs[0].shape == (1, 4, 3)
    assert not torch.equal(outputs[0], outputs[1])  # dropout draws another mask at each pass
    quiet = build_bipartite_gcn(3, 8, 3, dropout=0.0)
    assert torch.equal(quiet(x, identity), quiet(x, identity))


def test_derived_box_is_the_bounding_box_or_the_codes_area():
    positions = np.array([[10.0, 20, 5], [300, 40, 90]])
    assert [b.tolist() for b in derived_box(positions, None)] == [[10, 20, 5], [300, 40, 90]]
    assert [b.tolist() for b in derived_box(positions, (2250, 2250, 100))] == [[0, 0, 0], [2250, 2250, 100]]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_plans_on_small_swarms_are_connected_as_the_core_rechecks(seed):
    remaining, destroyed = _damaged_swarm(30, 12, seed)
    assert not is_connected(remaining, DEFAULT_LINK_MODEL)
    plan = MLDAGL(**LIGHT).plan_after(remaining, destroyed, link_model=DEFAULT_LINK_MODEL, seed=seed)
    assert plan.connected and is_connected(plan.targets, DEFAULT_LINK_MODEL)
    # The network's own best iterate is used when it is connected; otherwise the shrink fallback.
    assert plan.info["fallback_used"] == (not plan.info["method_connected"])
    assert plan.J_s_m == pytest.approx(float(np.linalg.norm(plan.targets - remaining, axis=1).max()))


def test_without_fallback_the_networks_best_iterate_flies_and_the_core_decides():
    remaining, destroyed = _damaged_swarm(30, 12, 0)
    method = MLDAGL(**LIGHT, fallback=None)
    plan = method.plan_after(remaining, destroyed, link_model=DEFAULT_LINK_MODEL, seed=0)
    trained = method.online_training(remaining, destroyed, link_model=DEFAULT_LINK_MODEL, seed=0)
    assert np.array_equal(plan.targets, trained.targets)
    assert plan.connected == (trained.info["best_clusters"] == 1) == is_connected(plan.targets, DEFAULT_LINK_MODEL)


def test_same_seed_same_plan_other_seed_other_plan():
    remaining, destroyed = _damaged_swarm(30, 12, 1)
    plans = [MLDAGL(**LIGHT).plan_after(remaining, destroyed, link_model=DEFAULT_LINK_MODEL, seed=seed)
             for seed in (3, 3, 4)]
    assert np.array_equal(plans[0].targets, plans[1].targets)
    assert not np.array_equal(plans[0].targets, plans[2].targets)
    assert np.array_equal(MLDAGL(**LIGHT, seed=7).plan_after(remaining, destroyed, link_model=DEFAULT_LINK_MODEL,
                                                             seed=3).targets,
                          MLDAGL(**LIGHT, seed=7).plan_after(remaining, destroyed, link_model=DEFAULT_LINK_MODEL,
                                                             seed=4).targets)


def test_planar_swarms_stay_in_their_plane():
    positions = np.array([[0.0, 0, 50], [100, 0, 50], [300, 0, 50], [400, 0, 50]])
    plan = plan_with(MLDAGL(**LIGHT), positions, seed=3)
    assert plan.connected and np.all(plan.targets[:, 2] == 50)


def test_a_given_start_replays_its_best_iterate():
    remaining, destroyed = _damaged_swarm(30, 12, 2)
    method = MLDAGL(**{**LIGHT, "episodes": 6}, dropout=0.0)
    first = method.online_training(remaining, destroyed, link_model=DEFAULT_LINK_MODEL, seed=0)
    replay = MLDAGL(**{**LIGHT, "episodes": 1}, dropout=0.0).online_training(
        remaining, destroyed, link_model=DEFAULT_LINK_MODEL, seed=5, initial_state=first.best_state)
    assert replay.info["initialisation"] == "given" and first.info["initialisation"] == "random"
    best = first.info["hops"]
    assert replay.info["hops"] == best and np.allclose(replay.targets, first.targets, atol=1e-4)


def test_early_stop_of_the_benchmark_copy_acts_from_step_51_on():
    remaining, destroyed = _damaged_swarm(30, 12, 0)
    # With no penalty every loss is above twice the penalty, so MORPHICA's copy stops as early
    # as its rule allows: the check at step 51 sees step 50's loss.
    light = {**LIGHT, "episodes": 80, "penalty": 0.0}
    stopped = MLDAGL(**light, early_stop=True).online_training(remaining, destroyed, link_model=DEFAULT_LINK_MODEL, seed=0)
    full = MLDAGL(**light, early_stop=False).online_training(remaining, destroyed, link_model=DEFAULT_LINK_MODEL, seed=0)
    assert (stopped.info["episodes_run"], full.info["episodes_run"]) == (51, 80)


@settings(max_examples=8, deadline=None, derandomize=True)
@given(seed=st.integers(0, 10_000), area=st.sampled_from([None, (600.0, 600.0, 100.0)]))
def test_targets_lie_in_the_output_box(seed, area):
    rng = np.random.default_rng(seed)
    remaining, destroyed = rng.uniform(0, 500, (8, 3)), rng.uniform(0, 500, (3, 3))
    trained = MLDAGL(width=8, episodes=3, hops=(1, 2), area=area, threads=1).online_training(
        remaining, destroyed, link_model=DEFAULT_LINK_MODEL, seed=seed)
    lo, hi = derived_box(np.vstack([remaining, destroyed]), area)
    assert np.all(trained.targets >= lo - 1e-3) and np.all(trained.targets <= hi + 1e-3)


@pytest.mark.parametrize("options", [
    {"preset": "paper"}, {"hops": ()}, {"hops": (0,)}, {"width": 0}, {"dropout": 1.0}, {"learning_rate": 0},
    {"episodes": 0}, {"early_stop": "yes"}, {"input_scale": -1}, {"input_scale": "area"}, {"penalty": -1},
    {"area": (2250, 2250)}, {"area": (2250, 0, 100)}, {"area": (np.nan, 1, 1)}, {"area": "big"},
    {"fallback": "gco"}, {"seed": -1}, {"threads": 0}, {"threads": "two"},
])
def test_bad_options_are_refused(options):
    with pytest.raises(InvalidParameterError):
        MLDAGL(**options)


@pytest.mark.parametrize("remaining, destroyed, name", [
    (np.array([[0.0, 0, 50], [np.nan, 0, 50]]), np.zeros((1, 3)), "remaining"),
    (np.zeros((2, 2)), np.zeros((1, 3)), "remaining"),
    (np.array([[0.0, 0, 50], [300, 0, 50]]), np.array([[np.inf, 0, 50]]), "destroyed"),
    (np.array([[0.0, 0, 50], [300, 0, 50]]), np.zeros((1, 4)), "destroyed"),
])
def test_bad_positions_are_refused_by_name(remaining, destroyed, name):
    with pytest.raises(InvalidPositionsError, match=f"'{name}'"):
        MLDAGL(**LIGHT).online_training(remaining, destroyed, link_model=DEFAULT_LINK_MODEL, seed=0)


def test_no_remaining_uav_is_refused_by_name():
    with pytest.raises(TooFewUAVsError, match="'remaining'"):
        MLDAGL(**LIGHT).online_training(np.zeros((0, 3)), np.zeros((1, 3)), link_model=DEFAULT_LINK_MODEL, seed=0)


def test_a_start_of_another_network_is_refused_by_name():
    remaining, destroyed = _damaged_swarm(30, 12, 2)
    trained = MLDAGL(**LIGHT).online_training(remaining, destroyed, link_model=DEFAULT_LINK_MODEL, seed=0)
    wider = MLDAGL(**{**LIGHT, "width": 32})
    for start in (trained.best_state, {"layers.0.weight": trained.best_state["layers.0.weight"]}, [1, 2]):
        with pytest.raises(InvalidParameterError, match="'initial_state'"):
            wider.online_training(remaining, destroyed, link_model=DEFAULT_LINK_MODEL, seed=0, initial_state=start)


def test_presets_set_the_two_copies_defaults():
    benchmark, dagl = MLDAGL(), MLDAGL(preset="dagl")
    assert (benchmark.episodes, benchmark.early_stop, benchmark.input_scale) == (200, True, "half-area")
    assert (dagl.episodes, dagl.early_stop, dagl.input_scale) == (50, False, 500.0)
    assert MLDAGL(preset="dagl", episodes=7).episodes == 7


def test_plans_at_n_1000_and_2000_are_not_degenerate():
    benchmark = instance_set("morphica-n1000")
    case = benchmark.case(500, 0)
    swarm = benchmark.swarm()
    alive = np.ones(len(swarm), bool)
    alive[list(case.destroyed)] = False
    large = _damaged_swarm(2000, 1000, 0)
    instances = [(swarm[alive], swarm[~alive], None), (swarm[alive], swarm[~alive], benchmark.area_m), (*large, None)]
    for remaining, destroyed, area in instances:
        trained = MLDAGL(width=16, episodes=2, hops=(1, 2), area=area, threads=1).online_training(
            remaining, destroyed, link_model=benchmark.link_model(), seed=0)
        # At N = 2,000 the fixed 1,000 m box of the older GCN methods gave a median of 0.7 m.
        assert np.median(pdist(trained.targets)) > 50.0
        assert np.ptp(trained.targets[:, 0]) > 500.0


def test_flown_by_the_simulator_it_reconnects_a_small_swarm():
    remaining, destroyed = _damaged_swarm(30, 12, 0)
    swarm = np.vstack([remaining, destroyed])
    result = simulate(swarm, MLDAGL(**LIGHT), destroyed=list(range(len(remaining), len(swarm))), horizon=800, seed=0)
    assert result.healed and result.steps_to_connect <= int(np.ceil(result.method_info["plans"][0]["J_s_m"]))
