"""The MDSG instance set: their swarm, their draws (known answers from their logs), hashes."""

import random

import numpy as np
import pytest

from usnet_opt.errors import InvalidParameterError
from usnet_opt.graph import is_connected
from usnet_opt.sim.mdsg_instances import (
    MDSG_SETTING, indices_sha256, mdsg_cases, mdsg_damage_logs, mdsg_destroyed, mdsg_link_model, mdsg_provenance,
    mdsg_swarm, planar,
)
from validation.experiments.profiles import destroyed_sha256


def test_swarm_is_their_connected_200_uav_swarm_in_the_plane():
    swarm = mdsg_swarm()
    assert swarm.shape == (200, 3) and np.all(swarm[:, 2] == 50.0)
    assert is_connected(swarm, mdsg_link_model())
    assert mdsg_swarm(dimension=3)[:, 2].max() > 50.0
    assert mdsg_provenance()["commit"] == "4e66ff9"


def test_draws_reproduce_the_logged_case_indices_and_counts():
    # Logs/damage/d10/CEN_d10.txt lists these 17 case indices.
    assert [c.case for c in mdsg_cases(10)] == [26, 30, 69, 72, 82, 90, 105, 144, 162, 169, 180, 190, 191, 204, 222, 239, 243]
    counts = {row.destroyed: row.cases for row in mdsg_damage_logs()}
    assert all(len(mdsg_cases(d)) == counts[d] for d in (10, 20, 30, 190))
    assert len(mdsg_cases(10, seeds="script")) == 11  # the script's own list does not reproduce them


def test_draw_is_pythons_random_sample_and_hash_is_the_toolkit_encoding():
    random.seed(927)
    assert mdsg_destroyed(927, 40) == random.sample(range(0, 200), 40)
    case = mdsg_cases(50)[0]
    assert case.destroyed_sha256 == destroyed_sha256(case.destroyed) == indices_sha256(list(reversed(case.destroyed)))


def test_logs_are_read_with_their_capped_runs_and_inconsistent_means_flagged():
    rows = mdsg_damage_logs()
    assert len(rows) == 152 and {r.toolkit_method for r in rows} >= {"mdsg-gc", "mdsg-apf", "demd", "crmgc"}
    assert all(r.capped == sum(s == MDSG_SETTING.logged_cap for s in r.steps) for r in rows)
    assert sum(not r.mean_consistent for r in rows) == 9


@pytest.mark.parametrize("call", [lambda: mdsg_swarm(dimension=4), lambda: mdsg_destroyed(1, 200),
                                  lambda: mdsg_cases(0), lambda: mdsg_cases(10, seeds="other"), lambda: planar(object())])
def test_bad_input_is_refused(call):
    with pytest.raises(InvalidParameterError):
        call()
