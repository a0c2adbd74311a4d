"""``usnet-opt swarm``: write a seeded, initially connected swarm to a positions file."""

from __future__ import annotations

import argparse

from usnet_opt.commands._common import OutputPath, add_command, add_link_model_argument, check_int_option, emit
from usnet_opt.errors import InvalidParameterError, option_message
from usnet_opt.swarm import POSITIONS_SUFFIXES

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``swarm`` parser."""
    parser = add_command(
        subparsers,
        "swarm",
        help="generate a seeded connected swarm (CSV x,y,z or .npy)",
        description=(
            "Draw N UAVs uniform in the box until the swarm is connected under the link model, and write "
            "their positions. Sizes whose generation cannot fit in the available memory are refused at once."
        ),
        examples=[
            "usnet-opt swarm --n 200 --seed 0 --out swarm.csv",
            "usnet-opt swarm --n 50 --box 300 300 30 --out small.npy --json",
        ],
    )
    parser.add_argument("--n", type=int, default=200, help="number of UAVs (default: %(default)s)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    parser.add_argument(
        "--box", type=float, nargs=3, default=(1000.0, 1000.0, 100.0), metavar=("X", "Y", "Z"),
        help="box sides in metres (default: 1000 1000 100)",
    )
    parser.add_argument("--out", required=True, help="output file (.csv or .npy)")
    parser.add_argument("--json", action="store_true", help="print a JSON summary")
    add_link_model_argument(parser)
    parser.set_defaults(func=run, outputs=(OutputPath("--out", suffixes=POSITIONS_SUFFIXES),))


def run(args: argparse.Namespace) -> int:
    """Generate the swarm and write it; returns the exit status."""
    from usnet_opt.links import link_model_from_name
    from usnet_opt.swarm import generate_connected_swarm, save_positions, swarm_memory_shortfall

    n = check_int_option(args.n, "--n", "swarm", minimum=1)
    box = tuple(args.box)
    if any(not side > 0 for side in box):
        raise InvalidParameterError(option_message("--box", "swarm", "three positive lengths", list(box)))
    link_model = link_model_from_name(args.link_model)
    shortfall = swarm_memory_shortfall(n, box=box, link_model=link_model)
    if shortfall is not None:
        raise InvalidParameterError(
            option_message("--n", "swarm", "small enough for the available memory", n, because=shortfall)
        )
    positions = generate_connected_swarm(n, box=box, link_model=link_model, seed=args.seed)
    path = save_positions(args.out, positions)
    emit(
        {"n": n, "seed": args.seed, "box_m": list(box), "out": str(path), "link_model": link_model.describe()},
        as_json=args.json,
        lines=[f"wrote {n} UAVs (seed {args.seed}) to {path}"],
    )
    return 0
