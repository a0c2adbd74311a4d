"""The MISOCP's time limit is passed down to every part of the solve (issue 32): SCIP's process is
started only when the time pays for its start-up, a round only when building its model leaves
SCIP time, SCIP gets what is left once the model is built, the parent stops waiting for SCIP's
answer at the deadline, and a tree search cut short inside a node keeps the best plan it solved.
Counted calls and stand-ins, never a wall-clock bound."""

from __future__ import annotations

import math
import queue
import threading
import time

import numpy as np
import pytest

import solvers.misocp.rounds as rounds
import solvers.misocp.solve as solve
from solvers.bounds import best_lower_bound
from solvers.misocp import MisocpOptions, solve_misocp
from solvers.misocp.parallel import ScipMember
from solvers.misocp.rounds import Incumbent, RoundSetting, scip_rounds
from solvers.result import Status
from usnet_opt.graph import is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL

from tests.solvers.conftest import benchmark_instance

pytestmark = pytest.mark.solver


@pytest.fixture(scope="module")
def open_instance():
    # n = 50 seed 77: the a-priori bound leaves a gap, so the solve has parts to run.
    return benchmark_instance(50, seed=77)


class _Started(Exception):
    """Raised by the stand-in for ScipMember.start: the process would have been started."""


def test_scip_process_is_started_only_when_the_time_pays_for_its_start_up(open_instance, monkeypatch):
    starts = []

    def start(*args, **kwargs):
        starts.append(kwargs["seconds"])
        raise _Started

    monkeypatch.setattr(solve.ScipMember, "start", start)
    short = solve_misocp(open_instance, time_limit=1.0, workers=2)
    assert starts == [] and short.details.processes == 1
    assert "less than twice the start-up of SCIP's process" in short.details.scip_process_skipped
    assert short.status in (Status.TIME_LIMIT, Status.OPTIMAL) and is_connected(short.targets)
    with pytest.raises(_Started):
        solve_misocp(open_instance, time_limit=60.0, workers=2)
    # It gets the time left of the solve's deadline, which its own rounds end a grace before.
    assert len(starts) == 1 and 50.0 < starts[0] <= 60.0


class _SilentProcess:
    """A SCIP process that never answers (still starting up, or stuck)."""

    exitcode = None

    def is_alive(self) -> bool:
        return True

    def terminate(self) -> None:
        pass

    def join(self, timeout=None) -> None:
        pass

    def kill(self) -> None:
        pass


class _EmptyChannel:
    def get(self, timeout=None):
        raise queue.Empty


def test_collect_halts_the_round_at_the_deadline_and_gives_up_after_the_grace():
    halted = threading.Event()
    member = ScipMember(_SilentProcess(), _EmptyChannel(), threading.Event(), halted, threading.Event(), None, None)
    # The deadline has passed: no waiting for the old five seconds, one halt, then the failure.
    assert member.collect(time.perf_counter() - 1.0, grace=0.0) is None
    assert halted.is_set()
    assert member.failure == "SCIP's process gave no answer by the time limit"


def _setting(positions):
    bound, _ = best_lower_bound(positions)
    return RoundSetting(positions, DEFAULT_LINK_MODEL, MisocpOptions(), bound), bound


def test_no_round_is_built_when_its_model_would_pass_the_deadline(monkeypatch):
    positions = benchmark_instance(20, seed=94)
    setting, bound = _setting(positions)
    built = []
    monkeypatch.setattr(rounds, "scip_round", lambda *args, **kwargs: built.append(kwargs) or {})
    incumbent = Incumbent(200.0, positions + 0.0, None, "start")
    outcome = scip_rounds(setting, incumbent=incumbent, lower=bound, deadline=time.perf_counter() + 1e-3)
    assert built == [] and outcome["rounds"] == [] and outcome["lower"] == bound


def test_each_round_gets_the_deadline_to_cap_scip_after_building(monkeypatch):
    positions = benchmark_instance(20, seed=94)
    setting, bound = _setting(positions)
    deadline = time.perf_counter() + 3600.0
    calls = []

    def round_stand_in(setting, *, upper, lower, warm, seconds, should_stop=None, restart_below=None, deadline=None):
        calls.append((seconds, deadline))
        summary = {"scip_status": "optimal", "build_s": 0.01}
        return {"status": "optimal", "dual": upper, "gap": 0.0, "plans": [], "log": "", "summary": summary}

    monkeypatch.setattr(rounds, "scip_round", round_stand_in)
    incumbent = Incumbent(200.0, positions + 0.0, None, "start")
    outcome = scip_rounds(setting, incumbent=incumbent, lower=bound, deadline=deadline)
    assert calls and all(given == deadline for _, given in calls)
    assert outcome["closed"]


def test_scip_gets_only_what_the_build_left_of_the_deadline(monkeypatch):
    positions = benchmark_instance(20, seed=94)
    setting, bound = _setting(positions)
    limits = []
    real = rounds.optimize

    def optimize(model, *, seconds, **kwargs):
        limits.append(seconds)
        return real(model, seconds=seconds, **kwargs)

    monkeypatch.setattr(rounds, "optimize", optimize)
    deadline = time.perf_counter() + 0.5
    outcome = rounds.scip_round(setting, upper=200.0, lower=bound, warm=None, seconds=30.0, deadline=deadline)
    assert len(limits) == 1 and limits[0] < 0.5  # not the 30 s asked for
    assert outcome["summary"]["build_s"] > 0


def test_the_timed_oracle_refuses_solves_past_its_hard_deadline():
    positions = benchmark_instance(20, seed=94)
    oracle = solve._TimedOracle(positions, 120.0, hard_deadline=math.inf)
    tree = [(i, i + 1) for i in range(len(positions) - 1)]
    objective, targets = oracle.plan(tree)
    assert oracle.best_plan[0] == objective and is_connected(targets)
    oracle.hard_deadline = -math.inf
    with pytest.raises(solve._OutOfTime):
        oracle.bound(((0, 1),))


def test_a_search_cut_short_keeps_the_best_plan_and_the_solve_goes_on(open_instance, monkeypatch):
    # A hard deadline long past: the tree search's first tree SOCP ends it.
    monkeypatch.setattr(solve, "_slack_s", lambda time_limit: -1e9)
    result = solve_misocp(open_instance, time_limit=2.0, workers=1)
    assert result.details.tree_search["stopped_by"] == "time_limit" and result.details.tree_search["nodes"] == 0
    # The solve goes on to SCIP's rounds with the heuristic's plan: certified, connected.
    assert is_connected(result.targets) and result.lower_bound_m <= result.J_s_m + 1e-9
    assert np.isfinite(result.J_s_m) and result.J_s_m <= result.details.heuristic_J_s_m
