"""Tests of the GCO planner (usnet_opt.methods.gco)."""

from __future__ import annotations

import numpy as np
import pytest

from usnet_opt.gco import iterate_to_connected
from usnet_opt.methods.gco import GCOPlanner
from usnet_opt.sim.ued import destroy_breaking


def test_gco_plan_is_x_k_star_and_connected(swarm200):
    destroyed = destroy_breaking(swarm200, 120, seed=4)
    remaining = np.delete(swarm200, destroyed, axis=0)
    plan = GCOPlanner().plan(remaining)
    reference = iterate_to_connected(remaining, eta=0.3, epsilon=1.0)
    assert plan.connected
    assert np.allclose(plan.targets, reference.positions)
    assert plan.info["k_star"] == reference.k_star
    assert plan.J_s_m == pytest.approx(reference.L_max)


def test_reference_code_preset_uses_its_eta_and_epsilon():
    planner = GCOPlanner(preset="reference-code")
    assert planner.parameters.eta == 0.25 and planner.parameters.epsilon == 0.99
    assert planner.describe()["eta_reading"] == "swapped"
    assert GCOPlanner(eta_reading="printed").parameters.eta_reading == "printed"


def test_non_converging_gco_is_never_reported_connected():
    # epsilon = 1 on two nodes swaps them forever (Proposition 1 does not hold there).
    plan = GCOPlanner(epsilon=1.0, max_iterations=20).plan(np.array([[0, 0, 0], [500, 0, 0.0]]))
    assert not plan.connected
    assert plan.info["gco_reason"] == "max_iterations"


def test_two_uavs_far_apart_are_joined_at_the_contracting_epsilon():
    # epsilon = 1 swaps the pair for ever (no k*); the planner runs the GCO again at 0.99.
    apart = np.array([[0.0, 0, 0], [5000.0, 0, 0]])
    plan = GCOPlanner().plan(apart)
    assert plan.connected and plan.info["gco_oscillated"] is True and plan.info["epsilon_used"] == 0.99
    reference = iterate_to_connected(apart, epsilon=0.99)
    np.testing.assert_allclose(plan.targets, reference.positions)
    # A swarm the printed GCO connects is planned as before, at epsilon = 1.
    triangle = np.array([[0.0, 0, 0], [300, 0, 0], [0, 300, 0]])
    assert GCOPlanner().plan(triangle).info["epsilon_used"] == 1.0


def test_a_diverging_gco_is_a_convergence_error_not_a_plan():
    from usnet_opt.errors import ConvergenceError

    with pytest.raises(ConvergenceError, match=r"diverged at epsilon = 3 .* epsilon must be in \(0, 1\]"):
        GCOPlanner(epsilon=3.0).plan(np.array([[0.0, 0, 0], [5000.0, 0, 0]]))
