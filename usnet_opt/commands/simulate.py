"""``usnet-opt simulate``: fly a method through a one-off or general UED."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from usnet_opt.commands._common import add_link_model_argument, emit
from usnet_opt.commands._methods import add_method_arguments, method_from_args
from usnet_opt.errors import DataFileError, InvalidParameterError


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "simulate",
        help="simulate the self-healing after a one-off UED (J_s) or a general UED scenario (J_c)",
        description=(
            "One-off UED: --destroy K (random, seeded; with --breaking only draws that disconnect the swarm) or "
            "--destroy-indices FILE. General UED: --scenario NAME (general-01..general-10) or --scenario-file FILE."
        ),
    )
    parser.add_argument("--positions", required=True, help="initial swarm (CSV x,y,z or .npy)")
    ued = parser.add_mutually_exclusive_group(required=True)
    ued.add_argument("--destroy", type=int, metavar="K", help="destroy K random UAVs at t = 0")
    ued.add_argument("--destroy-indices", metavar="FILE", help="file of UAV indices to destroy at t = 0 (JSON list or one per line)")
    ued.add_argument("--scenario", metavar="NAME", help="a shipped general-UED scenario, e.g. general-01")
    ued.add_argument("--scenario-file", metavar="FILE", help="a JSON scenario file (first scenario, or --scenario-name)")
    parser.add_argument("--scenario-name", default=None, help="which scenario of --scenario-file to run")
    parser.add_argument("--breaking", action="store_true", help="with --destroy: only destructions that break connectivity")
    add_method_arguments(parser)
    parser.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    parser.add_argument("--horizon", type=int, default=None, help="time steps T (default 450 or the scenario's)")
    parser.add_argument(
        "--information", choices=("global", "monitoring"), default="global",
        help="what the UAVs know: true positions, or the monitoring mechanism's databases (default: %(default)s)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_link_model_argument(parser)
    parser.set_defaults(func=run)


def _read_indices(path: str) -> list[int]:
    file = Path(path)
    try:
        text = file.read_text()
    except OSError as exc:
        raise DataFileError(f"The indices file {path!r} could not be read: {exc}") from exc
    try:
        if text.lstrip().startswith("["):
            values = json.loads(text)
        else:
            values = [int(token) for token in text.replace(",", " ").split()]
        return [int(v) for v in values]
    except (ValueError, TypeError) as exc:
        raise DataFileError(f"The indices file {path!r} must hold integers: {exc}") from exc


def run(args: argparse.Namespace) -> int:
    from usnet_opt.links import link_model_from_name
    from usnet_opt.sim.simulator import simulate
    from usnet_opt.sim.ued import destroy_breaking, destroy_random, load_scenario_file, scenario_by_name
    from usnet_opt.swarm import load_positions

    positions = load_positions(args.positions)
    link_model = link_model_from_name(args.link_model)
    method = method_from_args(args)
    destroyed = scenario = None
    if args.destroy is not None:
        if args.breaking:
            destroyed = destroy_breaking(positions, args.destroy, link_model=link_model, seed=args.seed)
        else:
            destroyed = destroy_random(positions.shape[0], args.destroy, seed=args.seed)
    elif args.destroy_indices:
        destroyed = np.asarray(_read_indices(args.destroy_indices), dtype=int)
    elif args.scenario:
        scenario = scenario_by_name(args.scenario)
    else:
        scenarios = load_scenario_file(args.scenario_file)
        if args.scenario_name:
            matches = [s for s in scenarios if s.name == args.scenario_name]
            if not matches:
                raise InvalidParameterError(
                    f"The 'scenario-name' option must be one of {[s.name for s in scenarios]}. Got {args.scenario_name!r} instead."
                )
            scenario = matches[0]
        else:
            scenario = scenarios[0]
    result = simulate(
        positions,
        method,
        destroyed=destroyed,
        scenario=scenario,
        horizon=args.horizon,
        link_model=link_model,
        seed=args.seed,
        information=args.information,
    )
    payload = result.to_dict()
    payload["scenario"] = scenario.name if scenario is not None else None
    payload["link_model"] = link_model.describe()
    if scenario is None:
        lines = [
            f"method:              {result.method}",
            f"destroyed:           {len(result.events[0][1]) if result.events else 0} of {positions.shape[0]}",
            f"healed:              {'yes' if result.healed else 'NO'}",
            f"J_s (steps):         {result.steps_to_connect if result.healed else 'not healed'}",
            f"J_s (max displ.):    {f'{result.max_displacement:.3f} m' if result.healed else 'not healed'}",
            f"steps simulated:     {result.horizon}",
            f"clusters at end:     {int(result.clusters_per_step[-1])}",
            f"wall time:           {result.wall_time_s:.3f} s",
        ]
    else:
        lines = [
            f"method:                  {result.method} ({result.information} information)",
            f"scenario:                {scenario.name} ({len(result.events)} destruction events)",
            f"J_c:                     {result.J_c:.4f}",
            f"steps connected:         {result.steps_connected} of {result.horizon}",
            f"longest disconnected:    {result.longest_disconnected_stretch} steps",
            f"clusters at end:         {int(result.clusters_per_step[-1])}",
            f"wall time:               {result.wall_time_s:.3f} s",
        ]
    emit(payload, as_json=args.json, lines=lines)
    return 0
