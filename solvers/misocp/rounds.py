"""SCIP's rounds on the MISOCP of problem P1: one round, and the bound-raising sequence.

One round (:func:`scip_round`) builds the model restricted to t_min <= t <= t_max
(:func:`solvers.misocp.formulation.build_misocp`), loads it into SCIP with its plugins and,
for a full round, the best plan known as a starting solution, and reads back SCIP's status,
bounds and plans (the raw SCIP plan, and the same tree re-solved by the tree SOCP, "polished").

Bound raising (``bisection=True``, the default). The big-M relaxation is weak (on 20-UAV
instances SCIP's dual bound hardly moves above the a-priori bound), but a model restricted to
t <= tau is much tighter: pairs farther apart than R + 2 tau are pruned and M is built on tau.
So :func:`scip_rounds`, after a short round (10% of the time) on the full model, runs rounds on
tau = LB + s (U - LB), s = 1/2 (halved, down to 1/8, after a round that times out without an
answer), until 75% of the time: SCIP proving the restricted model infeasible certifies LB = tau
(every plan with t <= tau would be a solution of it); a solution lowers U; a round's dual bound
D certifies min(D, tau) (plans with t <= tau have t >= D, the others t > tau). Then the full
model (t <= U, warm start) gets the remaining time. Each round's SCIP status, bounds, gap and
node count are kept in its summary (``info["scip_rounds"]`` of the result). Before each round
the ``inbox`` (when given) is read: plans and bounds found meanwhile by the other process of
:mod:`solvers.misocp.parallel` narrow [LB, U] before tau is chosen.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from usnet_opt.graph import is_connected
from usnet_opt.links import LinkModel

from solvers.misocp.formulation import build_misocp, recover_misocp, warm_start_vector
from solvers.misocp.options import MisocpOptions
from solvers.misocp.plugins import attach_cut_handler, attach_forest_propagator, attach_interrupt
from solvers.misocp.scip_bridge import ConicModel, add_warm_start, compile_for_scip, optimize, read_bounds
from solvers.result import relative_gap
from solvers.tree_socp import solve_tree_socp

__all__ = ["Incumbent", "PROOF_RESTART_GAIN", "RoundSetting", "joined_outcomes", "proof_round", "scip_round", "scip_rounds"]

#: The relative improvement on tau of a plan found by the proof round that restarts it on that
#: plan (:func:`proof_round`).
PROOF_RESTART_GAIN = 1e-3

#: Seconds per squared UAV count that building a round's model (cvxpy's formulation compiled for
#: SCIP) is assumed to take before a first round has been timed: about 0.25 s at n = 50 and 1 s
#: at n = 110 were measured on this project's 2-core machine at load 16, so 5e-5 n^2 (0.6 s at
#: n = 110) assumes a fair share of the machine. Later rounds use the longest build timed.
BUILD_S_PER_N2 = 5e-5

#: The fewest seconds of SCIP's own solving that make a round worth building: a round that
#: would get less before the deadline is not started (the time limit is a promise).
MIN_ROUND_SOLVE_S = 0.1

#: A plan found by a round: (J_s, targets, where it came from); not a :class:`usnet_opt.methods.base.Plan`.
RoundPlan = tuple[float, np.ndarray, str]


@dataclass
class Incumbent:
    """The best connected plan known: its J_s, targets, spanning tree (None: take its MST) and source."""

    objective: float
    targets: np.ndarray
    tree: np.ndarray | None
    source: str

    def offer(self, objective: float, targets: np.ndarray, source: str, tree: np.ndarray | None = None) -> bool:
        """Keep the plan if it is better; True when it was kept."""
        if objective < self.objective:
            self.objective, self.targets, self.tree, self.source = objective, targets, tree, source
            return True
        return False

    def spanning_tree(self) -> np.ndarray:
        """Spanning tree of links of the plan: its own ``tree`` when known, else its MST."""
        if self.tree is not None:
            return np.asarray(self.tree, dtype=int)
        from usnet_opt.graph import minimum_spanning_tree_edges

        return minimum_spanning_tree_edges(self.targets)[0]


@dataclass(frozen=True)
class RoundSetting:
    """What every round of one solve shares.

    Attributes
    ----------
    positions : ndarray (n, 3)
    link_model : LinkModel
        Its ``range`` is R.
    options : MisocpOptions
    a_priori_bound : float
        The bound of :mod:`solvers.bounds` (the polished plans' tree SOCPs are given it).
    oracle : solvers.tree_search.ForestOracle or None
        For the forest propagator; one for all rounds, so that its cache carries over.
    """

    positions: np.ndarray
    link_model: LinkModel
    options: MisocpOptions
    a_priori_bound: float
    oracle: Any = None


def scip_round(
    setting: RoundSetting,
    *,
    upper: float,
    lower: float,
    warm: tuple[np.ndarray, np.ndarray] | None,
    seconds: float,
    should_stop: Callable[[], bool] | None = None,
    restart_below: float | None = None,
    deadline: float | None = None,
) -> dict[str, Any]:
    """Build the MISOCP restricted to lower <= t <= upper, solve it with SCIP, read it back.

    Parameters
    ----------
    setting : RoundSetting
    upper, lower : float
        The round's bounds on t (``upper`` is also the forest propagator's threshold).
    warm : (targets, tree) or None
        A starting solution for SCIP.
    seconds : float
        SCIP's time limit.
    should_stop : callable, optional
        Polled after each node and LP; True interrupts the solve (:func:`attach_interrupt`).
    restart_below : float, optional
        Interrupt the solve as well once SCIP has a plan with t below this value (the proof
        round then starts again on that plan, :func:`proof_round`).
    deadline : float, optional
        ``time.perf_counter()`` value by which the round must end: SCIP gets at most what is
        left of it once the model is built (building it takes time of its own).

    Returns
    -------
    dict
        ``status`` (SCIP's), ``dual`` and ``gap`` (``inf`` when SCIP has none), ``plans`` (a list
        of (J_s, targets, origin) that pass the connectivity re-check), ``log`` and ``summary``
        (JSON-ready: ``t_max``, ``t_min``, ``scip_status``, ``dual_bound``, ``primal_bound``,
        ``gap``, ``nodes``, ``time_s``, ``build_s`` (building and compiling the model),
        ``candidate_pairs``, ``warm_start_accepted``).
    """
    options = setting.options
    started = time.perf_counter()
    problem, data = build_misocp(
        setting.positions,
        link_range=float(setting.link_model.range),
        upper_bound=upper,
        lower_bound=lower,
        prune=options.prune,
        connectivity=options.connectivity,
        two_hop="two-hop" in options.cuts,
        coupled_cones="coupled-cones" in options.cuts,
    )
    data["positions"] = setting.positions
    conic = compile_for_scip(problem)
    _attach_plugins(conic, data, setting, upper)
    interrupt = should_stop
    if restart_below is not None:
        model = conic.model

        def interrupt() -> bool:
            if should_stop is not None and should_stop():
                return True
            return model.getNSols() > 0 and model.getPrimalbound() < restart_below

    if interrupt is not None:
        attach_interrupt(conic.model, interrupt)
    warm_accepted = None
    if warm is not None:
        vector = warm_start_vector(data, conic.problem_data, warm[0], warm[1])
        if vector is not None:
            warm_accepted = add_warm_start(conic, vector)
    built = time.perf_counter()
    if deadline is not None:
        seconds = min(seconds, deadline - built)
    log = optimize(
        conic.model, seconds=seconds, gap_limit=options.gap_limit, scip_params=options.scip_parameters, verbose=options.verbose
    )
    status, dual_bound, scip_gap = read_bounds(conic.model)
    model = conic.model
    summary = {
        "t_max": float(upper),
        "t_min": float(lower),
        "scip_status": status,
        "dual_bound": dual_bound if math.isfinite(dual_bound) else None,
        "primal_bound": float(model.getPrimalbound()) if model.getNSols() > 0 else None,
        "gap": scip_gap if math.isfinite(scip_gap) else None,
        "nodes": int(model.getNNodes()),
        "time_s": float(model.getSolvingTime()),
        "build_s": built - started,
        "candidate_pairs": int(len(data["pairs"])),
        "warm_start_accepted": warm_accepted,
    }
    plans = _plans_of(conic, problem, data, setting)
    return {"status": status, "dual": dual_bound, "gap": scip_gap, "plans": plans, "log": log, "summary": summary}


def _attach_plugins(conic: ConicModel, data: dict[str, Any], setting: RoundSetting, threshold: float) -> None:
    y_vars = conic.columns_of(data["y"], len(data["pairs"]))
    if setting.options.connectivity == "cuts":
        attach_cut_handler(conic.model, y_vars, data["pairs"], setting.positions.shape[0])
    if setting.oracle is not None:
        attach_forest_propagator(conic.model, y_vars, data["pairs"], setting.oracle, threshold)


def _plans_of(conic: ConicModel, problem: Any, data: dict[str, Any], setting: RoundSetting) -> list[RoundPlan]:
    """SCIP's best plan and its tree re-solved by the tree SOCP, those that are connected."""
    model = conic.model
    if model.getNSols() == 0:
        return []
    best = model.getBestSol()
    raw, tree = recover_misocp(
        problem,
        data,
        np.array([model.getSolVal(best, v) for v in conic.variables]),
        objective=float(model.getSolObjVal(best)),
        chain=conic.chain,
        inverse_data=conic.inverse_data,
    )
    positions, link_model = setting.positions, setting.link_model
    plans: list[RoundPlan] = []
    if is_connected(raw, link_model):
        plans.append((float(np.linalg.norm(raw - positions, axis=1).max()), raw, "scip"))
    try:
        polished = solve_tree_socp(positions, tree, link_model=link_model, lower_bound=setting.a_priori_bound)
    except Exception:  # a broken incumbent tree must not lose the raw plan
        return plans
    if polished.connected:
        plans.append((polished.J_s_m, polished.targets, "scip polished by tree-socp"))
    return plans


