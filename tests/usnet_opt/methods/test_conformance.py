"""One conformance test for every registered method (the python-control meta-test habit).

Each method of :func:`usnet_opt.methods.registry.available_methods` plans three tiny one-off
instances through the one dispatch helper (:func:`usnet_opt.sim.planning.plan_with`), and must:
return targets of the input's shape, report the connectivity the core graph code re-checks,
survive a JSON round trip, give the same plan for the same seed and leave its input untouched.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from usnet_opt.graph import is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL
from usnet_opt.methods.base import Plan
from usnet_opt.methods.registry import available_methods, get_method, method_style
from usnet_opt.sim.planning import plan_with

#: Lighter settings where the defaults would make this test slow; the contract is the same.
LIGHT_OPTIONS = {
    "crmgc": {"episodes": 5},
    # With epsilon = 1 two UAVs swap places at every GCO step and never meet: cap the iterations.
    "gco": {"max_iterations": 200},
    "gcn2017": {"episodes": 5},
    "crmgcm": {"episodes": 5},
    "crmgcm-glob": {"episodes": 5},
    "demd": {"width": 32, "episodes": 20},
    "mdsg-gc": {"width": 32, "episodes": 10},
    # The solvers end by proving these tiny instances; the limit is a guard, so that the same
    # seed gives the same plan on a loaded machine too.
    "misocp": {"time_limit": 600.0},
    "nlp": {"time_limit": 600.0},
    "mst-socp": {"time_limit": 600.0},
    "ml-dagl": {"episodes": 10, "width": 64},
}

INSTANCES = {
    "two-apart": np.array([[0.0, 0, 50], [300, 0, 50]]),
    "broken-line": np.array([[0.0, 0, 0], [100, 0, 0], [200, 0, 0], [420, 0, 0], [520, 0, 0]]),
    "two-clusters": np.vstack(
        [np.random.default_rng(3).uniform(0, 150, (4, 3)), np.random.default_rng(4).uniform(0, 150, (4, 3)) + [400, 50, 0]]
    ),
}


def _method(name: str):
    # Every backend is a dependency of the package: a method that does not import is a failure.
    return get_method(name, **LIGHT_OPTIONS.get(name, {}))


@pytest.mark.parametrize("name", available_methods())
def test_every_method_keeps_the_plan_contract(name):
    assert method_style(name).label
    for instance, positions in INSTANCES.items():
        given = positions.copy()
        plan = plan_with(_method(name), positions, link_model=DEFAULT_LINK_MODEL, seed=5)
        where = f"{name} on {instance}"
        assert np.array_equal(positions, given), f"{where}: the input positions were changed"
        assert plan.targets.shape == positions.shape, where
        assert np.all(np.isfinite(plan.targets)), where
        assert plan.connected == is_connected(plan.targets, DEFAULT_LINK_MODEL), where
        expected_js = float(np.linalg.norm(plan.targets - positions, axis=1).max())
        assert plan.J_s_m == pytest.approx(expected_js), where
        again = Plan.from_dict(json.loads(json.dumps(plan.to_dict(include_targets=True))))
        assert np.array_equal(again.targets, plan.targets) and again.solver == plan.solver, where
        assert again.info == json.loads(json.dumps(plan.info)), where
        repeat = plan_with(_method(name), positions, link_model=DEFAULT_LINK_MODEL, seed=5)
        assert np.allclose(repeat.targets, plan.targets, atol=1e-6), f"{where}: the same seed gave another plan"
