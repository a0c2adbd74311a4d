import time

import pytest

from solvers.bounds import best_lower_bound
from solvers.misocp import MisocpOptions
from solvers.misocp.parallel import RACE_SEED_SHIFT, ScipMember, _raced_setting
from solvers.misocp.rounds import Incumbent, RoundSetting
from solvers.misocp.solve import solve_misocp, starting_plan
from solvers.result import Status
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
        outcome = member.collect(halted + 1.0, grace=5.0)
    finally:
        member.stop()
    # Its 60 s are not run out: the round in progress is interrupted.
    assert outcome is not None and time.perf_counter() - halted < 10.0 and not outcome["closed"]
    assert outcome["lower"] >= lowers[-1]


def test_raced_setting_shifts_only_scip_seed():
    setting = RoundSetting(benchmark_instance(20, seed=1), DEFAULT_LINK_MODEL,
                           MisocpOptions(scip_params={"randomization/randomseedshift": 3, "limits/nodes": 50}), 1.0)
    raced = _raced_setting(setting).options.scip_parameters
    assert raced == {"randomization/randomseedshift": 3 + RACE_SEED_SHIFT, "limits/nodes": 50}
    plain = RoundSetting(setting.positions, DEFAULT_LINK_MODEL, MisocpOptions(), 1.0)
    assert _raced_setting(plain).options.scip_parameters == {"randomization/randomseedshift": RACE_SEED_SHIFT}


def test_a_proving_scip_process_leaves_its_bisection_and_proves_the_plan():
    # n = 20 seed 1: the optimal plan (103.481 m), proven by the raced proof round alone.
    positions = benchmark_instance(20, seed=1)
    bound, _ = best_lower_bound(positions)
    optimal = solve_misocp(positions, time_limit=30, workers=1)
    assert optimal.status is Status.OPTIMAL
    setting = RoundSetting(positions, DEFAULT_LINK_MODEL, MisocpOptions(), bound)
    member = ScipMember.start(setting, incumbent=Incumbent(optimal.objective, optimal.positions, None, "given"),
                              lower=bound, seconds=60.0)
    try:
        member.prove()
        start = time.perf_counter()
        while not member.done() and time.perf_counter() - start < 45.0:
            time.sleep(0.1)
        outcome = member.collect(time.perf_counter() + 1.0, grace=5.0)
    finally:
        member.stop()
    assert outcome is not None and outcome["closed"] and member.solved()
    raced = [summary for summary in outcome["rounds"] if summary.get("raced")]
    assert len(raced) == 1 and raced[0]["proof_round"] and raced[0]["scip_status"] == "infeasible"
    assert raced[0]["t_max"] == pytest.approx(optimal.objective / (1 + 0.5 * MisocpOptions().gap_limit))
    assert outcome["lower"] <= optimal.objective
