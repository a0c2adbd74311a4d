"""The instance sets by name: one interface over MORPHICA's benchmark and the MDSG experiment."""

from __future__ import annotations

import numpy as np
import pytest

from usnet_opt.errors import InvalidParameterError
from usnet_opt.methods.registry import get_method
from usnet_opt.sim.instance_sets import INSTANCE_SETS, instance_set
from usnet_opt.sim.mdsg_instances import PlanarController, mdsg_cases
from usnet_opt.sim.morphica_instances import benchmark_cases


def test_morphica_set_exposes_the_benchmarks_cases():
    benchmark = instance_set("morphica-n1000")
    assert (benchmark.horizon, benchmark.censor_step, benchmark.area_m) == (1800, 1799, (2250.0, 2250.0, 100.0))
    case = benchmark.case(50, 2)
    expected = benchmark_cases(50)[2]
    assert (case.seed_index, case.destroyed, case.destroyed_sha256) == (expected.seed_index, expected.destroyed,
                                                                        expected.destroyed_sha256)
    remaining = benchmark.remaining(case)
    assert remaining.shape == (950, 3)
    assert benchmark.prepare(get_method("cen")).__class__.__name__ == "CEN"


def test_mdsg_set_numbers_its_cases_and_keeps_the_logs_index():
    mdsg = instance_set("mdsg")
    first = mdsg.case(10, 0)
    assert (first.case, first.seed_index) == (0, mdsg_cases(10)[0].case)
    assert isinstance(mdsg.prepare(get_method("cen")), PlanarController)
    assert np.allclose(mdsg.swarm()[:, 2], 50.0)


@pytest.mark.parametrize("name, count, case", [("morphica-n1000", 55, 0), ("morphica-n1000", 50, 50), ("mdsg", 10, 17)])
def test_unknown_counts_and_cases_are_refused(name, count, case):
    with pytest.raises(InvalidParameterError):
        instance_set(name).case(count, case)


def test_unknown_set_is_refused_with_the_names():
    with pytest.raises(InvalidParameterError, match="morphica-n1000"):
        instance_set("morphica-n2000")
    assert {"mdsg", "morphica-n20", "morphica-n1000"} <= set(INSTANCE_SETS)
