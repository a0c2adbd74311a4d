"""``usnet-opt swarm``: write a seeded, initially connected swarm to a positions file."""

from __future__ import annotations

import argparse

from usnet_opt.commands._common import add_link_model_argument, emit


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "swarm",
        help="generate a seeded connected swarm (CSV x,y,z or .npy)",
        description="Draw N UAVs uniform in the box until the swarm is connected under the link model.",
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
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from usnet_opt.links import link_model_from_name
    from usnet_opt.swarm import generate_connected_swarm, save_positions

    link_model = link_model_from_name(args.link_model)
    positions = generate_connected_swarm(args.n, box=tuple(args.box), link_model=link_model, seed=args.seed)
    path = save_positions(args.out, positions)
    emit(
        {"n": args.n, "seed": args.seed, "box_m": list(args.box), "out": str(path), "link_model": link_model.describe()},
        as_json=args.json,
        lines=[f"wrote {args.n} UAVs (seed {args.seed}) to {path}"],
    )
    return 0
