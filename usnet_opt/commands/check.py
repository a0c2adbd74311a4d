"""``usnet-opt check``: re-check a plan of problem P1 made anywhere and certify how good it is.

The command-line twin of :func:`validation.check.check_plan` (imported when the command runs:
the command line is the one place where ``usnet_opt`` reaches up to ``validation``).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from usnet_opt.commands._common import (
    MIN_UAVS,
    add_command,
    add_link_model_argument,
    add_seed_argument,
    elapsed_progress,
    emit,
    time_limit_left,
)
from usnet_opt.commands._instances import add_speed_argument, check_speed, recovery_bracket_lines

__all__ = ["register", "run"]

#: Human output lists this many missing links; ``--json`` lists them all.
_SHOWN_LINKS = 10


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``check`` parser."""
    parser = add_command(
        subparsers,
        "check",
        help="re-check a plan made anywhere: connectivity, J_s, certified bound and gap, a verdict",
        description=(
            "Read the remaining UAVs' positions and a plan's targets (one per UAV, same order), made by any "
            "method or program, and report: connectivity re-checked under the link model (if not connected, the "
            "components and the cheapest missing links between them), J_s (the largest displacement) and the "
            "mean displacement, the best certified lower bound on the optimal J_s of problem P1 and the plan's "
            "gap to it, optionally the exact MISOCP's optimum or proven bound (up to 50 UAVs), and a one-line "
            "verdict."
        ),
        examples=[
            "usnet-opt plan --positions remaining.csv --method crmgc --out targets.csv",
            "usnet-opt check --positions remaining.csv --targets targets.csv",
            "usnet-opt check --positions remaining.csv --targets targets.npy --exact-time-limit 30 --json",
            "usnet-opt check --positions remaining.csv --targets targets.csv --speed 1",
        ],
        exit_one="the plan is not connected (the swarm is not healed)",
    )
    parser.add_argument("--positions", required=True, help="remaining UAVs' positions (CSV x,y,z or .npy)")
    parser.add_argument("--targets", required=True, help="the plan's target of each UAV, same order (CSV x,y,z or .npy)")
    parser.add_argument(
        "--exact-time-limit", type=float, default=None, metavar="S",
        help="also run the exact MISOCP (at most 50 UAVs; skipped beyond), the whole command within S seconds, "
        "start-up included",
    )
    add_seed_argument(parser, help="seed of the projection bound's random directions (default: 0)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar of the exact solve")
    add_speed_argument(parser)
    add_link_model_argument(parser)
    parser.set_defaults(func=run, parameter_options={"exact_time_limit": "--exact-time-limit"})


def run(args: argparse.Namespace) -> int:
    """Check the plan and print the report; returns 0 when connected, 1 when not."""
    from usnet_opt.errors import InvalidPositionsError, option_message
    from usnet_opt.links import link_model_from_name
    from usnet_opt.swarm import load_positions
    from validation.check import EXACT_MAX_N, check_plan

    speed = check_speed(args, "check")
    positions = load_positions(args.positions, min_count=MIN_UAVS, option="--positions")
    targets = load_positions(args.targets, label="targets file", option="--targets")
    if targets.shape != positions.shape:
        raise InvalidPositionsError(
            option_message("--targets", "check", f"a file of {positions.shape[0]} targets, one per UAV of "
                           f"'--positions' ({args.positions!r})", args.targets,
                           because=f"it holds {targets.shape[0]} targets")
        )
    link_model = link_model_from_name(args.link_model)
    # Only a solve that will run gets a bar (the bounds take milliseconds).
    solving = args.exact_time_limit is not None and 2 <= positions.shape[0] <= EXACT_MAX_N
    # --exact-time-limit is the command's wall time: the MISOCP gets what start-up has left of it.
    left = time_limit_left(args.exact_time_limit, "--exact-time-limit", "check")
    with elapsed_progress(args.exact_time_limit, description="check (MISOCP)", enabled=solving and not args.no_progress):
        record = check_plan(positions, targets, link_model=link_model, exact_time_limit=left, seed=args.seed)
    payload, lines = record.to_dict(), _lines(record)
    if speed is not None:
        proven = [record.lower_bound_m] + ([record.exact.lower_bound_m] if record.exact is not None else [])
        bound = max(value for value in proven if math.isfinite(value))
        bracket, bracket_lines = recovery_bracket_lines(bound, record.J_s_m if record.connected else None, speed)
        payload["recovery"] = bracket
        lines[-1:-1] = bracket_lines
    emit(payload, as_json=args.json, lines=lines)
    return 0 if record.connected else 1


def _lines(record: Any) -> list[str]:
    """The human-readable report of a :class:`validation.check.PlanCheck`."""
    model = record.link_model
    kind = model.get("kind", "link model") + (f" {model['form']}" if "form" in model else "")
    components = len(record.components)
    lines = [
        f"remaining UAVs:    {record.n}",
        f"link model:        {kind}, R = {record.link_range_m:.1f} m",
    ]
    if record.connected:
        lines.append("connected:         yes")
    else:
        sizes = ", ".join(str(len(members)) for members in record.components[:_SHOWN_LINKS])
        more = ", ..." if components > _SHOWN_LINKS else ""
        lines.append(f"connected:         NO: {components} components (sizes {sizes}{more})")
        lines.append(f"missing links:     {len(record.missing_links)} (the cheapest set that joins the components)")
        for link in record.missing_links[:_SHOWN_LINKS]:
            pair = f"UAV {link.uav_i} - UAV {link.uav_j}:"
            lines.append(f"  {pair:<17}{link.distance_m:.3f} m ({link.excess_m:.3f} m too long)")
        if len(record.missing_links) > _SHOWN_LINKS:
            lines.append(f"  ... and {len(record.missing_links) - _SHOWN_LINKS} more (--json lists them all)")
    lines += [
        f"J_s (max displ.):  {record.J_s_m:.3f} m",
        f"mean displacement: {record.mean_displacement_m:.3f} m",
        f"lower bound:       {record.lower_bound_m:.3f} m ({record.lower_bound_name}, certified)",
        f"gap:               {_gap_text(record.gap)}",
    ]
    if record.exact is not None:
        exact = record.exact
        lines += [
            f"MISOCP:            {exact.status} in {exact.wall_time_s:.1f} s: plan {exact.J_s_m:.3f} m, "
            f"proven bound {exact.lower_bound_m:.3f} m ({exact.lower_bound_name or 'solver'})",
            f"gap to MISOCP:     {_gap_text(exact.plan_gap)}",
        ]
    elif record.exact_skipped is not None:
        lines.append(f"MISOCP:            {record.exact_skipped}")
    lines.append(f"verdict:           {record.verdict}")
    return lines


def _gap_text(gap: float | None) -> str:
    if gap is None:
        return "n/a (the plan is not connected)"
    if gap == float("inf"):
        return "unknown (the bound is 0 m)"
    return f"{gap:.2e} (|J_s - bound| / bound)"
