"""How promptly time limits and stop requests are kept: the wall-clock promises that tests no longer time.

A test on a shared machine cannot assert a wall-clock bound (it fails under load for no fault of
the code), so the tests check these promises by events and counts (SCIP interrupted at its first
question, a client that exits although its trials sleep an hour, ...) and this script measures
the seconds, one row per promise:

* ``misocp-time-limit``: :func:`solvers.misocp.solve_misocp` on the 20-UAV benchmark instance
  seed 14 (about half a minute to prove), one and two processes, for each ``--limits``: the wall
  time of the call against its limit;
* ``scip-interrupt``: a SCIP round of the 30-UAV instance seed 90 (t <= 119 m, minutes alone)
  whose ``should_stop`` answers True: the seconds to return (model building included);
* ``scip-member-halt``: SCIP's spawned process of :mod:`solvers.misocp.parallel`, halted once it
  has reported a bound: the seconds from the halt to its answer;
* ``timed-trial-cap``: :func:`usnet_opt.campaign.estimate.timed_trial` of a 5 s sleep capped at
  0.2 s: the wall time of the call;
* ``swarm-refusal``: :func:`usnet_opt.swarm.generate_connected_swarm` of 10^8 UAVs at the paper's
  density, refused on its memory estimate: the seconds to the refusal;
* ``ctrl-c``: a local campaign client (two workers, trials sleeping an hour) sent SIGINT: the
  seconds to its exit.

The load average is printed with the rows: on a shared machine the figures include other jobs.

Examples
--------
    .venv/bin/python benchmarks/bench_promptness.py
    .venv/bin/python benchmarks/bench_promptness.py --only misocp-time-limit --limits 2 5 --markdown
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

#: A campaign client for ``ctrl-c`` (as the tests' conftest.CLIENT, reduced to what is timed).
CLIENT = """
import signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)
from usnet_opt.campaign import CampaignInterrupted, Trial, run_campaign
if __name__ == "__main__":
    trials = [Trial("sleepy", {"x": x, "sleep_s": 0.0 if x < 2 else 3600.0}, seed=x) for x in range(6)]
    try:
        run_campaign(trials, "usnet_opt.campaign.examples:sleepy", sys.argv[1], workers=2, progress=False)
    except CampaignInterrupted:
        sys.exit(130)
"""


def _instance(remaining: int, seed: int) -> np.ndarray:
    """The solver benchmarks' instance: seed s removes 200 - remaining of a seeded 200-UAV swarm."""
    from usnet_opt.swarm import generate_connected_swarm

    drop = np.random.default_rng(seed).choice(200, 200 - remaining, replace=False)
    return np.delete(generate_connected_swarm(200, seed=seed), drop, axis=0)


def _row(promise: str, setting: str, limit_s: float | None, measured_s: float) -> dict[str, Any]:
    over = None if limit_s is None else measured_s - limit_s
    return {"promise": promise, "setting": setting, "limit_s": limit_s, "measured_s": round(measured_s, 3),
            "over_s": None if over is None else round(over, 3), "load": round(os.getloadavg()[0], 2)}


def misocp_time_limit(limits: list[float]) -> list[dict[str, Any]]:
    from solvers.misocp import solve_misocp

    positions, rows = _instance(20, 14), []
    for limit in limits:
        for workers in (1, 2):
            start = time.perf_counter()
            result = solve_misocp(positions, time_limit=limit, workers=workers)
            rows.append(_row("misocp-time-limit", f"n=20 seed 14, {workers} process(es), {result.status.value}",
                             limit, time.perf_counter() - start))
    return rows


def _round_setting(remaining: int, seed: int) -> tuple[Any, float]:
    from solvers.bounds import best_lower_bound
    from solvers.misocp import MisocpOptions
    from solvers.misocp.parallel import with_oracle
    from solvers.misocp.rounds import RoundSetting
    from usnet_opt.links import DEFAULT_LINK_MODEL

    positions = _instance(remaining, seed)
    bound, _ = best_lower_bound(positions)
    return with_oracle(RoundSetting(positions, DEFAULT_LINK_MODEL, MisocpOptions(), bound)), bound


def scip_interrupt(_: list[float]) -> list[dict[str, Any]]:
    from solvers.misocp.rounds import scip_round

    setting, bound = _round_setting(30, 90)
    start = time.perf_counter()
    outcome = scip_round(setting, upper=119.0, lower=bound, warm=None, seconds=600.0, should_stop=lambda: True)
    return [_row("scip-interrupt", f"n=30 seed 90, t <= 119, {outcome['status']}", None, time.perf_counter() - start)]


