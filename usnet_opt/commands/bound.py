"""``usnet-opt bound``: the best certified lower bound on the optimum of problem P1.

Prints the largest of the certified lower bounds of :mod:`solvers.bounds` (each proved in its
docstring) on the smallest possible largest displacement J_s that reconnects the remaining
UAVs, and which bound gave it.
"""

from __future__ import annotations

import argparse

from usnet_opt.commands._common import MIN_UAVS, add_command, add_link_model_argument, add_seed_argument, emit

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``bound`` parser."""
    parser = add_command(
        subparsers,
        "bound",
        help="best certified lower bound on the optimal J_s of problem P1, and which bound gave it",
        description=(
            "Read the remaining UAVs' positions and print the best certified lower bound on the optimal "
            "largest displacement J_s (problem P1): the MST-bottleneck cut bound, the projection bound, or 0 "
            "when the swarm is already connected."
        ),
        examples=[
            "usnet-opt simulate --positions swarm.csv --destroy 100 --breaking --method cen --out-remaining remaining.csv",
            "usnet-opt bound --positions remaining.csv --json",
        ],
    )
    parser.add_argument("--positions", required=True, help="remaining UAVs' positions (CSV x,y,z or .npy)")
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

    positions = load_positions(args.positions, min_count=MIN_UAVS, option="--positions")
    link_model = link_model_from_name(args.link_model)
    start = time.perf_counter()
    report = lower_bounds(positions, link_model=link_model, seed=args.seed)
    elapsed = time.perf_counter() - start
    payload = {
        **report.to_dict(),
        "n": int(positions.shape[0]),
        "link_model": link_model.describe(),
        "wall_time_s": elapsed,
    }
    lines = [
        f"remaining UAVs:    {positions.shape[0]}",
        f"lower bound:       {report.value:.6f} m",
        f"given by:          {report.name}",
    ]
    lines += [f"  {name + ':':<17}{value:.6f} m" for name, value in report.bounds.items()]
    lines.append(f"wall time:         {elapsed:.3f} s")
    emit(payload, as_json=args.json, lines=lines)
    return 0
