"""``usnet-opt bound``: the best certified lower bound on the optimum of problem P1.

Prints the largest of the certified lower bounds of :mod:`solvers.bounds` (each proved in its
docstring) on the smallest possible largest displacement J_s that reconnects the remaining
UAVs, and which bound gave it.
"""

from __future__ import annotations

import argparse

from usnet_opt.commands._common import MIN_UAVS, add_command, add_link_model_argument, add_seed_argument, emit
from usnet_opt.commands._instances import (
    add_instance_set_arguments,
    add_speed_argument,
    check_speed,
    instance_case,
    recovery_bracket_lines,
)

__all__ = ["register", "run"]

#: Seconds of the improved MST-SOCP plan behind ``--speed``'s upper end.
_PLAN_TIME_LIMIT_S = 5.0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``bound`` parser."""
    parser = add_command(
        subparsers,
        "bound",
        help="best certified lower bound on the optimal J_s of problem P1, and which bound gave it",
        description=(
            "Read the remaining UAVs' positions and print the best certified lower bound on the optimal "
            "largest displacement J_s (problem P1): the MST-bottleneck cut bound, the projection bound, the relay "
            "bound, the star bound, or 0 "
            "when the swarm is already connected. With --speed V it also prints the bracket on the best possible "
            "recovery step: no method reconnects before ceil(bound / V) steps, and the improved MST-SOCP plan "
            "(at most 5 s, re-checked connected) flown straight reconnects by ceil(J_s / V). --instance-set NAME "
            "--destroyed D --case K reads a case of a peer's benchmark instead of --positions."
        ),
        examples=[
            "usnet-opt simulate --positions swarm.csv --destroy 100 --breaking --method cen --out-remaining remaining.csv",
            "usnet-opt bound --positions remaining.csv --json",
            "usnet-opt bound --instance-set morphica-n1000 --destroyed 900 --case 0 --speed 1",
        ],
    )
    parser.add_argument("--positions", default=None, help="remaining UAVs' positions (CSV x,y,z or .npy)")
    add_instance_set_arguments(parser)
    add_speed_argument(parser)
    add_seed_argument(parser, help="seed of the projection bound's random directions (default: 0)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_link_model_argument(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Compute and print the bounds; returns the exit status."""
    import time

    from solvers.bounds import lower_bounds
    from usnet_opt.links import link_model_from_name
    from usnet_opt.swarm import load_positions

    from usnet_opt.errors import InvalidParameterError

    speed = check_speed(args, "bound")
    found = instance_case(args, "bound")
    if (found is None) == (args.positions is None):
        raise InvalidParameterError("usnet-opt bound needs exactly one of --positions FILE and --instance-set NAME.")
    if found is not None:
        benchmark, case = found
        positions, link_model = benchmark.remaining(case), benchmark.link_model()
    else:
        positions = load_positions(args.positions, min_count=MIN_UAVS, option="--positions")
        link_model = link_model_from_name(args.link_model)
    start = time.perf_counter()
    report = lower_bounds(positions, link_model=link_model, seed=args.seed)
    payload = {
        **report.to_dict(),
        "n": int(positions.shape[0]),
        "link_model": link_model.describe(),
    }
    if found is not None:
        payload["instance"] = found[1].to_dict()
    lines = [
        f"remaining UAVs:    {positions.shape[0]}" + (f" ({found[0].name}, {found[1].destroyed_count} destroyed, case "
                                                      f"{found[1].case})" if found else ""),
        f"lower bound:       {report.value:.6f} m",
        f"given by:          {report.name}",
    ]
    lines += [f"  {name + ':':<17}{value:.6f} m" for name, value in report.bounds.items()]
    if speed is not None:
        plan_J_s = _plan_J_s(positions, link_model, report.value)
        bracket, bracket_lines = recovery_bracket_lines(report.value, plan_J_s, speed)
        payload.update(bracket, plan_J_s_m=plan_J_s)
        lines += [f"MST-SOCP plan J_s:  {plan_J_s:.6f} m", *bracket_lines]
    elapsed = time.perf_counter() - start
    payload["wall_time_s"] = elapsed
    lines.append(f"wall time:         {elapsed:.3f} s")
    emit(payload, as_json=args.json, lines=lines)
    return 0


def _plan_J_s(positions, link_model, bound: float) -> float:
    """J_s of the MST-SOCP plan, re-checked connected (the bound itself when the swarm is connected)."""
    from solvers.planners import MSTSOCPPlanner
    from usnet_opt.errors import SolverError

    if bound == 0.0:
        return 0.0
    # The improvement heuristic's short budget: a tight upper end at a command's cost.
    plan = MSTSOCPPlanner(improve=True, time_limit=_PLAN_TIME_LIMIT_S).plan(positions, link_model=link_model)
    if not plan.connected:
        raise SolverError("The MST-SOCP plan of usnet-opt bound --speed failed the connectivity re-check.")
    return float(plan.J_s_m)
