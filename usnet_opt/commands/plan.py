"""``usnet-opt plan``: answer a one-off destruction (problem P1) with target positions."""

from __future__ import annotations

import argparse

from usnet_opt.commands._common import add_link_model_argument, emit
from usnet_opt.commands._methods import add_method_arguments, method_from_args


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "plan",
        help="plan target positions for the remaining UAVs (J_s, connectivity, wall time)",
        description=(
            "Read the remaining UAVs' positions, run a planner (crmgc, gco, cen, gcn2017, mst-socp, misocp, nlp, "
            "or any controller flown until connected) and print the largest displacement J_s, whether the plan "
            "is connected (re-checked by the core graph code), whether a fallback was used, and the wall time."
        ),
    )
    parser.add_argument("--positions", required=True, help="remaining UAVs' positions (CSV x,y,z or .npy)")
    add_method_arguments(parser)
    parser.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    parser.add_argument("--out", default=None, help="write the targets here (CSV x,y,z or .npy)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_link_model_argument(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from usnet_opt.links import link_model_from_name
    from usnet_opt.methods.base import Controller
    from usnet_opt.sim.simulator import controller_plan
    from usnet_opt.swarm import load_positions, save_positions

    positions = load_positions(args.positions)
    link_model = link_model_from_name(args.link_model)
    method = method_from_args(args)
    if hasattr(method, "plan"):
        plan = method.plan(positions, link_model=link_model, seed=args.seed)
    elif isinstance(method, Controller):
        plan = controller_plan(method, positions, link_model=link_model, seed=args.seed)
    else:  # pragma: no cover - every registered method is one of the two kinds
        raise TypeError(f"method {args.method!r} can neither plan nor control")
    payload = plan.to_dict()
    payload["n"] = int(positions.shape[0])
    payload["link_model"] = link_model.describe()
    if args.out:
        payload["out"] = str(save_positions(args.out, plan.targets))
    lines = [
        f"method:            {plan.method}",
        f"remaining UAVs:    {positions.shape[0]}",
        f"J_s (max displ.):  {plan.max_displacement:.3f} m",
        f"connected:         {'yes' if plan.connected else 'NO (not healed)'}",
        f"fallback used:     {payload.get('fallback_used', 'n/a')}",
    ]
    for key in ("status", "lower_bound", "gap"):
        if key in payload:
            lines.append(f"{key + ':':<19}{payload[key]}")
    lines.append(f"wall time:         {plan.wall_time_s:.3f} s")
    if args.out:
        lines.append(f"targets written to {payload['out']}")
    emit(payload, as_json=args.json, lines=lines)
    return 0 if plan.connected else 1
