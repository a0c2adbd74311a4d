"""DEMD: the k-hop adjacency (destroyed UAVs relay hops), determinism, healing the MDSG swarm."""

import numpy as np
import pytest

from usnet_opt.errors import InvalidParameterError
from usnet_opt.links import DEFAULT_LINK_MODEL
from usnet_opt.methods.demd import DEMD, khop_adjacency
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


@pytest.mark.parametrize("options", [{"hops": (0,)}, {"learning_rate": 0}, {"penalty": -1}, {"seed": -1}])
def test_bad_options_are_refused(options):
    with pytest.raises(InvalidParameterError):
        DEMD(**options)
