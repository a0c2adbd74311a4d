import time

import pytest

from solvers.bounds import best_lower_bound
from solvers.misocp import MisocpOptions
from solvers.misocp.parallel import ScipMember
from solvers.misocp.rounds import Incumbent, RoundSetting
from solvers.misocp.solve import starting_plan
from usnet_opt.graph import is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL

from tests.solvers.conftest import benchmark_instance

pytestmark = pytest.mark.solver


def test_scip_process_reports_its_bounds_and_ends_its_round_when_halted():
    # n = 20 seed 94 (optimum 150.523): SCIP's first restricted rounds raise the bound within
    # seconds, and no round closes the gap in 30 s.
    positions = benchmark_instance(20, seed=94)
    bound, _ = best_lower_bound(positions)
    plan = starting_plan(positions, link_model=DEFAULT_LINK_MODEL, lower_bound=bound, time_limit=5.0)
    incumbent = Incumbent(plan.objective, plan.positions, None, "heuristic")
    setting = RoundSetting(positions, DEFAULT_LINK_MODEL, MisocpOptions(), bound)
    member = ScipMember.start(setting, incumbent=incumbent, lower=bound, seconds=60.0)
    try:
        reports, start = [], time.perf_counter()
        while not any("lower" in report for report in reports) and time.perf_counter() - start < 40.0:
            reports += member.reports()
            time.sleep(0.1)
        lowers = [report["lower"] for report in reports if "lower" in report]
        assert lowers and bound < lowers[0] <= 150.523 + 1e-3
        assert all(is_connected(report["incumbent"].targets) for report in reports if "incumbent" in report)
        member.halt()
        halted = time.perf_counter()
        outcome = member.collect(halted + 1.0)
    finally:
        member.stop()
    # Its 60 s are not run out: the round in progress is interrupted.
    assert outcome is not None and time.perf_counter() - halted < 10.0 and not outcome["closed"]
    assert outcome["lower"] >= lowers[-1]