def scip_member_halt(_: list[float]) -> list[dict[str, Any]]:
    from solvers.misocp.parallel import ScipMember
    from solvers.misocp.rounds import Incumbent
    from solvers.misocp.solve import starting_plan
    from usnet_opt.links import DEFAULT_LINK_MODEL

    setting, bound = _round_setting(20, 94)
    plan = starting_plan(setting.positions, link_model=DEFAULT_LINK_MODEL, lower_bound=bound, time_limit=60.0)
    member = ScipMember.start(setting, incumbent=Incumbent(plan.J_s_m, plan.targets, None, "heuristic"),
                              lower=bound, seconds=600.0)
    try:
        while not any("lower" in report for report in member.reports()):
            time.sleep(0.05)
        halted = time.perf_counter()
        member.halt()
        outcome = member.collect(halted + 600.0)
        answered = time.perf_counter() - halted
    finally:
        member.stop()
    closed = "no answer" if outcome is None else f"{len(outcome['rounds'])} rounds"
    return [_row("scip-member-halt", f"n=20 seed 94, {closed}", None, answered)]


def timed_trial_cap(_: list[float]) -> list[dict[str, Any]]:
    from usnet_opt.campaign.estimate import timed_trial

    start = time.perf_counter()
    out = timed_trial({"function": "usnet_opt.campaign.examples:sleepy", "parameters": {"x": 1, "sleep_s": 5.0},
                       "time_limit_s": 0.2}, seed=0)
    return [_row("timed-trial-cap", f"5 s sleep, {out['status']}", 0.2, time.perf_counter() - start)]


def swarm_refusal(_: list[float]) -> list[dict[str, Any]]:
    from usnet_opt.errors import InvalidParameterError
    from usnet_opt.swarm import generate_connected_swarm, paper_density_box

    start = time.perf_counter()
    try:
        generate_connected_swarm(100_000_000, box=paper_density_box(100_000_000))
        outcome = "generated"
    except InvalidParameterError:
        outcome = "refused"
    return [_row("swarm-refusal", f"10^8 UAVs, {outcome}", None, time.perf_counter() - start)]


def ctrl_c(_: list[float]) -> list[dict[str, Any]]:
    import sqlite3

    with tempfile.TemporaryDirectory(prefix="usnet-promptness-") as folder:
        store = Path(folder) / "r.sqlite"
        client = subprocess.Popen([sys.executable, "-c", CLIENT, str(store)], start_new_session=True,
                                  stderr=subprocess.DEVNULL)
        try:
            while True:  # the two quick trials are stored: the hour-long ones are running
                try:
                    with sqlite3.connect(store) as connection:
                        if connection.execute("SELECT COUNT(*) FROM trials").fetchone()[0] >= 2:
                            break
                except sqlite3.OperationalError:
                    pass
                time.sleep(0.05)
            time.sleep(0.5)
            start = time.perf_counter()
            os.killpg(client.pid, signal.SIGINT)
            client.wait(timeout=600)
            stopped = time.perf_counter() - start
        finally:
            try:
                os.killpg(client.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
    return [_row("ctrl-c", f"local, 2 workers, exit {client.returncode}", None, stopped)]


PROMISES: dict[str, Callable[[list[float]], list[dict[str, Any]]]] = {
    "misocp-time-limit": misocp_time_limit,
    "scip-interrupt": scip_interrupt,
    "scip-member-halt": scip_member_halt,
    "timed-trial-cap": timed_trial_cap,
    "swarm-refusal": swarm_refusal,
    "ctrl-c": ctrl_c,
}


def markdown(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table (for benchmarks/RESULTS.md)."""
    lines = ["| promise | setting | limit [s] | measured [s] | over the limit [s] | load |", "|---|---|---|---|---|---|"]
    for row in rows:
        limit = "" if row["limit_s"] is None else f"{row['limit_s']:g}"
        over = "" if row["over_s"] is None else f"{row['over_s']:+.2f}"
        lines.append(f"| {row['promise']} | {row['setting']} | {limit} | {row['measured_s']:.2f} | {over} | {row['load']:.1f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--only", nargs="+", choices=sorted(PROMISES), help="the promises to measure (default: all)")
    parser.add_argument("--limits", nargs="+", type=float, default=[2.0, 4.0], help="MISOCP time limits in seconds")
    output = parser.add_mutually_exclusive_group()
    output.add_argument("--json", action="store_true", help="print the rows as JSON")
    output.add_argument("--markdown", action="store_true", help="print the rows as a Markdown table")
    args = parser.parse_args(argv)
    rows = [row for name in (args.only or list(PROMISES)) for row in PROMISES[name](args.limits)]
    if args.json:
        print(json.dumps(rows, indent=2))
    elif args.markdown:
        print(markdown(rows))
    else:
        for row in rows:
            print(f"{row['promise']:18} {row['setting']:48} limit {row['limit_s']!s:>5} s  measured {row['measured_s']:7.2f} s"
                  f"  (load {row['load']:.1f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
