"""The MISOCP's result keys (one name per quantity) and the one map of SCIP's statuses."""

import pytest

from solvers.misocp import SCIP_STATUS_MAP, solve_misocp
from solvers.misocp.scip_bridge import solve_status
from solvers.result import Status

from tests.solvers.conftest import PROOF_TIME_LIMIT, benchmark_instance

pytestmark = pytest.mark.solver


@pytest.mark.parametrize(
    "gap, stopped, statuses, expected",
    [
        (0.0, True, ["timelimit"], Status.OPTIMAL),  # a closed gap wins over the clock
        (0.1, True, ["optimal"], Status.TIME_LIMIT),
        (0.1, False, ["infeasible", "timelimit"], Status.TIME_LIMIT),
        (0.1, False, ["infeasible", "gaplimit", "nodelimit"], Status.FEASIBLE),
        (0.1, False, ["optimal", "userinterrupt"], Status.ERROR),
        (0.1, False, [], Status.ERROR),
    ],
)
def test_solve_status_reads_the_rounds_through_the_map(gap, stopped, statuses, expected):
    assert solve_status(gap, 1e-4, stopped_by_time=stopped, round_statuses=statuses) is expected


def test_status_map_lists_scip_words_only():
    assert SCIP_STATUS_MAP["timelimit"] is Status.TIME_LIMIT
    assert set(SCIP_STATUS_MAP.values()) == {Status.FEASIBLE, Status.TIME_LIMIT}


def test_a_priori_bound_and_proven_bound_have_distinct_names():
    positions = benchmark_instance(8, seed=3)
    result = solve_misocp(positions, time_limit=PROOF_TIME_LIMIT, tree_search=0, shortcut=False, workers=1)
    payload = result.to_dict()
    assert "certified_bound" not in payload and "certified_bound_name" not in payload
    details = payload["details"]
    assert payload["lower_bound_m"] == pytest.approx(result.lower_bound_m)
    assert details["a_priori_bound_m"] <= payload["lower_bound_m"] + 1e-9
    assert details["a_priori_bound_name"] and payload["lower_bound_name"] == "scip-dual-bound"
    assert details["processes"] == 1 and details["options"]["workers"] == 1
    for summary in details["scip_rounds"]:
        assert {"t_min", "t_max", "dual_bound", "primal_bound"} <= set(summary)
        assert summary["t_min"] <= summary["t_max"]


def _check_trace(result):
    from solvers.misocp import solve as solve_module

    trace = result.details.trace
    assert 2 <= len(trace) <= solve_module.TRACE_LIMIT
    times = [event[0] for event in trace]
    uppers = [event[1] for event in trace]
    lowers = [event[2] for event in trace]
    assert times == sorted(times) and times[0] >= 0.0 and times[-1] <= result.wall_time_s + 1e-6
    assert all(a >= b for a, b in zip(uppers, uppers[1:])) and all(a <= b for a, b in zip(lowers, lowers[1:]))
    assert all(lower <= upper for _, upper, lower in trace)
    # It ends where the result does: the returned plan and the returned proven bound.
    assert uppers[-1] == pytest.approx(result.J_s_m) and lowers[-1] == pytest.approx(result.lower_bound_m)
    assert lowers[0] == pytest.approx(result.details.a_priori_bound_m)


@pytest.mark.parametrize("options", [{"tree_search": 0, "shortcut": False, "workers": 1}, {"workers": 1}])
def test_trace_follows_the_incumbent_and_the_bound(options):
    # SCIP's rounds alone, and the tree search before them: both feed the anytime record.
    result = solve_misocp(benchmark_instance(8, seed=3), time_limit=PROOF_TIME_LIMIT, **options)
    _check_trace(result)
    assert result.to_dict()["details"]["trace"] == result.details.trace


def test_trace_is_thinned_to_its_limit_keeping_its_ends():
    from solvers.misocp.solve import TRACE_LIMIT, anytime_trace

    events = [(0.1 * k, 100.0 - k, float(k)) for k in range(3 * TRACE_LIMIT)]
    trace = anytime_trace(events, (1e3, 100.0 - 3 * TRACE_LIMIT, 3.0 * TRACE_LIMIT - 1))
    assert len(trace) == TRACE_LIMIT
    assert trace[0] == [0.0, 100.0, 0.0] and trace[-1][0] == 1e3
    # A thinned trace never shows a smaller gap than the full one at the same moment.
    assert all(lower <= upper for _, upper, lower in trace)
