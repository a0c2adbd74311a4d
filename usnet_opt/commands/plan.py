"""``usnet-opt plan``: answer a one-off destruction (problem P1) with target positions."""

from __future__ import annotations

import argparse

from typing import Any

from usnet_opt.commands._common import (
    MIN_UAVS,
    add_link_model_argument,
    elapsed_progress,
    emit,
    seconds_since_start,
    step_progress,
    time_limit_left,
)
from usnet_opt.commands._methods import add_method_arguments, method_from_args


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``plan`` parser (its ``--out`` is checked before any work starts)."""
    from usnet_opt.commands._common import OutputPath, add_command, add_seed_argument
    from usnet_opt.swarm import POSITIONS_SUFFIXES

    parser = add_command(
        subparsers,
        "plan",
        help="plan target positions for the remaining UAVs (J_s, connectivity, wall time)",
        description=(
            "Read the remaining UAVs' positions, run a planner (crmgc, gco, cen, gcn2017, mst-socp, misocp, nlp, "
            "or any controller flown until connected) and print the largest displacement J_s, whether the plan "
            "is connected (re-checked by the core graph code), whether a fallback was used, and the wall time."
        ),
        examples=[
            "usnet-opt simulate --positions swarm.csv --destroy 100 --breaking --method cen --out-remaining remaining.csv",
            "usnet-opt plan --positions remaining.csv --method crmgc --json --out targets.csv",
            "usnet-opt plan --positions remaining.csv --method misocp --time-limit 60 --json",
        ],
        exit_one="the plan is not connected (the swarm is not healed); the targets are still written",
    )
    parser.add_argument("--positions", required=True, help="remaining UAVs' positions (CSV x,y,z or .npy)")
    add_method_arguments(parser)
    add_seed_argument(parser, help="random seed (default: 0)")
    parser.add_argument("--out", default=None, help="write the targets here (CSV x,y,z or .npy)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar of long plans")
    add_link_model_argument(parser)
    parser.set_defaults(func=run, outputs=(OutputPath("--out", suffixes=POSITIONS_SUFFIXES),))


def run(args: argparse.Namespace) -> int:
    from usnet_opt.links import link_model_from_name
    from usnet_opt.swarm import load_positions, save_positions

    positions = load_positions(args.positions, min_count=MIN_UAVS, option="--positions")
    link_model = link_model_from_name(args.link_model)
    # --time-limit is the command's wall time: the solver gets what start-up has left of it.
    left = time_limit_left(args.time_limit, "--time-limit", "plan")
    method = method_from_args(args, time_limit=left)
    before_solve = seconds_since_start()
    plan = _plan_with_progress(method, positions, link_model=link_model, seed=args.seed, enabled=not args.no_progress)
    payload = plan.to_dict()
    payload["n"] = int(positions.shape[0])
    payload["link_model"] = link_model.describe()
    if args.time_limit is not None:
        payload["time_limit_s"] = args.time_limit
        payload["solver_time_limit_s"] = left
        payload["time_before_solve_s"] = before_solve
    if args.out:
        payload["out"] = str(save_positions(args.out, plan.targets))
    lines = [
        f"method:            {plan.method}",
        f"remaining UAVs:    {positions.shape[0]}",
        f"J_s (max displ.):  {plan.J_s_m:.3f} m",
        f"connected:         {'yes' if plan.connected else 'NO (not healed)'}",
        f"fallback used:     {plan.info.get('fallback_used', 'n/a')}",
    ]
    if plan.solver is not None:
        solver = plan.solver
        gap = "unknown" if solver.gap == float("inf") else f"{solver.gap:.2e}"
        lines += [
            f"solver status:     {solver.status} ({solver.solver}, {solver.formulation})",
            f"lower bound:       {solver.lower_bound_m:.3f} m ({solver.lower_bound_name or 'solver'})",
            f"gap:               {gap}",
        ]
    lines.append(f"wall time:         {plan.wall_time_s:.3f} s")
    if args.out:
        lines.append(f"targets written to {payload['out']}")
    emit(payload, as_json=args.json, lines=lines)
    return 0 if plan.connected else 1


def _plan_with_progress(method: Any, positions: Any, *, link_model: Any, seed: int, enabled: bool) -> Any:
    """Plan, with a bar on stderr once the plan takes more than 2 s: a controller's flown steps,
    or a planner's seconds against its time limit."""
    from usnet_opt.methods.base import Controller
    from usnet_opt.params import MotionParameters
    from usnet_opt.sim.planning import plan_with

    description = f"plan {method.name}"
    if isinstance(method, Controller):
        bar = step_progress(MotionParameters().horizon_steps, description=description, unit="step", enabled=enabled)
        try:
            return plan_with(method, positions, link_model=link_model, seed=seed,
                             progress=bar.update if bar is not None else None)
        finally:
            if bar is not None:
                bar.close()
    limit = getattr(getattr(method, "options", method), "time_limit", None)
    with elapsed_progress(limit, description=description, enabled=enabled):
        return plan_with(method, positions, link_model=link_model, seed=seed)
