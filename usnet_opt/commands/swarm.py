"""``usnet-opt swarm``: write a seeded, initially connected swarm to a positions file."""

from __future__ import annotations

import argparse

from usnet_opt.commands._common import (
    OutputPath,
    add_command,
    add_link_model_argument,
    add_seed_argument,
    check_int_option,
    emit,
)
from usnet_opt._validation import COORDINATE_LIMIT_M
from usnet_opt.errors import DestructionNotFoundError, InvalidParameterError, option_message
from usnet_opt.swarm import GENERATION_METHODS, POSITIONS_SUFFIXES, REJECTION_LIMIT

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``swarm`` parser."""
    parser = add_command(
        subparsers,
        "swarm",
        help="generate a seeded connected swarm (CSV x,y,z or .npy)",
        description=(
            "Write the positions of N UAVs in the box, connected under the link model. Without --box the box "
            "holds them at the paper's density, 200 UAVs per 1000 x 1000 x 100 m (x and y scaled by "
            "sqrt(N / 200), so N = 200 gives the paper's box). Up to "
            f"{REJECTION_LIMIT} UAVs they are drawn uniform until the swarm is connected (method 'rejection'); "
            "beyond, one uniform draw has the UAVs outside its largest component moved next to it (method "
            "'joined'). Sizes whose generation cannot fit in the available memory are refused at once."
        ),
        examples=[
            "usnet-opt swarm --n 200 --seed 0 --out swarm.csv",
            "usnet-opt swarm --n 10000 --out large.npy",
            "usnet-opt swarm --n 50 --box 300 300 30 --out small.npy --json",
        ],
    )
    parser.add_argument("--n", type=int, default=200, help="number of UAVs (default: %(default)s)")
    add_seed_argument(parser, help="random seed (default: 0)")
    parser.add_argument(
        "--box", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
        help="box sides in metres (default: the paper's density for --n, 1000 1000 100 at N = 200 and "
             "7071 7071 100 at N = 10000)",
    )
    parser.add_argument(
        "--method", choices=GENERATION_METHODS, default="auto",
        help=f"construction: 'rejection' (uniform draws until connected), 'joined' (one uniform draw, minority "
             f"components moved next to the largest) or 'auto' (rejection up to {REJECTION_LIMIT} UAVs, joined "
             f"beyond; default)",
    )
    parser.add_argument("--out", required=True, help="output file (.csv or .npy)")
    parser.add_argument("--json", action="store_true", help="print a JSON summary")
    add_link_model_argument(parser)
    parser.set_defaults(func=run, outputs=(OutputPath("--out", suffixes=POSITIONS_SUFFIXES),))


def run(args: argparse.Namespace) -> int:
    """Generate the swarm and write it; returns the exit status."""
    from usnet_opt.links import link_model_from_name
    from usnet_opt.swarm import generate_connected_swarm, paper_density_box, save_positions, swarm_memory_shortfall

    n = check_int_option(args.n, "--n", "swarm", minimum=1)
    box = paper_density_box(n) if args.box is None else tuple(args.box)
    if any(not 0 < side <= COORDINATE_LIMIT_M for side in box):
        raise InvalidParameterError(option_message(
            "--box", "swarm", f"three positive lengths of at most {COORDINATE_LIMIT_M:,.0f} m (the coordinate bound "
            f"of positions files)", list(box)))
    link_model = link_model_from_name(args.link_model)
    shortfall = swarm_memory_shortfall(n, box=box, link_model=link_model, method=args.method)
    if shortfall is not None:
        raise InvalidParameterError(
            option_message("--n", "swarm", "small enough for the available memory", n, because=shortfall)
        )
    try:
        positions = generate_connected_swarm(n, box=box, link_model=link_model, seed=args.seed, method=args.method)
    except DestructionNotFoundError as exc:
        raise DestructionNotFoundError(
            f"No connected swarm of {n} UAVs in a box of {' x '.join(f'{side:g}' for side in box)} m with link range "
            f"{link_model.range:g} m was found in the seeded draws of --seed {args.seed} (--method rejection); use "
            f"more UAVs (--n), a smaller --box, a longer --link-model range, or --method joined."
        ) from exc
    path = save_positions(args.out, positions)
    emit(
        {"n": n, "seed": args.seed, "box_m": list(box), "out": str(path), "method": args.method,
         "link_model": link_model.describe()},
        as_json=args.json,
        lines=[f"wrote {n} UAVs (seed {args.seed}) to {path}"],
    )
    return 0
