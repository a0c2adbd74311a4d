import pytest

from solvers.misocp import solve_misocp
from solvers.result import Status
from usnet_opt.graph import is_connected

from tests.solvers.conftest import PROOF_TIME_LIMIT, benchmark_instance, ticking_clock

pytestmark = pytest.mark.solver

#: The hard instances of benchmarks/bench_exact.py (n remaining, seed) and their optima, proven
#: in issue 12 (n = 30 seed 90 also by a 600 s solve without the merges: 118.510, bound 118.507;
#: n = 30 seeds 26 and 28 by 60 s solves: bounds 134.810 and 121.351; n = 20 seeds 9, 11 and 20
#: by the benchmark's 60 s solves of issue 12).
HARD_OPTIMA = {
    (20, 9): 144.661,
    (20, 11): 166.638,
    (20, 20): 164.122,
    (20, 94): 150.523,
    (30, 26): 134.817,
    (30, 28): 121.360,
    (30, 29): 84.288,
    (30, 30): 93.307,
    (30, 85): 79.562,
    (30, 90): 118.510,
    (50, 77): 42.055,
}
#: Those that a time limit of 60 s does not always prove (n = 30 seed 90: proven in 38.5-57.5 s
#: in five of seven runs, 0.95% and 0.33% short in the other two): for them the solve must find
#: the optimal plan, with a bound that stays valid.
NOT_ALWAYS_PROVEN = {(30, 90)}


@pytest.fixture
def counted_work(monkeypatch):
    """The tree search on a ticking clock, the merges and the ruins limited by counts.

    A solve's hand-overs (the search's stall, the merges' end) then come after the same work on
    any machine; SCIP's rounds, under PROOF_TIME_LIMIT, end by proofs.
    """
    import solvers.merge_heuristic as merge_heuristic
    import solvers.tree_search as tree_search

    search = tree_search.tree_branch_and_bound
    merges, ruins = merge_heuristic.randomized_merges, merge_heuristic.ruin_and_recreate
    monkeypatch.setattr(tree_search, "tree_branch_and_bound", lambda *a, **k: search(*a, **{**k, "clock": ticking_clock()}))
    monkeypatch.setattr(merge_heuristic, "randomized_merges", lambda *a, **k: merges(*a, **{**k, "max_constructions": 3}))
    monkeypatch.setattr(merge_heuristic, "ruin_and_recreate", lambda *a, **k: ruins(*a, **{**k, "max_iterations": 5}))


def test_a_stalled_search_hands_over_to_the_merges_then_scip_in_one_process(counted_work):
    # n = 10 seed 0: the search stalls after 2 nodes (6 ticks without 1% of its gap closed), the
    # 3 constructions and 5 ruins follow, then SCIP's first round proves the optimum.
    positions = benchmark_instance(10, seed=0)
    result = solve_misocp(positions, time_limit=PROOF_TIME_LIMIT, workers=1)
    assert result.status is Status.OPTIMAL and result.gap <= 1e-4
    assert result.targets is not None and is_connected(result.targets) and result.lower_bound_m <= result.J_s_m
    info = result.details
    assert info.processes == 1 and result.lower_bound_name == "scip-dual-bound"
    search = info.tree_search
    assert (search["searches"], search["stopped_by"], search["nodes"]) == (1, "stall", 2)
    assert (info.merges["constructions"], info.merges["ruins"]) == (3, 5)
    assert [summary["scip_status"] for summary in info.scip_rounds] == ["optimal"]
    assert not any(summary.get("proof_round") for summary in info.scip_rounds)


def test_without_merges_the_search_beside_scip_never_stalls(counted_work):
    # Whichever process proves the optimum first, a solve without merges hands nothing over.
    positions = benchmark_instance(10, seed=0)
    result = solve_misocp(positions, time_limit=PROOF_TIME_LIMIT, workers=2, merges=0)
    assert result.status is Status.OPTIMAL and result.details.processes == 2
    assert result.details.merges is None and result.details.tree_search["stopped_by"] != "stall"
    assert not any(summary.get("proof_round") for summary in (result.details.scip_rounds or ()))


@pytest.fixture(scope="module")
def hard_instance():
    # n = 30, seed 90: the tree search stalls at about 102 m; the local search's plan is 131.06 m.
    return benchmark_instance(30, seed=90)


def _checked(result, positions, optimum):
    assert result.targets is not None and is_connected(result.targets)
    assert result.lower_bound_m <= result.J_s_m
    # Certified: no bound above the optimum, no plan below it (up to the shrunk range).
    assert result.lower_bound_m <= optimum + 1e-3 and result.J_s_m >= optimum - 1e-3


# The three studies below run on the hard instance for 8-30 s each: their hand-overs follow the
# clock (a stall is 10% of the time limit), so their counts vary with the machine's load.
@pytest.mark.slow
def test_a_stalled_search_hands_over_to_the_merges_and_the_proof_round(hard_instance):
    # 30 s: the merges get 1.5 s of patience, enough under a loaded test run too.
    result = solve_misocp(hard_instance, time_limit=30, workers=2)
    _checked(result, hard_instance, HARD_OPTIMA[(30, 90)])
    assert result.details.tree_search["searches"] == 1 and result.details.tree_search["stopped_by"] == "stall"
    merges = result.details.merges
    assert merges["constructions"] > 0 and merges["improvements"]
    # The merges' first plans are better than the local search's.
    assert result.J_s_m < result.details.heuristic_J_s_m - 1.0
    proofs = [summary for summary in result.details.scip_rounds if summary.get("proof_round")]
    own = [summary for summary in proofs if not summary.get("raced")]
    assert len(own) == 1 and own[0]["t_max"] < result.details.heuristic_J_s_m
    # SCIP's process races the proof round on a plan the merges or ruins sent it (under a loaded
    # test run its bisection may still be in its last round when the time runs out).
    raced = [summary for summary in proofs if summary.get("raced")]
    assert len(raced) <= 1 and all(summary["t_max"] < result.details.heuristic_J_s_m for summary in raced)
    assert merges["ruins"] > 0


@pytest.mark.slow
def test_without_merges_the_search_runs_beside_scip_to_the_end(hard_instance):
    result = solve_misocp(hard_instance, time_limit=8, workers=2, merges=0)
    _checked(result, hard_instance, HARD_OPTIMA[(30, 90)])
    assert result.details.merges is None
    assert result.details.tree_search["stopped_by"] != "stall"
    assert not any(summary.get("proof_round") for summary in result.details.scip_rounds)


@pytest.mark.slow
def test_one_process_runs_the_merges_between_the_search_and_scip(hard_instance):
    result = solve_misocp(hard_instance, time_limit=20, workers=1)
    _checked(result, hard_instance, HARD_OPTIMA[(30, 90)])
    assert result.details.processes == 1 and result.details.merges["constructions"] > 0
    assert result.details.scip_rounds and not any(summary.get("proof_round") for summary in result.details.scip_rounds)


@pytest.mark.slow
@pytest.mark.parametrize("remaining, seed", sorted(HARD_OPTIMA))
def test_hard_instances_are_proven_optimal(remaining, seed):
    positions = benchmark_instance(remaining, seed=seed)
    result = solve_misocp(positions, time_limit=120)
    _checked(result, positions, HARD_OPTIMA[(remaining, seed)])
    assert result.J_s_m == pytest.approx(HARD_OPTIMA[(remaining, seed)], abs=2e-3)
    if (remaining, seed) not in NOT_ALWAYS_PROVEN:
        assert result.status is Status.OPTIMAL
