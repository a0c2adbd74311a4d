"""The orchestrator of the exact MISOCP of problem P1: bounds, heuristic, tree search, SCIP.

:func:`solve_misocp` runs, within one time limit:

1. the a-priori lower bound of :mod:`solvers.bounds` (LB) and the improved tree-SOCP plan of
   :mod:`solvers.tree_socp` (U), which prunes pairs, tightens big-M and is SCIP's first start;
   when LB already proves U optimal, nothing else runs (``shortcut``);
2. the branch and bound over spanning trees of :mod:`solvers.tree_search` (``tree_search > 0``),
   which bounds each node with the tree SOCP of its forced links, much tighter than the big-M
   relaxation; on most instances it closes the gap by itself in a second or two;
3. SCIP's rounds of :mod:`solvers.misocp.rounds`, side by side with the tree search in a spawned
   process (:mod:`solvers.misocp.parallel`, two workers) or after it in the time it leaves;
   side by side, SCIP's process reports each bound it raises and each better plan (re-checked
   here), so that the search knows when its own bound has fallen behind, and a gap that SCIP's
   bound closes with this process's plan ends SCIP's round at once;
4. when the tree search stalls (no 1% of its gap closed in 10% of the time, at most 6 s; below
   a higher bound reported by SCIP, only better plans count; ``merges > 0``), the randomized
   greedy merges of :mod:`solvers.merge_heuristic` look for better plans (at most half of
   ``merges`` of the time, and stop after a quarter of it without a better one: 5% of the time
   at the default 0.2), then its ruins of the best plan's tree (the rest of that time, and stop
   after half of it without a better one; from 96 UAVs up, the ruins of one region at a time);
   side by side, each better plan and the search's bound are sent to SCIP's process at once,
   and this process then runs SCIP's proof round (:func:`solvers.misocp.rounds.proof_round`,
   t <= U / (1 + gap / 2); with ``proof_restarts``, started again on each plan it finds 0.1%
   better) while SCIP's process leaves its bisection for the same proof round with another
   random seed of SCIP's (``proof_race``; without it, it raises the bound from below). The
   first proof to finish ends both. Alone, SCIP's rounds follow the merges and ruins.

Why step 4, SCIP's reports, the ruins and the race. On the hard instances of
``benchmarks/bench_exact.py`` the tree search stalls within seconds far below the optimum, the
local search's plan can be well above it, and SCIP's bisection from below ends on a round it
cannot finish; a plan that is not optimal cannot be proven. The merges and ruins find the
optimal plan, SCIP's reports make the search stall (and hand over) once SCIP's bound has passed
its own, and SCIP's time to a proof varies several-fold with its random seed, so two proof
rounds with different seeds race. ``proof_restarts`` is off by default: faster on some hard
instances alone, it proved fewer of a whole benchmark run. The measurements behind each choice
are in ``benchmarks/RESULTS.md`` ("The MISOCP's hard instances").

The best plan that passes the exact connectivity re-check is returned with the highest proven
lower bound; the result's ``lower_bound_name`` says which part proved it (``"scip-dual-bound"``,
``"tree-search"`` or the name of the a-priori bound), and ``details.a_priori_bound_m`` (with
``details.a_priori_bound_name``) keeps the bound of step 1 for comparison. The phases share one
explicit :class:`SolveState` (the plan, the bound, the events, the facts found on the way) and a
frozen setting (the instance, options, clock and a-priori bound), passed from phase to phase.

The time limit is a promise (issue 32): the call returns within ``time_limit`` plus 10% of it
or 0.5 s, whichever is larger (``_slack_s``), with the best certified plan and bound so far and
status ``time_limit``. So SCIP's process starts only when twice its start-up
(:data:`solvers.misocp.parallel.SCIP_PROCESS_START_S`) is left; the parent asks it to end its
round at the deadline and waits at most half the slack for its answer, then keeps what it
reported on the way; a round is built only when its timed (or estimated) build leaves SCIP time,
and SCIP gets what is left once it is built; and the forest oracle of the search and the merges
refuses solves past the deadline plus half the slack, the search then keeping the best plan it
solved and the bound it started from. What no part can shorten is the first plan, the tree SOCP
of the improved heuristic, which is always solved. ``benchmarks/bench_time_limits.py`` measures
the command's wall time in fresh processes (``benchmarks/RESULTS.md``).

Anytime record. ``details.trace`` (:func:`anytime_trace`) lists ``[elapsed_s, incumbent_m, bound_m]`` events: seconds
since the call started, the best connected plan's J_s and the best proven lower bound at that
moment, merged over the parts (the heuristic, the tree search's improvements, the end of each
of SCIP's rounds, the end of the solve). Incumbents never rise and bounds never fall along it;
at most :data:`TRACE_LIMIT` events are kept, first and last always, so a thinned trace holds a
value a little longer than it held, which overstates the gap and never understates it.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from usnet_opt._validation import as_positions
from usnet_opt.errors import InvalidParameterError, SolverError, parameter_message
from usnet_opt.graph import is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

from solvers.misocp.options import MisocpOptions
from solvers.misocp.parallel import ANSWER_GRACE_S, SCIP_PROCESS_START_S, ScipMember, parallel_workers, with_oracle
from solvers.misocp.rounds import Incumbent, RoundSetting, joined_outcomes, proof_round, scip_rounds
from solvers.misocp.scip_bridge import check_scip_params, check_solver, solve_status
from solvers.result import MisocpDetails, SolverResult, Status, finalize, relative_gap
from solvers.tree_search import ForestOracle
from solvers.tree_socp import connected_result, improved_tree_socp

__all__ = ["solve_misocp", "resolve_options", "starting_plan", "anytime_trace", "SolveState", "TRACE_LIMIT"]

#: The longest stall of the tree search (seconds without 1% of its gap closed) before the
#: merges take over; 10% of the time limit below 60 s.
STALL_CAP_S = 6.0

#: The most events of ``details.trace`` (enough for a gap-over-time curve; a store keeps one
#: trace per solve, so it stays short).
TRACE_LIMIT = 64


def resolve_options(options: MisocpOptions | None, overrides: dict[str, Any]) -> MisocpOptions:
    """``options`` (default :class:`MisocpOptions`) with the keyword ``overrides`` applied and checked.

    Examples
    --------
    >>> resolve_options(None, {"time_limit": 5}).time_limit
    5.0
    """
    if options is None:
        return MisocpOptions.from_dict(overrides)
    if not isinstance(options, MisocpOptions):
        raise InvalidParameterError(parameter_message("options", "solve_misocp", "a MisocpOptions or None", options))
    return options.with_changes(**overrides) if overrides else options


def solve_misocp(
    positions: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    options: MisocpOptions | None = None,
    **overrides: Any,
) -> SolverResult:
    """Solve P1 (eq. optimization_single) exactly, up to ``gap_limit``, with the MISOCP.

    Parameters
    ----------
    positions : array (n, 3), n >= 2
        The remaining UAVs' positions p_i.
    link_model : LinkModel
        Its ``range`` is R.
    options : MisocpOptions, optional
        Every setting of the solve (time and gap limits, formulation, rounds, tree search,
        workers, SCIP parameters); the defaults of :class:`MisocpOptions` when omitted.
    **overrides
        Fields of :class:`MisocpOptions` that replace those of ``options``, e.g.
        ``solve_misocp(p, time_limit=10, tree_search=0)``.

    Returns
    -------
    SolverResult
        The best plan found (SCIP's incumbent, polished, the tree search's, or the heuristic
        plan), the best proven lower bound (``lower_bound_m``, proven by the part that
        ``lower_bound_name`` names) and the gap: the gap of the plan to that bound, or
        SCIP's own gap of its last full round when that is larger and SCIP ran alone.
        ``optimal`` only when the gap is closed to ``gap_limit``; ``time_limit`` when the time
        ran out, never ``optimal``. Its ``details`` (:class:`MisocpDetails`) hold ``options`` (the whole
        :meth:`MisocpOptions.to_dict`), ``a_priori_bound_m`` and ``a_priori_bound_name`` (the bound
        of :mod:`solvers.bounds`), ``heuristic_J_s_m``, ``processes`` (1 or 2 used),
        ``tree_search`` (the search's own figures), ``plan_source``, SCIP's ``scip_status``,
        ``scip_dual_bound_m``, ``scip_gap``, ``scip_nodes``, ``scip_time_s`` of the last round and
        ``scip_rounds`` (each round's summary, :func:`solvers.misocp.rounds.scip_round`) and
        ``trace``, the anytime record of the solve (module doc).

    Raises
    ------
    TooFewUAVsError, InvalidPositionsError, InvalidParameterError, SolverUnavailableError

    See Also
    --------
    MisocpOptions, solvers.misocp.build_misocp, solvers.tree_search.tree_branch_and_bound

    Examples
    --------
    >>> result = solve_misocp(np.array([[0, 0, 0], [200, 0, 0], [400, 0, 0.0]]), time_limit=10)
    >>> result.status.value, round(result.J_s_m, 3)
    ('optimal', 80.0)
    """
    start = time.perf_counter()
    positions = as_positions(positions, "solve_misocp", min_count=2)
    options = resolve_options(options, overrides)
    check_solver()
    check_scip_params(options.scip_parameters)
    if is_connected(positions, link_model):
        return connected_result(positions, link_model=link_model, formulation="misocp", start=start)
    return _run(*_begin(positions, link_model, options, start))


def starting_plan(positions: np.ndarray, *, link_model: LinkModel, lower_bound: float, time_limit: float) -> SolverResult:
    """The improved tree-SOCP plan the MISOCP starts from (step 1 of the module doc).

    Every tree edge is a swap candidate here: a good U prunes pairs and tightens big-M.
    ``benchmarks/bench_exact.py --open-only`` uses it to tell which instances the a-priori
    bound already closes.
    """
    return improved_tree_socp(positions, link_model=link_model, lower_bound=lower_bound, swaps=positions.shape[0] - 1,
                              per_cut=3, max_rounds=50, first_improvement=False, time_limit=time_limit)


class _OutOfTime(Exception):
    """A tree SOCP asked for past the :class:`_TimedOracle`'s hard deadline."""


class _TimedOracle(ForestOracle):
    """The forest oracle of one solve, which ends a search or a merge that would break the time limit.

    The tree search and the merges check their time between nodes and constructions, but a node
    can be long: the root node of the search took 0.3-0.9 s of tree SOCPs on 50 and 110 UAVs at
    load 14, so a search given half a second could end a second late. Past ``hard_deadline``
    (the solve's deadline plus a share of the slack the time limit allows, :func:`_slack_s`)
    every solve raises :class:`_OutOfTime`; the best plan any solve gave stays in ``best_plan``.
    """

    def __init__(self, positions: np.ndarray, link_range: float, hard_deadline: float) -> None:
        super().__init__(positions, link_range)
        self.hard_deadline = hard_deadline
        self.best_plan: tuple[float, np.ndarray, list[tuple[int, int]]] | None = None

    def _check(self) -> None:
        if time.perf_counter() > self.hard_deadline:
            raise _OutOfTime

    def bound(self, edges: tuple[tuple[int, int], ...]) -> tuple[float, np.ndarray, np.ndarray]:
        self._check()
        return super().bound(edges)

    def plan(self, tree: list[tuple[int, int]]) -> tuple[float, np.ndarray]:
        self._check()
        objective, targets = super().plan(tree)
        if self.best_plan is None or objective < self.best_plan[0]:
            self.best_plan = (objective, targets, list(tree))
        return objective, targets


def _slack_s(time_limit: float) -> float:
    """What the time limit allows past it: 10% of it or 0.5 s, whichever is larger."""
    return max(0.1 * time_limit, 0.5)


@dataclass(frozen=True)
class _SolveSetting:
    """What every phase of one solve reads and none changes: the instance, the options, the clock
    and the a-priori bound."""

    positions: np.ndarray
    link_model: LinkModel
    options: MisocpOptions
    start: float
    deadline: float
    #: The wall-clock time of ``start``: SCIP's process stamps its events with time.time().
    wall_start: float
    a_priori_bound: float
    a_priori_name: str
    heuristic_J_s_m: float

    def elapsed(self) -> float:
        """Seconds since the call started."""
        return time.perf_counter() - self.start

    def closes(self, state: "SolveState") -> bool:
        """Whether the state's plan and bound close the gap to ``gap_limit``."""
        return relative_gap(state.best.objective, state.lower) <= self.options.gap_limit


@dataclass
class SolveState:
    """What the phases of one MISOCP solve hand on to each other (module doc, steps 1-4).

    Each phase takes the state and says in its docstring what it changes; the facts of the
    account (:class:`solvers.result.MisocpDetails`) are gathered here as they are found.

    Attributes
    ----------
    best : Incumbent
        The best plan that passed the exact re-check so far.
    lower : float
        The best proven lower bound so far, SCIP's reports included.
    tree_bound : float
        The bound proven in this process without SCIP (the a-priori bound, the tree search's).
    events : list of (elapsed_s, incumbent_m, bound_m)
        The anytime record's raw events (:func:`anytime_trace` merges them).
    proof : dict or None
        This process's proof round, when it ran one beside SCIP's process.
    listened : float
        When SCIP's process was last read (:func:`_listen` reads it at most every 50 ms).
    processes, scip_process_skipped, scip_process_error, tree_search, merges
        Facts of the account, set by the phase that finds them.
    """

    best: Incumbent
    lower: float
    tree_bound: float
    events: list[tuple[float, float, float]]
    proof: dict[str, Any] | None = None
    listened: float = -math.inf
    processes: int | None = None
    scip_process_skipped: str | None = None
    scip_process_error: str | None = None
    tree_search: dict[str, Any] | None = None
    merges: dict[str, Any] | None = None


def _begin(positions: np.ndarray, link_model: LinkModel, options: MisocpOptions, start: float) -> tuple[_SolveSetting, SolveState]:
    """Step 1: the a-priori bound and the improved tree-SOCP plan; the setting and the first state."""
    from solvers.bounds import best_lower_bound

    a_priori_bound, a_priori_name = best_lower_bound(positions, link_model=link_model)
    heuristic = starting_plan(positions, link_model=link_model, lower_bound=a_priori_bound,
                              time_limit=max(0.25 * options.time_limit, 1e-3))
    if heuristic.targets is None or not heuristic.connected:
        raise SolverError("The tree-SOCP heuristic gave no connected plan to start the MISOCP from.")
    setting = _SolveSetting(
        positions=positions, link_model=link_model, options=options, start=start,
        deadline=start + options.time_limit, wall_start=time.time() - (time.perf_counter() - start),
        a_priori_bound=a_priori_bound, a_priori_name=a_priori_name, heuristic_J_s_m=heuristic.J_s_m,
    )
    best = Incumbent(heuristic.J_s_m, heuristic.targets, np.asarray(heuristic.details.edges, dtype=int),
                     "tree-socp heuristic")
    lower = a_priori_bound if options.use_bounds else 0.0
    return setting, SolveState(best=best, lower=lower, tree_bound=lower, events=[(setting.elapsed(), best.objective, lower)])


def anytime_trace(events: list[tuple[float, float, float]], final: tuple[float, float, float]) -> list[list[float]]:
    """The anytime record: ``events`` and the ``final`` (elapsed, incumbent, bound), merged.

    Each part knows only its own plans and bounds; what holds at a moment is the best of all
    parts so far (a bound capped by the plan). At most :data:`TRACE_LIMIT` events are kept,
    first and last always.

    Examples
    --------
    >>> anytime_trace([(0.0, 10.0, 1.0), (1.0, 12.0, 2.0)], (2.0, 9.0, 9.5))
    [[0.0, 10.0, 1.0], [1.0, 10.0, 2.0], [2.0, 9.0, 9.0]]
    """
    events = sorted([*events, final], key=lambda event: event[0])
    merged: list[list[float]] = []
    upper, bound = math.inf, 0.0
    for elapsed, incumbent, proven in events:
        upper, bound = min(upper, float(incumbent)), max(bound, float(proven))
        point = [max(float(elapsed), 0.0), upper, min(bound, upper)]
        if merged and merged[-1][1:] == point[1:]:
            continue
        merged.append(point)
    if merged[-1][0] < events[-1][0]:
        merged.append([float(events[-1][0]), upper, min(bound, upper)])
    if len(merged) > TRACE_LIMIT:
        keep = np.unique(np.linspace(0, len(merged) - 1, TRACE_LIMIT).round().astype(int))
        merged = [merged[k] for k in keep]
    return merged


def _run(setting: _SolveSetting, state: SolveState) -> SolverResult:
    """Steps 1-4 of the module doc from the first state: the shortcut, the tree search, SCIP."""
    options = setting.options
    if options.shortcut and relative_gap(state.best.objective, setting.a_priori_bound) <= options.gap_limit:
        return _without_scip(setting, state, setting.a_priori_bound,
                             "the tree-SOCP plan meets the a-priori lower bound; SCIP was not needed",
                             lower_bound_name=setting.a_priori_name)
    rounds = RoundSetting(setting.positions, setting.link_model, options, setting.a_priori_bound)
    parallel = options.tree_search > 0 and parallel_workers(options.workers) == 2
    if parallel and setting.deadline - time.perf_counter() < 2.0 * SCIP_PROCESS_START_S:
        # Its start-up would eat the time it has (the time limit holds start-ups too).
        parallel = False
        state.scip_process_skipped = (
            f"{setting.deadline - time.perf_counter():.2f} s left, less than twice the start-up of SCIP's process")
    state.processes = 2 if parallel else 1
    member = None
    if parallel:
        member = ScipMember.start(rounds, incumbent=state.best, lower=state.lower,
                                  seconds=setting.deadline - time.perf_counter())
    if options.tree_search > 0:
        proven = _tree_search(setting, state, member, rounds)
        if proven is not None:
            return proven
    if member is not None and setting.closes(state):
        # A bound SCIP's process reported closed the gap with a plan it may not know yet:
        # its round ends now and it answers.
        member.halt()
    outcome, alone = _scip(setting, state, rounds, member)
    if state.proof is not None:
        outcome = joined_outcomes(outcome, state.proof)
    return _finish(setting, state, outcome, alone=alone)


def _details(setting: _SolveSetting, state: SolveState, trace: list[list[float]], **more: Any) -> MisocpDetails:
    """The account's facts: the setting's, the state's, the trace and the phase's ``more``."""
    return MisocpDetails(
        options=setting.options.to_dict(), a_priori_bound_m=setting.a_priori_bound,
        a_priori_bound_name=setting.a_priori_name, heuristic_J_s_m=setting.heuristic_J_s_m,
        processes=state.processes, scip_process_skipped=state.scip_process_skipped,
        scip_process_error=state.scip_process_error, tree_search=state.tree_search, merges=state.merges,
        trace=trace, **more,
    )


def _without_scip(setting: _SolveSetting, state: SolveState, proven: float, log: str, *, lower_bound_name: str,
                  plan_source: str | None = None) -> SolverResult:
    """The answer when Clarabel's plans and certified bounds closed the gap: SCIP's is not needed."""
    trace = anytime_trace(state.events, (setting.elapsed(), state.best.objective, proven))
    return finalize(
        setting.positions, state.best.targets, link_model=setting.link_model, status=Status.OPTIMAL,
        lower_bound=proven, wall_time_s=time.perf_counter() - setting.start, solver="CLARABEL",
        formulation="misocp", log=log, lower_bound_name=lower_bound_name,
        details=_details(setting, state, trace, plan_source=plan_source),
    )


def _tree_search(setting: _SolveSetting, state: SolveState, member: ScipMember | None,
                 rounds: RoundSetting) -> SolverResult | None:
    """Steps 2 and 4: the tree search, and the merges when it stalls; the proven answer when the gap closes, else None.

    Alone, the search gets ``tree_search`` of the time and stops on a stall; the merges
    then get ``merges`` of the time limit, and SCIP's rounds the rest. Beside SCIP, a
    search that stalls (when ``merges > 0``) hands ``merges`` of the time to the merges,
    whose plans SCIP's rounds are sent at once, and this process then runs the proof round
    until the end (:func:`_prove_beside_scip`). Changes the state's plan, bound and figures.
    """
    options = setting.options
    # One oracle for every phase: its cache of tree SOCPs carries over. Its hard deadline
    # leaves half the slack of the time limit for the rest of the solve.
    oracle = _TimedOracle(setting.positions, float(setting.link_model.range),
                          setting.deadline + 0.5 * _slack_s(options.time_limit))
    state.tree_search = {"searches": 0, "nodes": 0, "wall_time_s": 0.0}
    # A stall: no 1% of the gap closed in 10% of the time, or in STALL_CAP_S seconds on
    # longer limits (else a long solve may never hand over to the merges).
    stall = max(min(0.1 * options.time_limit, STALL_CAP_S), 1e-3)
    remaining = setting.deadline - time.perf_counter()
    if member is None:
        searched = _search(setting, state, oracle, None, max(options.tree_search * remaining, 1e-3), stall)
    else:
        searched = _search(setting, state, oracle, member, max(remaining - 0.3, 1e-3),
                           stall if options.merges > 0 else None)
    if setting.closes(state):
        return _proven_by_search(setting, state, member) if state.lower <= state.tree_bound else None
    if searched.stopped_by != "stall" or options.merges <= 0:
        return None
    if member is not None:
        member.send(lower=state.lower)
    _merge(setting, state, oracle, member)
    if setting.closes(state):
        return _proven_by_search(setting, state, member) if state.lower <= state.tree_bound else None
    if member is None:
        return None
    return _prove_beside_scip(setting, state, oracle, member, rounds)


def _prove_beside_scip(setting: _SolveSetting, state: SolveState, oracle: "_TimedOracle", member: ScipMember,
                       rounds: RoundSetting) -> SolverResult | None:
    """Step 4's proof round in this process, beside SCIP's; the answer when it proves the plan, else None.

    The search has stalled and the merges and ruins have had their time: this process's core
    tries to prove the incumbent (SCIP on t <= U / (1 + gap / 2)); the other one races it with
    another SCIP seed, or raises the bound from below. Sets ``state.proof``; changes the plan
    and the bound.
    """
    _listen(state, member, setting)
    if setting.options.proof_race:
        # The best plan was sent when it was found: SCIP's process reads it before its round.
        member.prove()
    if setting.options.propagate:
        # Inside SCIP's propagator a raise would break SCIP's round: SCIP keeps its own time.
        oracle.hard_deadline = math.inf
        rounds = dataclasses.replace(rounds, oracle=oracle)
    state.proof = proof_round(rounds, incumbent=state.best, lower=state.lower, deadline=setting.deadline - 0.3,
                              should_stop=lambda: member.solved() or _closed_by_reports(setting, state, member),
                              outside_lower=lambda: _listen(state, member, setting),
                              outbox=lambda news: _heard(setting, state, news, member))
    for objective, targets, origin in state.proof["plans"]:
        if is_connected(targets, setting.link_model) and state.best.offer(objective, targets, origin):
            member.send(incumbent=state.best)
    proven = min(state.proof["lower"], state.best.objective)
    closed = relative_gap(state.best.objective, proven) <= setting.options.gap_limit
    state.lower = max(state.lower, proven)
    if closed:
        member.stop()
        return _finish(setting, state, state.proof, alone=False)
    return None


def _listen(state: SolveState, member: ScipMember | None, setting: _SolveSetting) -> float:
    """Take what SCIP's process reported (at most every 50 ms): its connected plans and bounds; the bound."""
    now = time.perf_counter()
    if member is None or now - state.listened < 0.05:
        return state.lower
    state.listened = now
    for message in member.reports():
        _take(setting, state, message)
    return state.lower


def _take(setting: _SolveSetting, state: SolveState, message: dict[str, Any]) -> bool:
    """Keep a message's better connected plan and higher bound; True when the plan was kept."""
    incumbent = message.get("incumbent")
    # Never trusted: the rounds re-checked the plan, and it is re-checked here.
    kept = (incumbent is not None and incumbent.objective < state.best.objective
            and is_connected(incumbent.targets, setting.link_model)
            and state.best.offer(incumbent.objective, incumbent.targets, incumbent.source, incumbent.tree))
    if message.get("lower") is not None:
        state.lower = max(state.lower, min(float(message["lower"]), state.best.objective))
    return kept


def _heard(setting: _SolveSetting, state: SolveState, news: dict[str, Any], member: ScipMember) -> None:
    """A better plan or bound from this process's proof round, before it restarts: kept, and sent on."""
    if _take(setting, state, news):
        state.events.append((setting.elapsed(), state.best.objective, state.lower))
        member.send(incumbent=state.best)


def _closed_by_reports(setting: _SolveSetting, state: SolveState, member: ScipMember) -> bool:
    _listen(state, member, setting)
    return setting.closes(state)


def _search(setting: _SolveSetting, state: SolveState, oracle: Any, member: ScipMember | None, seconds: float,
            stall: float | None) -> Any:
    """One run of the tree search from the best plan and bound known; its plan, bound and figures are kept."""
    offset = setting.elapsed()
    try:
        searched = _searched(setting, state, oracle, member, seconds, stall)
    except _OutOfTime:
        searched = _cut_short(setting, state, oracle, offset)
    state.events += [(offset + elapsed, upper, bound) for elapsed, upper, bound in searched.trace]
    figures = state.tree_search
    figures.update({
        "J_s_m": searched.objective,
        "lower_bound_m": searched.lower_bound,
        "complete": searched.complete,
        "stopped_by": searched.stopped_by,
        "searches": figures["searches"] + 1,
        "nodes": figures["nodes"] + searched.nodes,
        "oracle_solves": oracle.solves,
        "wall_time_s": figures["wall_time_s"] + searched.wall_time_s,
    })
    if searched.objective < state.best.objective and is_connected(searched.positions, setting.link_model):
        state.best.offer(searched.objective, searched.positions, "tree search", np.asarray(searched.tree, dtype=int))
        if member is not None:
            member.send(incumbent=state.best)
    state.lower = max(state.lower, searched.lower_bound)
    state.tree_bound = max(state.tree_bound, searched.lower_bound)
    return searched


def _searched(setting: _SolveSetting, state: SolveState, oracle: Any, member: ScipMember | None, seconds: float,
              stall: float | None) -> Any:
    from solvers.tree_search import tree_branch_and_bound

    return tree_branch_and_bound(
        setting.positions,
        link_range=float(setting.link_model.range),
        upper_objective=state.best.objective,
        upper_positions=state.best.targets,
        upper_tree=[tuple(edge) for edge in state.best.spanning_tree().tolist()],
        lower_bound=state.tree_bound,
        gap_limit=setting.options.gap_limit,
        time_limit=seconds,
        # A search that has stopped improving is on a plateau of equal bounds: the merges
        # look for plans meanwhile, and alone SCIP's rounds (with the forest propagator)
        # get the time after them.
        stall_time=stall,
        should_stop=member.done if member is not None else None,
        oracle=oracle,
        # SCIP's reported bound: once it passes the search's own, the search stalls sooner.
        outside_bound=(lambda: _listen(state, member, setting)) if member is not None else None,
    )


def _cut_short(setting: _SolveSetting, state: SolveState, oracle: _TimedOracle, offset: float) -> Any:
    """What a search ended by the oracle's hard deadline leaves: the best plan it solved, no new bound."""
    from solvers.tree_search import TreeSearchOutcome

    objective, targets, tree = oracle.best_plan or (state.best.objective, state.best.targets, [])
    elapsed = setting.elapsed() - offset
    return TreeSearchOutcome(
        objective=objective, positions=targets, tree=tree, lower_bound=state.tree_bound, complete=False,
        stopped_by="time_limit", nodes=0, oracle_solves=oracle.solves, wall_time_s=elapsed,
        trace=[(elapsed, min(objective, state.best.objective), state.tree_bound)],
    )


def _merge(setting: _SolveSetting, state: SolveState, oracle: Any, member: ScipMember | None) -> None:
    """Randomized greedy merges, then ruins and merges from the best plan, for ``merges`` of the
    time limit; each better plan is kept and sent to SCIP. Sets ``state.merges``."""
    from solvers.merge_heuristic import LOCAL_REGION, randomized_merges, ruin_and_recreate

    options = setting.options
    seconds = min(options.merges * options.time_limit, setting.deadline - time.perf_counter() - 0.5)
    if seconds <= 0:
        return
    offset = time.perf_counter()
    # A quarter of the merges' time without a better construction, half of it without a
    # better ruin (5% and 10% of the time at the default share 0.2): a larger share, as
    # solvers.limits gives sparse remnants, is a longer search, not one cut short sooner.
    patience = max(0.25 * options.merges * options.time_limit, 1e-3)

    def found(objective: float, targets: np.ndarray, tree: list[tuple[int, int]]) -> None:
        # Only a plan that passes the exact re-check is kept or sent.
        if is_connected(targets, setting.link_model) and state.best.offer(
            objective, targets, "randomized merges", np.asarray(tree, dtype=int)
        ):
            state.events.append((setting.elapsed(), objective, state.lower))
            if member is not None:
                member.send(incumbent=state.best)

    if member is not None:
        def stop() -> bool:
            return member.done() or _closed_by_reports(setting, state, member)
    else:
        def stop() -> bool:
            return setting.closes(state)
    # The constructions find a good plan's neighbourhood within a few seconds; the ruins then
    # search it (module doc, "Why the ruins and the race").
    try:
        merged = randomized_merges(oracle, upper=state.best.objective, seconds=0.5 * seconds, seed=options.seed,
                                   patience=patience, should_stop=stop, on_improvement=found)
        constructions_s = time.perf_counter() - offset
        ruined = None
        left = seconds - constructions_s
        if left > 0 and not stop():
            # From 2 regions' worth of UAVs up, the ruins of one region at a time (the rest held):
            # their SOCPs stay small (issue 29: n = 100, 900 destroyed of 1,000, case 1: 164.5 m
            # against 169.0 m for the whole tree's ruins in 12 s of one core).
            region = LOCAL_REGION if setting.positions.shape[0] >= 2 * LOCAL_REGION else None
            ruined = ruin_and_recreate(oracle, objective=state.best.objective, targets=state.best.targets,
                                       tree=[tuple(edge) for edge in state.best.spanning_tree().tolist()],
                                       seconds=left, seed=options.seed, patience=2.0 * patience,
                                       should_stop=stop, on_improvement=found, region=region)
    except _OutOfTime:
        # Each better plan was kept as it was found (``found``).
        state.merges = {"stopped_by": "time_limit", "wall_time_s": time.perf_counter() - offset}
        return
    state.merges = {
        "constructions": merged.constructions,
        "abandoned": merged.abandoned,
        "improvements": [[round(seconds, 3), value] for seconds, value in merged.improvements],
        "J_s_m": merged.objective,
        "constructions_s": constructions_s,
        "ruins": ruined.constructions if ruined is not None else 0,
        "ruin_improvements": [] if ruined is None else [
            [round(constructions_s + seconds, 3), value] for seconds, value in ruined.improvements],
        "ruin_J_s_m": None if ruined is None else ruined.objective,
        "wall_time_s": time.perf_counter() - offset,
    }


def _proven_by_search(setting: _SolveSetting, state: SolveState, member: ScipMember | None) -> SolverResult:
    if member is not None:
        member.stop()
    return _without_scip(
        setting, state, state.lower,
        f"the tree search (and the merges) closed the gap in {state.tree_search['nodes']} nodes; SCIP was not needed",
        plan_source=state.best.source,
        lower_bound_name="tree-search" if state.lower > setting.a_priori_bound else setting.a_priori_name,
    )


def _scip(setting: _SolveSetting, state: SolveState, rounds: RoundSetting,
          member: ScipMember | None) -> tuple[dict[str, Any], bool]:
    """Step 3: SCIP's outcome (from its process, or run here), and whether SCIP ran alone."""
    if member is not None:
        # Past the deadline, the answer may take half the slack of the time limit.
        grace = max(ANSWER_GRACE_S, 0.5 * _slack_s(setting.options.time_limit))
        outcome = member.collect(setting.deadline, grace=grace)
        if outcome is not None:
            return outcome, False
        state.scip_process_error = member.failure
        for message in member.reports():  # its bounds and plans as it reported them, read to the last
            _take(setting, state, message)
        if setting.deadline - time.perf_counter() <= 1.0:
            return {"plans": [], "lower": state.lower, "rounds": [], "logs": [member.failure], "scip_gap": math.nan}, False
        # SCIP's process died early: its rounds run here, in the time left.
    # One oracle for all rounds: its cache of forest bounds carries over.
    outcome = scip_rounds(with_oracle(rounds), incumbent=state.best, lower=state.lower, deadline=setting.deadline)
    return outcome, True


def _finish(setting: _SolveSetting, state: SolveState, outcome: dict[str, Any], *, alone: bool) -> SolverResult:
    """The answer from SCIP's ``outcome``: its plans re-checked, the highest bound, the status."""
    for objective, targets, origin in outcome["plans"]:
        if objective < state.best.objective and is_connected(targets, setting.link_model):
            state.best.offer(objective, targets, origin)
    state.events += [(stamp - setting.wall_start, upper, bound) for stamp, upper, bound in outcome.get("events", ())]
    lower = max(state.lower, min(outcome["lower"], state.best.objective))
    gap = relative_gap(state.best.objective, lower)
    stopped_by_time = gap > setting.options.gap_limit and time.perf_counter() >= setting.deadline - 0.35
    if alone and math.isfinite(outcome["scip_gap"]):
        # Alone, SCIP's own gap of its last round is reported when larger (it always is
        # consistent with the bound); side by side, the other process's plan may be better.
        gap = max(gap, outcome["scip_gap"])
    scip_rounds_done = outcome["rounds"]
    status = solve_status(gap, setting.options.gap_limit, stopped_by_time=stopped_by_time,
                          round_statuses=[r["scip_status"] for r in scip_rounds_done])
    trace = anytime_trace(state.events, (setting.elapsed(), state.best.objective, lower))
    details = _details(setting, state, trace, plan_source=state.best.source,
                       **_scip_facts(scip_rounds_done, setting.positions.shape[0]))
    return finalize(
        setting.positions, state.best.targets, link_model=setting.link_model, status=status, lower_bound=lower,
        gap=gap, wall_time_s=time.perf_counter() - setting.start, solver="SCIP", formulation="misocp",
        log="\n".join(outcome["logs"]), lower_bound_name=_bound_name(setting, lower, state.tree_bound), details=details,
    )


def _bound_name(setting: _SolveSetting, lower: float, tree_bound: float) -> str:
    """Which part proved the final lower bound: SCIP's rounds, the tree search or the a-priori bound."""
    if lower > tree_bound:
        return "scip-dual-bound"
    if tree_bound > setting.a_priori_bound:
        return "tree-search"
    return setting.a_priori_name


def _scip_facts(rounds: list[dict[str, Any]], n: int) -> dict[str, Any]:
    """The facts of SCIP's rounds for :class:`MisocpDetails` (the last round's status and bounds)."""
    last = rounds[-1] if rounds else {}
    return {
        "scip_status": last.get("scip_status"),
        "scip_dual_bound_m": last.get("dual_bound"),
        "scip_gap": last.get("gap"),
        "scip_nodes": int(sum(r["nodes"] for r in rounds)),
        "scip_time_s": float(sum(r["time_s"] for r in rounds)),
        "scip_rounds": rounds,
        "candidate_pairs": last.get("candidate_pairs"),
        "all_pairs": n * (n - 1) // 2,
        "warm_start_accepted": last.get("warm_start_accepted"),
    }
