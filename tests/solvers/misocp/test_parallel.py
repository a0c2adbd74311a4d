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

from tests.solvers.conftest import PROOF_TIME_LIMIT, benchmark_instance

pytestmark = pytest.mark.solver


def _wait_until(condition, what):
    """Poll ``condition`` every 0.1 s; fail after PROOF_TIME_LIMIT (a hang guard: the tests wait for events)."""
    deadline = time.monotonic() + PROOF_TIME_LIMIT
    while not condition():
        assert time.monotonic() < deadline, f"no {what} in {PROOF_TIME_LIMIT:g} s"
        time.sleep(0.1)


def _member(positions, incumbent_plan=None, **options):
    bound, _ = best_lower_bound(positions)
    if incumbent_plan is None:
        plan = starting_plan(positions, link_model=DEFAULT_LINK_MODEL, lower_bound=bound, time_limit=PROOF_TIME_LIMIT)
        incumbent_plan = (plan.J_s_m, plan.targets)
    setting = RoundSetting(positions, DEFAULT_LINK_MODEL, MisocpOptions(**options), bound)
    incumbent = Incumbent(incumbent_plan[0], incumbent_plan[1], None, "given")
    return ScipMember.start(setting, incumbent=incumbent, lower=bound, seconds=PROOF_TIME_LIMIT), bound


def test_scip_process_reports_its_bounds_and_answers_when_halted():
    # n = 20 seed 94 (optimum 150.523): rounds of at most 50 nodes each raise the bound at once
    # (the first restricted rounds are proven infeasible) and none closes the gap.
    member, bound = _member(benchmark_instance(20, seed=94), scip_params={"limits/nodes": 50})
    reports = []
    try:
        _wait_until(lambda: reports.extend(member.reports()) or any("lower" in report for report in reports),
                    "reported bound")
        lowers = [report["lower"] for report in reports if "lower" in report]
        assert bound < lowers[0] <= 150.523 + 1e-3
        assert all(is_connected(report["incumbent"].targets) for report in reports if "incumbent" in report)
        member.halt()
        outcome = member.collect(time.perf_counter() + PROOF_TIME_LIMIT)
    finally:
        member.stop()
    assert outcome is not None and not outcome["closed"] and outcome["lower"] >= lowers[-1]


def test_a_halted_scip_process_interrupts_its_round():
    # Halted before its first round: SCIP's first question ends it, and no other round starts
    # (run out, its first round alone would take a tenth of PROOF_TIME_LIMIT).
    member, _ = _member(benchmark_instance(20, seed=94))
    try:
        member.halt()
        outcome = member.collect(time.perf_counter() + PROOF_TIME_LIMIT)
    finally:
        member.stop()
    assert outcome is not None and not outcome["closed"] and not member.solved()
    assert [(summary["scip_status"], summary["nodes"] <= 1) for summary in outcome["rounds"]] == [("userinterrupt", True)]


def test_raced_setting_shifts_only_scip_seed():
    setting = RoundSetting(benchmark_instance(20, seed=1), DEFAULT_LINK_MODEL,
                           MisocpOptions(scip_params={"randomization/randomseedshift": 3, "limits/nodes": 50}), 1.0)
    raced = _raced_setting(setting).options.scip_parameters
    assert raced == {"randomization/randomseedshift": 3 + RACE_SEED_SHIFT, "limits/nodes": 50}
    plain = RoundSetting(setting.positions, DEFAULT_LINK_MODEL, MisocpOptions(), 1.0)
    assert _raced_setting(plain).options.scip_parameters == {"randomization/randomseedshift": RACE_SEED_SHIFT}


def test_a_proving_scip_process_leaves_its_bisection_and_proves_the_plan():
    # n = 10 seed 0: asked to prove before its first round ends, SCIP's process leaves it at its
    # first question and proves the optimal plan by the raced proof round alone.
    positions = benchmark_instance(10, seed=0)
    optimal = solve_misocp(positions, time_limit=PROOF_TIME_LIMIT, workers=1)
    assert optimal.status is Status.OPTIMAL
    member, _ = _member(positions, (optimal.J_s_m, optimal.targets))
    try:
        member.prove()
        _wait_until(member.done, "answer")
        outcome = member.collect(time.perf_counter() + PROOF_TIME_LIMIT)
    finally:
        member.stop()
    assert outcome is not None and outcome["closed"] and member.solved()
    assert [summary["scip_status"] for summary in outcome["rounds"] if not summary.get("raced")] == ["userinterrupt"]
    raced = [summary for summary in outcome["rounds"] if summary.get("raced")]
    assert len(raced) == 1 and raced[0]["proof_round"] and raced[0]["scip_status"] == "infeasible"
    assert raced[0]["t_max"] == pytest.approx(optimal.J_s_m / (1 + 0.5 * MisocpOptions().gap_limit))
    assert outcome["lower"] <= optimal.J_s_m
