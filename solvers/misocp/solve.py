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
lower bound; ``info["lower_bound_name"]`` says which part proved it (``"scip-dual-bound"``,
``"tree-search"`` or the name of the a-priori bound), and ``info["a_priori_bound"]`` (with
``info["a_priori_bound_name"]``) keeps the bound of step 1 for comparison.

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

Anytime record. ``info["trace"]`` lists ``[elapsed_s, incumbent_m, bound_m]`` events: seconds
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
from solvers.result import SolverResult, Status, finalize, relative_gap
from solvers.tree_search import ForestOracle
from solvers.tree_socp import connected_result, improved_tree_socp

__all__ = ["solve_misocp", "resolve_options", "starting_plan", "TRACE_LIMIT"]

#: The longest stall of the tree search (seconds without 1% of its gap closed) before the
#: merges take over; 10% of the time limit below 60 s.
STALL_CAP_S = 6.0

#: The most events of ``info["trace"]`` (enough for a gap-over-time curve; a store keeps one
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
        plan), the best proven lower bound (``lower_bound``, proven by the part that
        ``info["lower_bound_name"]`` names) and the gap: the gap of the plan to that bound, or
        SCIP's own gap of its last full round when that is larger and SCIP ran alone.
        ``optimal`` only when the gap is closed to ``gap_limit``; ``time_limit`` when the time
        ran out, never ``optimal``. ``info`` also holds ``options`` (the whole
        :meth:`MisocpOptions.to_dict`), ``a_priori_bound`` and ``a_priori_bound_name`` (the bound
        of :mod:`solvers.bounds`), ``heuristic_objective``, ``processes`` (1 or 2 used),
        ``tree_search`` (the search's own figures), ``plan_source``, SCIP's ``scip_status``,
        ``scip_dual_bound``, ``scip_gap``, ``scip_nodes``, ``scip_time_s`` of the last round and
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
    >>> result.status.value, round(result.objective, 3)
    ('optimal', 80.0)
    """
    start = time.perf_counter()
    positions = as_positions(positions, "solve_misocp", min_count=2)
    options = resolve_options(options, overrides)
    check_solver()
    check_scip_params(options.scip_parameters)
    if is_connected(positions, link_model):
        return connected_result(positions, link_model=link_model, formulation="misocp", start=start)
    return _Solve(positions, link_model, options, start).run()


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


class _Solve:
    """One call of :func:`solve_misocp` past its checks: the incumbent, the bound, the facts."""

    def __init__(self, positions: np.ndarray, link_model: LinkModel, options: MisocpOptions, start: float) -> None:
        from solvers.bounds import best_lower_bound

        self.positions, self.link_model, self.options, self.start = positions, link_model, options, start
        self.deadline = start + options.time_limit
        # The wall-clock time of ``start``: SCIP's process stamps its events with time.time().
        self.wall_start = time.time() - (time.perf_counter() - start)
        self.a_priori_bound, self.a_priori_name = best_lower_bound(positions, link_model=link_model)
        heuristic = starting_plan(positions, link_model=link_model, lower_bound=self.a_priori_bound,
                                  time_limit=max(0.25 * options.time_limit, 1e-3))
        if heuristic.positions is None or not heuristic.connected:
            raise SolverError("The tree-SOCP heuristic gave no connected plan to start the MISOCP from.")
        edges = np.asarray(heuristic.info["edges"], dtype=int)
        self.best = Incumbent(heuristic.objective, heuristic.positions, edges, "tree-socp heuristic")
        self.lower = self.a_priori_bound if options.use_bounds else 0.0
        self.events: list[tuple[float, float, float]] = [(self._elapsed(), self.best.objective, self.lower)]
        # The proof round of this process, when it ran one beside SCIP's (see _tree_search).
        self.proof: dict[str, Any] | None = None
        # The bound proven in this process without SCIP (the a-priori bound, the tree search's);
        # self.lower also takes what SCIP's process reports.
        self.tree_bound = self.lower
        self.listened = -math.inf
        self.info: dict[str, Any] = {
            "a_priori_bound": self.a_priori_bound,
            "a_priori_bound_name": self.a_priori_name,
            "heuristic_objective": heuristic.objective,
            "options": options.to_dict(),
        }

    def _elapsed(self) -> float:
        return time.perf_counter() - self.start

    def _trace(self, objective: float, lower: float) -> list[list[float]]:
        """``info["trace"]``: the events so far and the final (objective, lower), merged."""
        events = sorted([*self.events, (self._elapsed(), objective, lower)], key=lambda event: event[0])
        merged: list[list[float]] = []
        upper, bound = math.inf, 0.0
        for elapsed, incumbent, proven in events:
            # Each part knows only its own plans and bounds; what holds at a moment is the best
            # of all parts so far (a bound is capped by the plan, as in _finish).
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

    def run(self) -> SolverResult:
        if self.options.shortcut and relative_gap(self.best.objective, self.a_priori_bound) <= self.options.gap_limit:
            return self._without_scip(
                self.a_priori_bound,
                "the tree-SOCP plan meets the a-priori lower bound; SCIP was not needed",
                lower_bound_name=self.a_priori_name,
            )
        setting = RoundSetting(self.positions, self.link_model, self.options, self.a_priori_bound)
        parallel = self.options.tree_search > 0 and parallel_workers(self.options.workers) == 2
        if parallel and self.deadline - time.perf_counter() < 2.0 * SCIP_PROCESS_START_S:
            # Its start-up would eat the time it has (the time limit holds start-ups too).
            parallel = False
            self.info["scip_process_skipped"] = (
                f"{self.deadline - time.perf_counter():.2f} s left, less than twice the start-up of SCIP's process")
        self.info["processes"] = 2 if parallel else 1
        member = None
        if parallel:
            member = ScipMember.start(setting, incumbent=self.best, lower=self.lower, seconds=self.deadline - time.perf_counter())
        if self.options.tree_search > 0:
            proven = self._tree_search(member, setting)
            if proven is not None:
                return proven
        if member is not None and self._closed():
            # A bound SCIP's process reported closed the gap with a plan it may not know yet:
            # its round ends now and it answers.
            member.halt()
        outcome, alone = self._scip(setting, member)
        if self.proof is not None:
            outcome = joined_outcomes(outcome, self.proof)
        return self._finish(outcome, alone=alone, tree_bound=self.tree_bound)

    def _without_scip(self, proven: float, log: str, **details: Any) -> SolverResult:
        # Clarabel's plans and certified bounds closed the gap: SCIP's answer is not needed.
        self.info["trace"] = self._trace(self.best.objective, proven)
        return finalize(
            self.positions,
            self.best.targets,
            link_model=self.link_model,
            status=Status.OPTIMAL,
            lower_bound=proven,
            wall_time_s=time.perf_counter() - self.start,
            solver="CLARABEL",
            formulation="misocp",
            log=log,
            info={**self.info, **details, "scip_status": None},
        )

    def _tree_search(self, member: ScipMember | None, setting: RoundSetting) -> SolverResult | None:
        """The tree search, and the randomized merges when it stalls; the proven answer when the gap closes, else None.

        Alone, the search gets ``tree_search`` of the time and stops on a stall; the merges
        then get ``merges`` of the time limit, and SCIP's rounds the rest. Beside SCIP, a
        search that stalls (when ``merges > 0``) hands ``merges`` of the time to the merges,
        whose plans SCIP's rounds are sent at once, and this process then runs the proof round
        until the end.
        """
        # One oracle for every phase: its cache of tree SOCPs carries over. Its hard deadline
        # leaves half the slack of the time limit for the rest of the solve.
        oracle = _TimedOracle(self.positions, float(self.link_model.range),
                              self.deadline + 0.5 * _slack_s(self.options.time_limit))
        self.info["tree_search"] = {"searches": 0, "nodes": 0, "wall_time_s": 0.0}
        # A stall: no 1% of the gap closed in 10% of the time, or in STALL_CAP_S seconds on
        # longer limits (else a long solve may never hand over to the merges).
        stall = max(min(0.1 * self.options.time_limit, STALL_CAP_S), 1e-3)
        remaining = self.deadline - time.perf_counter()
        if member is None:
            searched = self._search(oracle, None, max(self.options.tree_search * remaining, 1e-3), stall)
        else:
            searched = self._search(oracle, member, max(remaining - 0.3, 1e-3), stall if self.options.merges > 0 else None)
        if self._closed():
            return self._proven_by_search(member) if self.lower <= self.tree_bound else None
        if searched.stopped_by != "stall" or self.options.merges <= 0:
            return None
        if member is not None:
            member.send(lower=self.lower)
        self._merge(oracle, member)
        if self._closed():
            return self._proven_by_search(member) if self.lower <= self.tree_bound else None
        if member is None:
            return None
        # The search has stalled and the merges and ruins have had their time: this process's
        # core now tries to prove the incumbent (SCIP on t <= U / (1 + gap / 2)); the other one
        # races it with another SCIP seed, or raises the bound from below.
        self._listen(member)
        if self.options.proof_race:
            # The best plan was sent when it was found: SCIP's process reads it before its round.
            member.prove()
        if self.options.propagate:
            # Inside SCIP's propagator a raise would break SCIP's round: SCIP keeps its own time.
            oracle.hard_deadline = math.inf
            setting = dataclasses.replace(setting, oracle=oracle)
        self.proof = proof_round(setting, incumbent=self.best, lower=self.lower, deadline=self.deadline - 0.3,
                                 should_stop=lambda: member.solved() or self._closed_by_reports(member),
                                 outside_lower=lambda: self._listen(member),
                                 outbox=lambda news: self._heard(news, member))
        for objective, targets, origin in self.proof["plans"]:
            if is_connected(targets, self.link_model) and self.best.offer(objective, targets, origin):
                member.send(incumbent=self.best)
        if relative_gap(self.best.objective, min(self.proof["lower"], self.best.objective)) <= self.options.gap_limit:
            self.lower = max(self.lower, min(self.proof["lower"], self.best.objective))
            member.stop()
            return self._finish(self.proof, alone=False, tree_bound=self.tree_bound)
        self.lower = max(self.lower, min(self.proof["lower"], self.best.objective))
        return None

    def _listen(self, member: ScipMember | None) -> float:
        """Take what SCIP's process reported (at most every 50 ms): its connected plans and bounds; the bound."""
        now = time.perf_counter()
        if member is None or now - self.listened < 0.05:
            return self.lower
        self.listened = now
        for message in member.reports():
            self._take(message)
        return self.lower

    def _take(self, message: dict[str, Any]) -> bool:
        """Keep a message's better connected plan and higher bound; True when the plan was kept."""
        incumbent = message.get("incumbent")
        # Never trusted: the rounds re-checked the plan, and it is re-checked here.
        kept = (incumbent is not None and incumbent.objective < self.best.objective
                and is_connected(incumbent.targets, self.link_model)
                and self.best.offer(incumbent.objective, incumbent.targets, incumbent.source, incumbent.tree))
        if message.get("lower") is not None:
            self.lower = max(self.lower, min(float(message["lower"]), self.best.objective))
        return kept

    def _heard(self, news: dict[str, Any], member: ScipMember) -> None:
        """A better plan or bound from this process's proof round, before it restarts: kept, and sent on."""
        if self._take(news):
            self.events.append((self._elapsed(), self.best.objective, self.lower))
            member.send(incumbent=self.best)

    def _closed_by_reports(self, member: ScipMember) -> bool:
        self._listen(member)
        return self._closed()

    def _closed(self) -> bool:
        return relative_gap(self.best.objective, self.lower) <= self.options.gap_limit

    def _search(self, oracle: Any, member: ScipMember | None, seconds: float, stall: float | None) -> Any:
        """One run of the tree search from the best plan and bound known; its plan and bound are kept."""
        offset = self._elapsed()
        try:
            searched = self._searched(oracle, member, seconds, stall)
        except _OutOfTime:
            searched = self._cut_short(oracle, offset)
        self.events += [(offset + elapsed, upper, bound) for elapsed, upper, bound in searched.trace]
        figures = self.info["tree_search"]
        figures.update({
            "objective": searched.objective,
            "lower_bound": searched.lower_bound,
            "complete": searched.complete,
            "stopped_by": searched.stopped_by,
            "searches": figures["searches"] + 1,
            "nodes": figures["nodes"] + searched.nodes,
            "oracle_solves": oracle.solves,
            "wall_time_s": figures["wall_time_s"] + searched.wall_time_s,
        })
        if searched.objective < self.best.objective and is_connected(searched.positions, self.link_model):
            self.best.offer(searched.objective, searched.positions, "tree search", np.asarray(searched.tree, dtype=int))
            if member is not None:
                member.send(incumbent=self.best)
        self.lower = max(self.lower, searched.lower_bound)
        self.tree_bound = max(self.tree_bound, searched.lower_bound)
        return searched

    def _searched(self, oracle: Any, member: ScipMember | None, seconds: float, stall: float | None) -> Any:
        from solvers.tree_search import tree_branch_and_bound

        return tree_branch_and_bound(
            self.positions,
            link_range=float(self.link_model.range),
            upper_objective=self.best.objective,
            upper_positions=self.best.targets,
            upper_tree=[tuple(edge) for edge in self.best.spanning_tree().tolist()],
            lower_bound=self.tree_bound,
            gap_limit=self.options.gap_limit,
            time_limit=seconds,
            # A search that has stopped improving is on a plateau of equal bounds: the merges
            # look for plans meanwhile, and alone SCIP's rounds (with the forest propagator)
            # get the time after them.
            stall_time=stall,
            should_stop=member.done if member is not None else None,
            oracle=oracle,
            # SCIP's reported bound: once it passes the search's own, the search stalls sooner.
            outside_bound=(lambda: self._listen(member)) if member is not None else None,
        )

    def _cut_short(self, oracle: _TimedOracle, offset: float) -> Any:
        """What a search ended by the oracle's hard deadline leaves: the best plan it solved, no new bound."""
        from solvers.tree_search import TreeSearchOutcome

        objective, targets, tree = oracle.best_plan or (self.best.objective, self.best.targets, [])
        elapsed = self._elapsed() - offset
        return TreeSearchOutcome(
            objective=objective, positions=targets, tree=tree, lower_bound=self.tree_bound, complete=False,
            stopped_by="time_limit", nodes=0, oracle_solves=oracle.solves, wall_time_s=elapsed,
            trace=[(elapsed, min(objective, self.best.objective), self.tree_bound)],
        )

    def _merge(self, oracle: Any, member: ScipMember | None) -> None:
        """Randomized greedy merges, then ruins and merges from the best plan, for ``merges`` of the
        time limit; each better plan is kept and sent to SCIP."""
        from solvers.merge_heuristic import LOCAL_REGION, randomized_merges, ruin_and_recreate

        seconds = min(self.options.merges * self.options.time_limit, self.deadline - time.perf_counter() - 0.5)
        if seconds <= 0:
            return
        offset = time.perf_counter()
        # A quarter of the merges' time without a better construction, half of it without a
        # better ruin (5% and 10% of the time at the default share 0.2): a larger share, as
        # solvers.limits gives sparse remnants, is a longer search, not one cut short sooner.
        patience = max(0.25 * self.options.merges * self.options.time_limit, 1e-3)

        def found(objective: float, targets: np.ndarray, tree: list[tuple[int, int]]) -> None:
            # Only a plan that passes the exact re-check is kept or sent.
            if is_connected(targets, self.link_model) and self.best.offer(
                objective, targets, "randomized merges", np.asarray(tree, dtype=int)
            ):
                self.events.append((self._elapsed(), objective, self.lower))
                if member is not None:
                    member.send(incumbent=self.best)

        stop = (lambda: member.done() or self._closed_by_reports(member)) if member is not None else self._closed
        # The constructions find a good plan's neighbourhood within a few seconds; the ruins then
        # search it (module doc, "Why the ruins and the race").
        try:
            merged = randomized_merges(oracle, upper=self.best.objective, seconds=0.5 * seconds, seed=self.options.seed,
                                       patience=patience, should_stop=stop, on_improvement=found)
            constructions_s = time.perf_counter() - offset
            ruined = None
            left = seconds - constructions_s
            if left > 0 and not stop():
                # From 2 regions' worth of UAVs up, the ruins of one region at a time (the rest held):
                # their SOCPs stay small (issue 29: n = 100, 900 destroyed of 1,000, case 1: 164.5 m
                # against 169.0 m for the whole tree's ruins in 12 s of one core).
                region = LOCAL_REGION if self.positions.shape[0] >= 2 * LOCAL_REGION else None
                ruined = ruin_and_recreate(oracle, objective=self.best.objective, targets=self.best.targets,
                                           tree=[tuple(edge) for edge in self.best.spanning_tree().tolist()],
                                           seconds=left, seed=self.options.seed, patience=2.0 * patience,
                                           should_stop=stop, on_improvement=found, region=region)
        except _OutOfTime:
            # Each better plan was kept as it was found (``found``).
            self.info["merges"] = {"stopped_by": "time_limit", "wall_time_s": time.perf_counter() - offset}
            return
        self.info["merges"] = {
            "constructions": merged.constructions,
            "abandoned": merged.abandoned,
            "improvements": [[round(seconds, 3), value] for seconds, value in merged.improvements],
            "objective": merged.objective,
            "constructions_s": constructions_s,
            "ruins": ruined.constructions if ruined is not None else 0,
            "ruin_improvements": [] if ruined is None else [
                [round(constructions_s + seconds, 3), value] for seconds, value in ruined.improvements],
            "ruin_objective": None if ruined is None else ruined.objective,
            "wall_time_s": time.perf_counter() - offset,
        }

    def _proven_by_search(self, member: ScipMember | None) -> SolverResult:
        if member is not None:
            member.stop()
        return self._without_scip(
            self.lower,
            f"the tree search (and the merges) closed the gap in {self.info['tree_search']['nodes']} nodes; "
            "SCIP was not needed",
            plan_source=self.best.source,
            lower_bound_name="tree-search" if self.lower > self.a_priori_bound else self.a_priori_name,
        )

    def _scip(self, setting: RoundSetting, member: ScipMember | None) -> tuple[dict[str, Any], bool]:
        """SCIP's outcome (from its process, or run here), and whether SCIP ran alone."""
        if member is not None:
            # Past the deadline, the answer may take half the slack of the time limit.
            outcome = member.collect(self.deadline, grace=max(ANSWER_GRACE_S, 0.5 * _slack_s(self.options.time_limit)))
            if outcome is not None:
                return outcome, False
            self.info["scip_process_error"] = member.failure
            for message in member.reports():  # its bounds and plans as it reported them, read to the last
                self._take(message)
            if self.deadline - time.perf_counter() <= 1.0:
                return {"plans": [], "lower": self.lower, "rounds": [], "logs": [member.failure], "scip_gap": math.nan}, False
            # SCIP's process died early: its rounds run here, in the time left.
        # One oracle for all rounds: its cache of forest bounds carries over.
        outcome = scip_rounds(with_oracle(setting), incumbent=self.best, lower=self.lower, deadline=self.deadline)
        return outcome, True

    def _finish(self, outcome: dict[str, Any], *, alone: bool, tree_bound: float) -> SolverResult:
        for objective, targets, origin in outcome["plans"]:
            if objective < self.best.objective and is_connected(targets, self.link_model):
                self.best.offer(objective, targets, origin)
        self.events += [(stamp - self.wall_start, upper, bound) for stamp, upper, bound in outcome.get("events", ())]
        lower = max(self.lower, min(outcome["lower"], self.best.objective))
        gap = relative_gap(self.best.objective, lower)
        stopped_by_time = gap > self.options.gap_limit and time.perf_counter() >= self.deadline - 0.35
        if alone and math.isfinite(outcome["scip_gap"]):
            # Alone, SCIP's own gap of its last round is reported when larger (it always is
            # consistent with the bound); side by side, the other process's plan may be better.
            gap = max(gap, outcome["scip_gap"])
        rounds = outcome["rounds"]
        status = solve_status(gap, self.options.gap_limit, stopped_by_time=stopped_by_time,
                              round_statuses=[r["scip_status"] for r in rounds])
        self.info.update(_scip_facts(rounds, self.positions.shape[0]))
        self.info["plan_source"] = self.best.source
        self.info["lower_bound_name"] = self._bound_name(lower, tree_bound)
        self.info["trace"] = self._trace(self.best.objective, lower)
        return finalize(
            self.positions,
            self.best.targets,
            link_model=self.link_model,
            status=status,
            lower_bound=lower,
            gap=gap,
            wall_time_s=time.perf_counter() - self.start,
            solver="SCIP",
            formulation="misocp",
            log="\n".join(outcome["logs"]),
            info=self.info,
        )

    def _bound_name(self, lower: float, tree_bound: float) -> str:
        """Which part proved the final lower bound: SCIP's rounds, the tree search or the a-priori bound."""
        if lower > tree_bound:
            return "scip-dual-bound"
        if tree_bound > self.a_priori_bound:
            return "tree-search"
        return self.a_priori_name


def _scip_facts(rounds: list[dict[str, Any]], n: int) -> dict[str, Any]:
    """The JSON-ready facts of SCIP's rounds for ``info`` (the last round's status and bounds)."""
    last = rounds[-1] if rounds else {}
    return {
        "scip_status": last.get("scip_status"),
        "scip_dual_bound": last.get("dual_bound"),
        "scip_gap": last.get("gap"),
        "scip_nodes": int(sum(r["nodes"] for r in rounds)),
        "scip_time_s": float(sum(r["time_s"] for r in rounds)),
        "scip_rounds": rounds,
        "candidate_pairs": last.get("candidate_pairs"),
        "all_pairs": n * (n - 1) // 2,
        "warm_start_accepted": last.get("warm_start_accepted"),
    }
