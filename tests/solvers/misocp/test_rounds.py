import dataclasses
import math
import time

import numpy as np
import pytest

from solvers.bounds import best_lower_bound
from solvers.misocp import MisocpOptions, solve_misocp
from solvers.misocp.parallel import with_oracle
from solvers.misocp.rounds import (
    PROOF_RESTART_GAIN, Incumbent, RoundSetting, _Rounds, joined_outcomes, proof_round, scip_round, scip_rounds,
)
from solvers.result import Status
from usnet_opt.graph import is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL

from tests.solvers.conftest import PROOF_TIME_LIMIT, benchmark_instance

pytestmark = pytest.mark.solver


def _setting(positions):
    bound, _ = best_lower_bound(positions)
    return with_oracle(RoundSetting(positions, DEFAULT_LINK_MODEL, MisocpOptions(), bound)), bound


@pytest.fixture(scope="module")
def solved():
    # n = 10, seed 0 of the benchmark: SCIP proves it within a few seconds.
    positions = benchmark_instance(10, seed=0)
    result = solve_misocp(positions, time_limit=PROOF_TIME_LIMIT, workers=1)
    assert result.status is Status.OPTIMAL
    return positions, result


def test_the_inbox_narrows_the_interval_and_a_bound_never_passes_the_plan(solved):
    positions, result = solved
    setting, bound = _setting(positions)
    worse = Incumbent(2.0 * result.J_s_m, positions + 0.0, None, "start")
    state = _Rounds(setting, worse, bound)
    state.read_inbox(lambda: [{"incumbent": Incumbent(result.J_s_m, result.targets, None, "other process")}])
    assert state.best.objective == result.J_s_m and state.best.source == "other process"
    assert state.connected_best == result.J_s_m
    state.read_inbox(lambda: [{"lower": 0.5 * (bound + result.J_s_m)}, {"lower": 3.0 * result.J_s_m}])
    assert state.lower == result.J_s_m  # capped by the plan: a bound above it proves nothing more
    state.read_inbox(lambda: [{"incumbent": worse}])
    assert state.best.objective == result.J_s_m  # a worse plan is not taken
    state.read_inbox(None)
    assert state.lower == result.J_s_m


def test_the_proof_round_proves_the_optimum_within_half_the_gap(solved):
    positions, result = solved
    setting, bound = _setting(positions)
    incumbent = Incumbent(result.J_s_m, result.targets, None, "solve")
    outcome = proof_round(setting, incumbent=incumbent, lower=bound, deadline=time.perf_counter() + PROOF_TIME_LIMIT)
    (summary,) = outcome["rounds"]
    assert summary["proof_round"] and summary["scip_status"] == "infeasible"
    assert summary["t_max"] == pytest.approx(result.J_s_m / (1 + 0.5e-4))
    assert outcome["lower"] == pytest.approx(summary["t_max"]) and outcome["closed"]


def test_the_proof_round_of_a_poor_plan_finds_a_better_one(solved):
    positions, result = solved
    setting, bound = _setting(positions)
    poor = Incumbent(1.2 * result.J_s_m, positions + 0.0, None, "poor")
    outcome = proof_round(setting, incumbent=poor, lower=bound, deadline=time.perf_counter() + PROOF_TIME_LIMIT)
    assert outcome["plans"] and min(objective for objective, _, _ in outcome["plans"]) < poor.objective
    assert outcome["lower"] <= result.J_s_m * (1 + 1e-6)
    # Without proof_restarts (the default) the better plan does not restart it.
    assert len(outcome["rounds"]) == 1


def test_a_better_plan_restarts_the_proof_round_on_its_own_tau(solved):
    positions, result = solved
    setting, bound = _setting(positions)
    setting = dataclasses.replace(setting, options=MisocpOptions(proof_restarts=True))
    poor = Incumbent(1.2 * result.J_s_m, positions + 0.0, None, "poor")
    messages = []
    outcome = proof_round(setting, incumbent=poor, lower=bound, deadline=time.perf_counter() + PROOF_TIME_LIMIT,
                          outbox=messages.append)
    rounds = outcome["rounds"]
    assert len(rounds) >= 2 and all(summary["proof_round"] for summary in rounds)
    # Each restart comes from a plan at least PROOF_RESTART_GAIN below the round's tau, and the
    # next round proves that plan: its tau is lower.
    assert all(summary["scip_status"] == "userinterrupt" for summary in rounds[:-1])
    taus = [summary["t_max"] for summary in rounds]
    assert all(later < earlier * (1 - PROOF_RESTART_GAIN) for earlier, later in zip(taus, taus[1:]))
    assert taus[0] == pytest.approx(poor.objective / (1 + 0.5e-4))
    # The last round proves the optimum (n = 10 seed 0 takes seconds), and no bound passes it.
    assert outcome["closed"] and outcome["lower"] <= result.J_s_m * (1 + 1e-6)
    # Each restart's plan was sent on before the next round: connected, better each time.
    sent = [message["incumbent"] for message in messages if "incumbent" in message]
    assert len(sent) >= len(rounds) - 1 and all(is_connected(plan.targets) for plan in sent)
    assert [plan.objective for plan in sent] == sorted({plan.objective for plan in sent}, reverse=True)
    assert sent[-1].objective < poor.objective and sent[-1].objective <= taus[-1] * (1 + 1e-4)