class _Rounds:
    """The state of :func:`scip_rounds`: the incumbent, the proven bound and what each round said."""

    def __init__(self, setting: RoundSetting, incumbent: Incumbent, lower: float,
                 should_stop: Callable[[], bool] | None = None,
                 outbox: Callable[[dict[str, Any]], None] | None = None,
                 deadline: float = math.inf) -> None:
        self.setting = setting
        self.deadline = deadline
        # How long building a round's model takes: estimated from n until a round is timed.
        self.build_s = BUILD_S_PER_N2 * setting.positions.shape[0] ** 2
        self.should_stop = should_stop
        self.outbox = outbox
        self.reported = (incumbent.objective, lower)
        self.best = Incumbent(incumbent.objective, incumbent.targets, incumbent.tree, incumbent.source)
        self.lower = lower
        self.rounds: list[dict[str, Any]] = []
        self.logs: list[str] = []
        self.plans: list[RoundPlan] = []
        self.scip_gap = math.nan
        # The anytime record: (wall-clock time, best connected J_s, proven bound) after each
        # round. Wall-clock, because the rounds may run in another process, whose
        # perf_counter has another origin; only plans that pass the exact re-check count, as
        # the orchestrator keeps no other.
        self.connected_best = incumbent.objective
        self.events: list[tuple[float, float, float]] = []

    def read_inbox(self, inbox: Callable[[], list[dict[str, Any]]] | None) -> None:
        """Take the other process's better plans and higher bounds (they are proven there)."""
        if inbox is None:
            return
        for message in inbox():
            incumbent = message.get("incumbent")
            if incumbent is not None and self.best.offer(incumbent.objective, incumbent.targets, incumbent.source,
                                                         incumbent.tree):
                self.connected_best = min(self.connected_best, incumbent.objective)
            if message.get("lower") is not None:
                self.lower = max(self.lower, min(float(message["lower"]), self.best.objective))
        # What came from the other process is not reported back to it.
        self.reported = (min(self.reported[0], self.connected_best), max(self.reported[1], self.lower))

    def is_open(self) -> bool:
        return relative_gap(self.best.objective, self.lower) > self.setting.options.gap_limit

    def stopped(self) -> bool:
        """True once ``should_stop`` asks the rounds to end (the other process has closed the gap)."""
        return self.should_stop is not None and bool(self.should_stop())

    def has_room(self) -> bool:
        """Whether a round built now would still leave SCIP :data:`MIN_ROUND_SOLVE_S` before the deadline."""
        return self.deadline - time.perf_counter() >= self.build_s + MIN_ROUND_SOLVE_S

    def _run(self, *, upper: float, warm: tuple[np.ndarray, np.ndarray] | None, seconds: float,
             restart_below: float | None = None) -> dict[str, Any]:
        outcome = scip_round(self.setting, upper=upper, lower=self.lower, warm=warm, seconds=seconds,
                             should_stop=self.should_stop, restart_below=restart_below, deadline=self.deadline)
        self.build_s = max(self.build_s if self.rounds else 0.0, outcome["summary"]["build_s"])
        self.rounds.append(outcome["summary"])
        self.logs.append(outcome["log"])
        for objective, targets, origin in outcome["plans"]:
            self.plans.append((objective, targets, origin))
            self.best.offer(objective, targets, origin)
            if objective < self.connected_best and is_connected(targets, self.setting.link_model):
                self.connected_best = objective
        return outcome

    def _note(self) -> None:
        self.events.append((time.time(), self.connected_best, self.lower))
        if self.outbox is None:
            return
        message: dict[str, Any] = {}
        if self.lower > self.reported[1]:
            message["lower"] = self.lower
        # Only plans that passed the exact re-check are reported (the others stay SCIP's own).
        if self.connected_best < self.reported[0] and self.best.objective == self.connected_best:
            message["incumbent"] = Incumbent(self.best.objective, self.best.targets, self.best.tree, self.best.source)
        if message:
            self.reported = (min(self.reported[0], self.connected_best), max(self.reported[1], self.lower))
            self.outbox(message)

    def full_round(self, seconds: float) -> None:
        upper = self.best.objective
        warm = (self.best.targets, self.best.spanning_tree()) if self.setting.options.warm_start else None
        outcome = self._run(upper=upper, warm=warm, seconds=seconds)
        # min(., upper): a (numerically) "infeasible" full model must not certify +inf.
        self.lower = max(self.lower, min(outcome["dual"], upper))
        self.scip_gap = outcome["gap"]
        self._note()

    def restricted_round(self, tau: float, seconds: float, restart_below: float | None = None) -> bool:
        """A round on t <= tau; True when it ended without an answer (the step should shrink)."""
        outcome = self._run(upper=tau, warm=None, seconds=seconds, restart_below=restart_below)
        self.scip_gap = math.nan  # SCIP's gap of a restricted model is not the gap of P1
        if outcome["status"] == "infeasible":
            self.lower = max(self.lower, tau)
            self._note()
            return False
        # Every plan with t <= tau has t >= the round's dual bound; the others t > tau.
        self.lower = max(self.lower, min(outcome["dual"], tau))
        self._note()
        return not outcome["plans"] and outcome["status"] not in ("optimal", "gaplimit")

    def raise_bound(self, scip_start: float, scip_budget: float, inbox: Callable[[], list[dict[str, Any]]] | None) -> None:
        # Rounds until 75% of the budget, each with a third of what is left of that (at least
        # 10% of the budget); a round that times out without an answer halves the step towards
        # LB, down to 1/8, and one that times out at 1/8 doubles the next round's time.
        bisection_deadline = scip_start + 0.75 * scip_budget
        step, longer = 0.5, 0.0
        while True:
            self.read_inbox(inbox)
            if not self.is_open() or self.stopped():
                break
            remaining = bisection_deadline - time.perf_counter()
            if remaining < 0.3 or not self.has_room():
                break
            tau = self.lower + step * (self.best.objective - self.lower)
            seconds = min(remaining, max(remaining / 3.0, 0.1 * scip_budget, longer))
            if self.restricted_round(tau, seconds):
                if step <= 0.125:
                    # The same tau again with no more time would end as this round did.
                    longer = 2.0 * seconds
                step = max(0.5 * step, 0.125)

    def proof(self, deadline: float, outside_lower: Callable[[], float] | None = None,
              inbox: Callable[[], list[dict[str, Any]]] | None = None) -> None:
        """The proof round of :func:`proof_round` until ``deadline``, restarted on each better plan."""
        gap_limit = self.setting.options.gap_limit
        restarts = restart = self.setting.options.proof_restarts
        while True:
            self.read_inbox(inbox)
            if outside_lower is not None and self.rounds:
                # Proven elsewhere (the other process's rounds): each restart's model starts there.
                self.lower = max(self.lower, min(float(outside_lower()), self.best.objective))
            if not self.is_open() or self.stopped():
                return
            seconds = deadline - time.perf_counter()
            if seconds <= 0.3 or not self.has_room():
                return
            before = self.best.objective
            tau = before / (1.0 + 0.5 * gap_limit)
            self.restricted_round(tau, seconds, restart_below=tau * (1.0 - PROOF_RESTART_GAIN) if restart else None)
            self.rounds[-1]["proof_round"] = True
            if self.rounds[-1]["scip_status"] != "userinterrupt":
                return
            # Interrupted for a better plan (or by should_stop, which the loop reads): a plan
            # that failed the re-check leaves the best unchanged, and one last round then runs
            # without restarts, so the loop ends.
            restart = restarts and self.best.objective < before * (1.0 - PROOF_RESTART_GAIN)

    def outcome(self) -> dict[str, Any]:
        return {"plans": self.plans, "lower": self.lower, "rounds": self.rounds, "logs": self.logs,
                "scip_gap": self.scip_gap, "closed": not self.is_open(), "events": self.events,
                "incumbent": self.best}


