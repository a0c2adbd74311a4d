"""MDSG-GC: the damage-differential graph, determinism with seeds, healing the MDSG swarm."""

import numpy as np
import pytest

from usnet_opt.errors import InvalidParameterError
from usnet_opt.links import DEFAULT_LINK_MODEL
from usnet_opt.methods.mdsg_gc import MDSGGC, damage_differential_adjacency, gco_propagation
from usnet_opt.sim.mdsg_instances import mdsg_cases, mdsg_link_model, mdsg_swarm
from usnet_opt.sim.planning import plan_with


def test_graph_links_remaining_to_destroyed_within_k_hops_and_all_to_the_centre():
    remaining = np.array([[0.0, 0, 0], [330, 0, 0]])
    destroyed = np.array([[110.0, 0, 0], [220, 0, 0]])
    a = damage_differential_adjacency(remaining, destroyed, np.array([900, 900, 0.0]), hops=1,
                                      link_model=DEFAULT_LINK_MODEL)
    assert a[0, 2] == 1 and a[0, 3] == 0 and a[1, 3] == 1 and a[0, 1] == 0 and np.all(a[-1, :-1] == 1)
    p = gco_propagation(a, 0.5)
    assert np.allclose(p.sum(axis=1), 1.0)


def test_same_seed_same_plan_and_it_is_planar():
    positions = np.array([[0.0, 0, 50], [100, 0, 50], [300, 0, 50], [400, 0, 50]])
    plans = [plan_with(MDSGGC(width=16, episodes=5, hops=(1, 2)), positions, seed=3) for _ in range(2)]
    assert np.array_equal(plans[0].targets, plans[1].targets) and plans[0].connected
    assert np.all(plans[0].targets[:, 2] == 50)


@pytest.mark.slow
def test_heals_a_200_uav_mdsg_case():
    case = mdsg_cases(50)[0]
    swarm = mdsg_swarm()
    alive = np.ones(200, bool)
    alive[list(case.destroyed)] = False
    plan = MDSGGC(fallback=None).plan_after(swarm[alive], swarm[~alive], link_model=mdsg_link_model(), seed=0)
    assert plan.connected


@pytest.mark.parametrize("options", [{"hops": ()}, {"width": 0}, {"dropout": 1.0}, {"fallback": "gco"}, {"episodes": 0}])
def test_bad_options_are_refused(options):
    with pytest.raises(InvalidParameterError):
        MDSGGC(**options)
