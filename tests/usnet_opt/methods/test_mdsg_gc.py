"""MDSG-GC: the damage-differential graph, determinism with seeds, healing the MDSG swarm."""

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from usnet_opt.errors import InvalidParameterError
from usnet_opt.links import DEFAULT_LINK_MODEL
from usnet_opt.methods._mdsg_common import hop_counts
from usnet_opt.methods.mdsg_gc import MDSGGC, DamageDifferentialPropagation, damage_differential_adjacency, gco_propagation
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


@pytest.mark.parametrize("options", [{"hops": ()}, {"width": 0}, {"dropout": 1.0}, {"fallback": "gco"}, {"episodes": 0},
                                     {"threads": 0}, {"threads": "many"}, {"area": (1000, 1000)}])
def test_bad_options_are_refused(options):
    with pytest.raises(InvalidParameterError):
        MDSGGC(**options)


@given(n=st.integers(1, 6), m=st.integers(0, 6), hops=st.lists(st.integers(1, 5), min_size=1, max_size=4, unique=True),
       share=st.sampled_from([0.0, 0.3, 1.0]), seed=st.integers(0, 2**16))
@settings(deadline=None, max_examples=60)
def test_structured_propagation_is_the_dense_operator_and_its_gradient(n, m, hops, share, seed):
    rng = np.random.default_rng(seed)
    reach = np.where(rng.random((n, m)) < 0.2, np.inf, rng.integers(1, 7, size=(n, m)).astype(float))
    batch = DamageDifferentialPropagation(reach, tuple(hops), sparse_share=share)
    assert sorted(batch.hops) == sorted(hops)
    for k, dense in zip(batch.hops, batch.dense_matrices()):
        a = np.zeros((n + m + 1,) * 2)
        a[:n, n:n + m] = reach <= k
        a[n:n + m, :n] = (reach <= k).T
        a[-1, :-1] = a[:-1, -1] = 1.0
        np.testing.assert_allclose(dense, gco_propagation(a, 0.5), atol=1e-15)
    y = torch.tensor(rng.normal(size=(len(hops), n + m + 1, 3)), requires_grad=True)
    out = batch(y)
    weights = torch.tensor(rng.normal(size=tuple(out.shape)))
    (out * weights).sum().backward()
    dense = torch.as_tensor(batch.dense_matrices())
    torch.testing.assert_close(out, dense @ y.detach())
    torch.testing.assert_close(y.grad, dense.transpose(1, 2) @ weights)


def test_structured_propagation_of_a_swarm_matches_the_published_matrices():
    remaining = np.array([[0.0, 0, 0], [230, 0, 0], [460, 0, 0]])
    destroyed = np.array([[115.0, 0, 0], [345, 0, 0], [575, 0, 0]])
    centre = np.array([500.0, 500.0, 0.0])
    nodes = np.vstack([remaining, destroyed, centre])
    reach = hop_counts(nodes, DEFAULT_LINK_MODEL)
    batch = DamageDifferentialPropagation(reach[:3, 3:6], (1, 2, 3), sparse_share=0.6)
    for k, dense in zip(batch.hops, batch.dense_matrices()):
        published = gco_propagation(damage_differential_adjacency(remaining, destroyed, centre, hops=k,
                                                                  link_model=DEFAULT_LINK_MODEL), 0.5)
        np.testing.assert_allclose(dense, published)
    # k = 1 and 2 link the same 5 of the 9 pairs (sparse, last); k = 3 links all 9.
    assert batch.hops == (3, 1, 2) and batch.dense_count == 1


def test_plans_without_any_destroyed_position():
    positions = np.array([[0.0, 0, 50], [100, 0, 50], [300, 0, 50], [400, 0, 50]])
    plan = MDSGGC(width=8, episodes=3).plan_after(positions, np.empty((0, 3)), link_model=DEFAULT_LINK_MODEL, seed=1)
    assert plan.targets.shape == positions.shape and plan.info["hops"] in range(1, 11)
