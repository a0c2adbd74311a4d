"""DEMD: the k-hop adjacency (destroyed UAVs relay hops), determinism, healing the MDSG swarm."""

import numpy as np
import pytest
import torch

from usnet_opt.errors import InvalidParameterError
from usnet_opt.links import DEFAULT_LINK_MODEL
from usnet_opt.methods.demd import DEMD, khop_adjacency, khop_propagation
from usnet_opt.methods.mdsg_gc import gco_propagation
from usnet_opt.sim.mdsg_instances import mdsg_cases, mdsg_link_model, mdsg_swarm
from usnet_opt.sim.planning import plan_with


def test_khop_counts_hops_through_destroyed_uavs():
    remaining = np.array([[0.0, 0, 0], [220, 0, 0]])
    destroyed = np.array([[110.0, 0, 0]])
    assert khop_adjacency(remaining, destroyed, hops=2, link_model=DEFAULT_LINK_MODEL)[0, 1] == 1
    assert khop_adjacency(remaining, destroyed, hops=1, link_model=DEFAULT_LINK_MODEL)[0, 1] == 0
    assert khop_adjacency(remaining, destroyed[:0], hops=9, link_model=DEFAULT_LINK_MODEL)[0, 1] == 0


def test_same_seed_same_plan():
    positions = np.array([[0.0, 0, 50], [100, 0, 50], [300, 0, 50], [400, 0, 50]])
    plans = [plan_with(DEMD(width=16, episodes=5), positions, seed=2) for _ in range(2)]
    assert np.array_equal(plans[0].targets, plans[1].targets) and plans[0].connected


@pytest.mark.slow
def test_heals_a_200_uav_mdsg_case():
    case = mdsg_cases(150)[0]
    swarm = mdsg_swarm()
    alive = np.ones(200, bool)
    alive[list(case.destroyed)] = False
    plan = DEMD(fallback=None).plan_after(swarm[alive], swarm[~alive], link_model=mdsg_link_model(), seed=0)
    assert plan.connected


def test_sparse_khop_propagation_is_the_dense_one():
    rng = np.random.default_rng(0)
    positions = rng.random((80, 3)) * [600, 600, 100]
    a = khop_adjacency(positions[:60], positions[60:], hops=3, link_model=DEFAULT_LINK_MODEL)
    sparse = khop_propagation(a, 0.99, representation="sparse")
    assert sparse.layout == torch.sparse_csr
    torch.testing.assert_close(sparse.to_dense(), torch.as_tensor(gco_propagation(a, 0.99), dtype=torch.float32))
    assert khop_propagation(a, 0.99).layout == torch.strided  # dense at these sizes


def test_shared_hop_counts_give_the_same_adjacency():
    from usnet_opt.methods._mdsg_common import hop_counts

    rng = np.random.default_rng(1)
    positions = rng.random((50, 3)) * [500, 500, 100]
    reach = hop_counts(positions, DEFAULT_LINK_MODEL)[:30, :30]
    for k in (1, 4):
        np.testing.assert_array_equal(khop_adjacency(positions[:30], positions[30:], hops=k, link_model=DEFAULT_LINK_MODEL),
                                      khop_adjacency(positions[:30], positions[30:], hops=k, link_model=DEFAULT_LINK_MODEL,
                                                     reach=reach))


@pytest.mark.parametrize("options", [{"hops": (0,)}, {"learning_rate": 0}, {"penalty": -1}, {"seed": -1},
                                     {"threads": 0}, {"area": "big"}])
def test_bad_options_are_refused(options):
    with pytest.raises(InvalidParameterError):
        DEMD(**options)
