"""The MISOCP's result keys (one name per quantity) and the one map of SCIP's statuses."""

import pytest

from solvers.misocp import SCIP_STATUS_MAP, solve_misocp
from solvers.misocp.scip_bridge import solve_status
from solvers.result import Status

from tests.solvers.conftest import benchmark_instance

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
    result = solve_misocp(positions, time_limit=30, tree_search=0, shortcut=False, workers=1)
    payload = result.to_dict()
    assert "certified_bound" not in payload and "certified_bound_name" not in payload
    assert payload["lower_bound"] == pytest.approx(result.lower_bound)
    assert payload["a_priori_bound"] <= payload["lower_bound"] + 1e-9
    assert payload["a_priori_bound_name"] and payload["lower_bound_name"] == "scip-dual-bound"
    assert payload["processes"] == 1 and payload["options"]["workers"] == 1
    for summary in payload["scip_rounds"]:
        assert {"t_min", "t_max", "dual_bound", "primal_bound"} <= set(summary)
        assert summary["t_min"] <= summary["t_max"]
