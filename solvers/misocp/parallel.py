"""SCIP's rounds in a spawned process, side by side with the tree search of the parent.

With two cores (``workers=2``) :func:`solvers.misocp.solve_misocp` runs the branch and bound
over spanning trees of :mod:`solvers.tree_search` in its own process and SCIP's rounds
(:func:`solvers.misocp.rounds.scip_rounds`) in a :class:`ScipMember`, for the whole time limit;
each is stronger on other instances (the search on steady progress, SCIP on plateaus of equal
bounds), and each stops the other when it proves the optimum. The parent sends SCIP's process
what it learns on the way (:meth:`ScipMember.send`: a better plan, a higher proven bound), which
its rounds read between rounds, so that their bisection works on the tightest interval known;
and SCIP's process reports back after each round that raised its bound or found a better plan
(:meth:`ScipMember.reports`), so that the parent's search knows when SCIP's bound has passed its
own, and the merges and the proof round start from SCIP's plans too.
"""

from __future__ import annotations

import dataclasses
import os
import time
from typing import Any

from solvers.misocp.rounds import Incumbent, RoundSetting, joined_outcomes, proof_round, scip_rounds

__all__ = ["ANSWER_GRACE_S", "SCIP_PROCESS_START_S", "parallel_workers", "ScipMember", "with_oracle"]

#: What starting SCIP's process costs before its first round: a spawned interpreter that imports
#: NumPy, SciPy, cvxpy and PySCIPOpt and unpickles the setting. Measured on this project's 2-core
#: machine: about 0.6 s alone, 1.3 s at load 9. :func:`solvers.misocp.solve_misocp` starts the
#: process only when the time left pays for it twice; with less, one process does everything.
SCIP_PROCESS_START_S = 1.0

#: SCIP's process ends its rounds this long before the deadline, so that its answer is there by
#: it; the parent waits at least this long past the deadline for the answer once it has asked the
#: process to end its round (:meth:`ScipMember.halt`), then gives up on it and keeps its own result.
ANSWER_GRACE_S = 0.25


def parallel_workers(workers: int | None) -> int:
    """1 or 2 processes for :func:`solvers.misocp.solve_misocp` (``None``: 2 where two cores are free).

    Examples
    --------
    >>> parallel_workers(1)
    1
    """
    if workers is not None:
        return workers
    import multiprocessing

    # A daemonic process may not start children; a campaign's pool worker (which sets
    # USNET_OPT_SOLVER_PROCESSES=1) has siblings that already use the other cores.
    if multiprocessing.current_process().daemon or os.environ.get("USNET_OPT_SOLVER_PROCESSES") == "1":
        return 1
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return 2 if cores >= 2 else 1


def with_oracle(setting: RoundSetting) -> RoundSetting:
    """The setting with a fresh forest oracle when the options ask for the propagator."""
    if not setting.options.propagate:
        return setting
    from solvers.tree_search import ForestOracle

    return dataclasses.replace(setting, oracle=ForestOracle(setting.positions, float(setting.link_model.range)))


def _drain(news: Any) -> list[dict[str, Any]]:
    """The parent's messages so far (none waits)."""
    import queue

    messages = []
    while True:
        try:
            messages.append(news.get_nowait())
        except queue.Empty:
            return messages


#: The seed shift of the SCIP process's proof round (:meth:`ScipMember.prove`), added to the
#: user's ``randomization/randomseedshift``: the two proof rounds of a race differ in it alone.
RACE_SEED_SHIFT = 1


def _raced_setting(setting: RoundSetting) -> RoundSetting:
    """The setting of the SCIP process's proof round: SCIP's random seed shifted by :data:`RACE_SEED_SHIFT`."""
    parameters = setting.options.scip_parameters
    shift = int(parameters.get("randomization/randomseedshift", 0)) + RACE_SEED_SHIFT
    options = setting.options.with_changes(scip_params={**parameters, "randomization/randomseedshift": shift})
    return dataclasses.replace(setting, options=options)


def _race(setting: RoundSetting, bisected: dict[str, Any], news: Any, reports: Any, halted: Any,
          deadline: float) -> dict[str, Any]:
    """The proof round of :meth:`ScipMember.prove` after the bisection's ``bisected`` outcome, joined to it."""
    proof = proof_round(_raced_setting(setting), incumbent=bisected["incumbent"], lower=bisected["lower"],
                        deadline=deadline, should_stop=halted.is_set, outbox=reports.put, inbox=lambda: _drain(news))
    for summary in proof["rounds"]:
        summary["raced"] = True
    return joined_outcomes(bisected, proof)