def test_a_restart_threshold_interrupts_scip_once_it_has_a_plan_below_it(solved):
    positions, result = solved
    setting, bound = _setting(positions)
    upper = 1.2 * result.J_s_m
    outcome = scip_round(setting, upper=upper, lower=bound, warm=None, seconds=PROOF_TIME_LIMIT, restart_below=upper)
    assert outcome["status"] == "userinterrupt" and outcome["summary"]["primal_bound"] < upper
    assert outcome["plans"] and all(is_connected(targets) for _, targets, _ in outcome["plans"])


def test_the_proof_round_does_nothing_when_the_gap_is_closed(solved):
    positions, result = solved
    setting, _ = _setting(positions)
    incumbent = Incumbent(result.J_s_m, result.targets, None, "solve")
    outcome = proof_round(setting, incumbent=incumbent, lower=result.J_s_m, deadline=time.perf_counter() + PROOF_TIME_LIMIT)
    assert outcome["rounds"] == [] and outcome["closed"]


class _Asked:
    """A ``should_stop`` that answers True and counts how often SCIP asked."""

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self) -> bool:
        self.calls += 1
        return True


def test_should_stop_interrupts_scip():
    # n = 30 seed 90, t <= 119: the round alone runs for minutes; asked at its first event, it stops there.
    positions = benchmark_instance(30, seed=90)
    setting, bound = _setting(positions)
    asked = _Asked()
    outcome = scip_round(setting, upper=119.0, lower=bound, warm=None, seconds=PROOF_TIME_LIMIT, should_stop=asked)
    assert outcome["status"] == "userinterrupt" and asked.calls == 1
    assert outcome["summary"]["nodes"] <= 1 and outcome["plans"] == []


def test_the_rounds_report_each_higher_bound_and_better_connected_plan(solved):
    positions, result = solved
    setting, bound = _setting(positions)
    poor = Incumbent(1.5 * result.J_s_m, positions + 0.0, None, "poor")
    messages = []
    outcome = scip_rounds(setting, incumbent=poor, lower=bound, deadline=time.perf_counter() + PROOF_TIME_LIMIT,
                          outbox=messages.append)
    assert outcome["closed"]
    lowers = [message["lower"] for message in messages if "lower" in message]
    plans = [message["incumbent"] for message in messages if "incumbent" in message]
    assert lowers and lowers == sorted(set(lowers)) and lowers[0] > bound
    assert lowers[-1] <= result.J_s_m * (1 + 1e-6)
    assert plans and all(is_connected(plan.targets) for plan in plans)
    objectives = [plan.objective for plan in plans]
    assert objectives == sorted(set(objectives), reverse=True) and objectives[0] < poor.objective
    assert objectives[-1] <= result.J_s_m * (1 + 1e-4)


def test_the_rounds_report_nothing_the_other_process_sent(solved):
    positions, result = solved
    setting, bound = _setting(positions)
    messages = []
    state = _Rounds(setting, Incumbent(2.0 * result.J_s_m, positions + 0.0, None, "start"), bound,
                    outbox=messages.append)
    state.read_inbox(lambda: [{"incumbent": Incumbent(result.J_s_m, result.targets, None, "other process"),
                               "lower": bound + 1.0}])
    state._note()
    assert messages == []


def test_should_stop_ends_the_rounds_after_the_interrupted_one():
    positions = benchmark_instance(30, seed=90)
    setting, bound = _setting(positions)
    incumbent = Incumbent(131.06, positions + 0.0, None, "start")
    asked = _Asked()
    outcome = scip_rounds(setting, incumbent=incumbent, lower=bound, deadline=time.perf_counter() + PROOF_TIME_LIMIT,
                          should_stop=asked)
    # The first round is interrupted at SCIP's first question; no other round starts.
    assert [summary["scip_status"] for summary in outcome["rounds"]] == ["userinterrupt"]
    assert outcome["rounds"][0]["nodes"] <= 1 and not outcome["closed"]
    assert asked.calls == 1 + 2  # SCIP's question, then the bisection's and the last full round's checks


def test_joined_outcomes_keep_both_and_the_higher_bound():
    plan = Incumbent(10.0, np.zeros((2, 3)), None, "given")
    first = {"plans": [(11.0, None, "a")], "lower": 8.0, "rounds": [{"n": 1}], "logs": ["one"], "scip_gap": 0.1,
             "events": [(1.0, 11.0, 8.0)], "closed": False}
    second = {"plans": [(10.0, None, "b")], "lower": 9.5, "rounds": [{"n": 2}], "logs": ["two"],
              "scip_gap": math.nan, "events": [(2.0, 10.0, 9.5)], "closed": True, "incumbent": plan}
    joined = joined_outcomes(first, second)
    assert joined["lower"] == 9.5 and joined["closed"] and joined["incumbent"] is plan
    assert [p[2] for p in joined["plans"]] == ["a", "b"] and joined["rounds"] == [{"n": 1}, {"n": 2}]
    assert joined["logs"] == ["one", "two"] and len(joined["events"]) == 2 and math.isnan(joined["scip_gap"])
    assert "incumbent" not in joined_outcomes(second, first)
