"""MDSG-APF: the field, the k selection, determinism and healing the MDSG swarm."""

import numpy as np
import pytest

from usnet_opt.errors import InvalidParameterError
from usnet_opt.links import DEFAULT_LINK_MODEL
from usnet_opt.methods.mdsg_apf import MDSGAPF, apf_velocities
from usnet_opt.sim.mdsg_instances import mdsg_cases, mdsg_link_model, mdsg_swarm
from usnet_opt.sim.simulator import simulate


def test_field_known_answer_on_a_line():
    remaining = np.array([[0.0, 0, 50], [200, 0, 50]])
    destroyed = np.array([[100.0, 0, 50]])
    v = apf_velocities(remaining, destroyed, hops=1, alpha=0.1, link_model=DEFAULT_LINK_MODEL)
    # both fly towards x = 100 at the full speed; the field has no z part in the plane
    assert np.allclose(v, [[1, 0, 0], [-1, 0, 0]])


def test_heals_a_200_uav_mdsg_case_deterministically():
    case = mdsg_cases(100)[0]
    runs = [simulate(mdsg_swarm(), MDSGAPF(), destroyed=list(case.destroyed), horizon=500, link_model=mdsg_link_model())
            for _ in range(2)]
    assert runs[0].healed and runs[0].steps_to_connect == runs[1].steps_to_connect
    plan = runs[0].method_info["plans"][0]
    assert plan["connected"] and 1 <= plan["info"]["hops"] <= 8


@pytest.mark.parametrize("options", [{"alpha": 1.5}, {"hops": ()}, {"hops": (0,)}, {"max_steps": 0}])
def test_bad_options_are_refused(options):
    with pytest.raises(InvalidParameterError):
        MDSGAPF(**options)