def _scip_member_main(channel: Any, solved: Any, halted: Any, proving: Any, news: Any, reports: Any,
                      payload: dict[str, Any]) -> None:
    """Entry point of the SCIP process of :class:`ScipMember` (runs :func:`scip_rounds`, then maybe a proof round)."""
    # Reports are advice (the answer on ``channel`` holds every bound and plan): an exit must not
    # wait on a parent that has stopped reading them.
    reports.cancel_join_thread()
    try:
        # The oracle is built here: its cache lives in this process.
        setting = with_oracle(payload["setting"])
        deadline = time.perf_counter() + (payload["wall_deadline"] - time.time())
        outcome = scip_rounds(setting, incumbent=payload["incumbent"], lower=payload["lower"], deadline=deadline,
                              inbox=lambda: _drain(news), outbox=reports.put,
                              should_stop=lambda: halted.is_set() or proving.is_set())
        if proving.is_set() and not halted.is_set() and not outcome["closed"] and deadline - time.perf_counter() > 0.3:
            outcome = _race(setting, outcome, news, reports, halted, deadline)
        outcome.pop("incumbent", None)
        channel.put({"ok": True, **outcome})
        if outcome["closed"]:
            solved.set()
    except BaseException as exc:  # reported to the parent, which keeps the tree search's answer
        channel.put({"ok": False, "error": f"{type(exc).__name__}: {exc}"})


class ScipMember:
    """SCIP's rounds in a spawned process; the parent polls :meth:`done` and calls :meth:`collect`."""

    def __init__(self, process: Any, channel: Any, event: Any, halted: Any, proving: Any, news: Any,
                 reports: Any) -> None:
        self.process, self.channel, self.event, self.halted, self.proving = process, channel, event, halted, proving
        self.news, self.reports_queue = news, reports
        self.failure = ""

    @classmethod
    def start(cls, setting: RoundSetting, *, incumbent: Incumbent, lower: float, seconds: float) -> ScipMember:
        """Spawn the process: its rounds start from ``incumbent`` and ``lower`` and get ``seconds``."""
        import multiprocessing

        context = multiprocessing.get_context("spawn")
        channel, news, reports = context.Queue(), context.Queue(), context.Queue()
        event, halted, proving = context.Event(), context.Event(), context.Event()
        payload = {
            "setting": dataclasses.replace(setting, oracle=None),
            "incumbent": incumbent,
            "lower": lower,
            # Wall-clock time: perf_counter's origin differs between processes. Its rounds end a
            # grace before the parent's deadline, so that their answer is there at it.
            "wall_deadline": time.time() + seconds - ANSWER_GRACE_S,
        }
        process = context.Process(target=_scip_member_main,
                                  args=(channel, event, halted, proving, news, reports, payload), daemon=True)
        process.start()
        return cls(process, channel, event, halted, proving, news, reports)

    def send(self, *, incumbent: Incumbent | None = None, lower: float | None = None) -> None:
        """Tell SCIP's rounds of a better connected plan or a higher proven lower bound."""
        message: dict[str, Any] = {}
        if incumbent is not None:
            # A copy: the queue pickles it later, on its own thread, and the caller's Incumbent
            # changes in place when a better plan is offered.
            message["incumbent"] = Incumbent(incumbent.objective, incumbent.targets, incumbent.tree, incumbent.source)
        if lower is not None:
            message["lower"] = float(lower)
        if message and self.process.is_alive():
            self.news.put(message)

    def reports(self) -> list[dict[str, Any]]:
        """What SCIP's rounds reported since the last call (``{"lower": float}``, ``{"incumbent": Incumbent}``)."""
        return _drain(self.reports_queue)

    def prove(self) -> None:
        """Ask SCIP's rounds to leave their bisection for a proof round of the best plan they know
        (SCIP's seed shifted by :data:`RACE_SEED_SHIFT`), until the time limit or :meth:`halt`."""
        self.proving.set()

    def halt(self) -> None:
        """Ask SCIP's rounds to end now (their round is interrupted) and answer with what they have."""
        self.halted.set()

    def done(self) -> bool:
        """What the tree search polls: stop when SCIP has proven the optimum or has died."""
        return self.event.is_set() or not self.process.is_alive()

    def solved(self) -> bool:
        """True once SCIP's rounds have closed the gap (a died process is not solved)."""
        return self.event.is_set()

    def stop(self) -> None:
        """End the process (terminate, then kill)."""
        if self.process.is_alive():
            self.process.terminate()
        self.process.join(5.0)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(1.0)

    def collect(self, deadline: float, grace: float = ANSWER_GRACE_S) -> dict[str, Any] | None:
        """The process's outcome, waiting until ``deadline``; then it is asked to end its round
        (:meth:`halt`) and given ``grace`` seconds more to answer.

        None when it failed or did not answer in time (still starting up, or stuck in SCIP);
        :attr:`failure` then says why. What it reported on the way stays in :meth:`reports`.
        """
        message = self._wait(deadline, grace)
        self.stop()
        if not message.get("ok"):
            self.failure = message.get("error", "unknown failure")
            return None
        return message

    def _wait(self, deadline: float, grace: float) -> dict[str, Any]:
        import queue

        while True:
            try:
                return self.channel.get(timeout=0.05)
            except queue.Empty:
                pass
            now = time.perf_counter()
            if now >= deadline and not self.halted.is_set():
                self.halt()  # its round is interrupted and it answers with what it has
            if not self.process.is_alive():
                try:  # it may have answered just before ending
                    return self.channel.get(timeout=0.5)
                except queue.Empty:
                    return {
                        "ok": False,
                        "error": f"SCIP's process ended without an answer (exit code {self.process.exitcode}); "
                        "a script that calls solve_misocp needs an `if __name__ == \"__main__\":` guard "
                        "for its spawned process, or workers=1",
                    }
            if now > deadline + grace:
                return {"ok": False, "error": "SCIP's process gave no answer by the time limit"}