def scip_rounds(
    setting: RoundSetting,
    *,
    incumbent: Incumbent,
    lower: float,
    deadline: float,
    inbox: Callable[[], list[dict[str, Any]]] | None = None,
    outbox: Callable[[dict[str, Any]], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> dict[str, Any]:
    """SCIP's rounds of one solve (module doc, "Bound raising") until ``deadline``.

    Parameters
    ----------
    setting : RoundSetting
    incumbent : Incumbent
        The best plan known (U); it is not changed.
    lower : float
        The proven lower bound so far (LB).
    deadline : float
        ``time.perf_counter()`` value at which the rounds must end: a round starts only when
        building its model (timed, or estimated by :data:`BUILD_S_PER_N2` before the first) leaves
        SCIP :data:`MIN_ROUND_SOLVE_S` of it, and SCIP gets only what is left once it is built.
    inbox : callable, optional
        Returns the messages (``{"incumbent": Incumbent}`` and/or ``{"lower": float}``) that
        arrived since it was last called; read before every round.
    outbox : callable, optional
        Called after a round that raised the bound or found a better connected plan, with
        ``{"lower": float}`` and/or ``{"incumbent": Incumbent}`` (the other process's inbox).
    should_stop : callable, optional
        Polled inside SCIP and between rounds: True interrupts the round and ends the rounds.

    Returns
    -------
    dict
        ``plans`` found (J_s, targets, origin), the proven lower bound ``lower``, each round's
        ``rounds`` summary and ``logs``, ``scip_gap`` (SCIP's gap of the last round when it was
        a full one, else nan), ``closed`` (the gap is closed to ``gap_limit``), ``events``
        ((``time.time()``, best connected J_s, proven bound) after each round) and
        ``incumbent``, the best plan the rounds knew at the end (theirs or the inbox's).
    """
    state = _Rounds(setting, incumbent, lower, should_stop=should_stop, outbox=outbox, deadline=deadline)
    bisection = setting.options.bisection
    if not state.has_room():
        # Building a model would pass the deadline: no round at all (the time limit is a promise).
        return state.outcome()
    # A short round on the full model first: small instances are solved outright.
    scip_start = time.perf_counter()
    scip_budget = max(deadline - scip_start, 1e-2)
    state.full_round(max((0.1 if bisection else 1.0) * scip_budget, 1e-2))
    if bisection:
        state.raise_bound(scip_start, scip_budget, inbox)
        state.read_inbox(inbox)
        remaining = deadline - time.perf_counter()
        if state.is_open() and not state.stopped() and remaining > 0.3 and state.has_room():
            state.full_round(remaining)
    return state.outcome()


def proof_round(
    setting: RoundSetting,
    *,
    incumbent: Incumbent,
    lower: float,
    deadline: float,
    should_stop: Callable[[], bool] | None = None,
    outside_lower: Callable[[], float] | None = None,
    outbox: Callable[[dict[str, Any]], None] | None = None,
    inbox: Callable[[], list[dict[str, Any]]] | None = None,
) -> dict[str, Any]:
    """A round on t <= tau = U / (1 + gap_limit / 2), until ``deadline``: the proof of the incumbent.

    SCIP proving it infeasible proves U optimal within the gap (half of it: a dual bound a hair
    below tau, or a plan a hair below U, still closes it); a plan it finds is better than
    U; otherwise its dual bound D certifies min(D, tau). It is the top-down half of two
    processes' work (:func:`solvers.misocp.solve_misocp` runs it beside the bisection of
    :func:`scip_rounds` from below, once the tree search has stalled). Returns what
    :func:`scip_rounds` returns.

    Restarts (``options.proof_restarts``, off by default). Once SCIP has a plan with t below
    tau (1 - :data:`PROOF_RESTART_GAIN`), the
    round is interrupted and a new one starts on that plan's tau: its model prunes more pairs
    and has a smaller big-M, and it only has to prove infeasibility, where the first one had to
    close a gap under a plan with a looser model (measurements: :mod:`solvers.misocp.solve`,
    "Restarts of the proof round"). Each restart also starts from the highest bound proven so
    far, ``outside_lower()`` included when given (a bound proven elsewhere, e.g. by the other
    process's rounds). The loop ends: each restart lowers the best plan by at least that gain,
    and a round interrupted for a plan that failed the connectivity re-check is followed by one
    last round without restarts. ``outbox`` (as in :func:`scip_rounds`) hears of each better
    connected plan and higher bound after each round, so a restart's plan is known at once.
    ``inbox`` (as in :func:`scip_rounds`) is read before each round starts.
    """
    state = _Rounds(setting, incumbent, lower, should_stop=should_stop, outbox=outbox, deadline=deadline)
    state.proof(deadline, outside_lower, inbox)
    return state.outcome()


def joined_outcomes(first: dict[str, Any], second: dict[str, Any]) -> dict[str, Any]:
    """Two outcomes of :func:`scip_rounds` or :func:`proof_round` (one process's in turn, or two
    processes'), as one: their plans, rounds, logs and events, and the higher bound."""
    joined = {
        "plans": first["plans"] + second["plans"],
        "lower": max(first["lower"], second["lower"]),
        "rounds": first["rounds"] + second["rounds"],
        "logs": first["logs"] + second["logs"],
        # SCIP's gap of a last full round is not the gap of the two together.
        "scip_gap": math.nan,
        "events": list(first.get("events", ())) + list(second.get("events", ())),
        "closed": bool(first.get("closed") or second.get("closed")),
    }
    if "incumbent" in second:
        joined["incumbent"] = second["incumbent"]
    return joined
