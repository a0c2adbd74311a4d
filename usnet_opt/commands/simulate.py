"""``usnet-opt simulate``: fly a method through a one-off or general UED.

``--out-remaining FILE`` writes the positions of the UAVs that survive a one-off destruction
(before anyone moves), the input of ``usnet-opt plan`` and ``usnet-opt bound``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from usnet_opt.commands._common import (
    OutputPath,
    add_command,
    add_link_model_argument,
    add_seed_argument,
    check_int_option,
    emit,
    reworded,
    step_progress,
)
from usnet_opt.commands._instances import add_instance_set_arguments, instance_case
from usnet_opt.commands._methods import add_method_arguments, method_from_args
from usnet_opt.errors import DataFileError, DestructionNotFoundError, InvalidParameterError, option_message
from usnet_opt.params import DEFAULT_HORIZON_STEPS
from usnet_opt.swarm import POSITIONS_SUFFIXES

if TYPE_CHECKING:  # the command imports the simulator only when it runs
    from usnet_opt.sim.simulator import SimulationResult
    from usnet_opt.sim.ued import Scenario

__all__ = ["COMMAND_KEYS", "json_keys", "register", "run"]

#: UAVs a destruction must leave for a restoration to mean anything.
_MIN_REMAINING = 2


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` parser."""
    parser = add_command(
        subparsers,
        "simulate",
        help="simulate the self-healing after a one-off UED (J_s) or a general UED scenario (J_c)",
        description=(
            "One-off UED: --destroy K (random, seeded; with --breaking only draws that disconnect the swarm) or "
            "--destroy-indices FILE; --out-remaining FILE writes the surviving UAVs' positions for "
            "'usnet-opt plan'. General UED: --scenario NAME (general-01..general-10) or --scenario-file FILE. "
            "A peer's benchmark case: --instance-set NAME --destroyed D --case K instead of --positions and the "
            "destruction (its swarm, destroyed UAVs, link model and horizon; the output adds the step in the "
            "benchmark's own convention).\n\n"
            "A progress bar on stderr shows the steps of runs longer than 2 s (--no-progress hides it; "
            "--json output on stdout stays one JSON object)."
        ),
        examples=[
            "usnet-opt simulate --positions swarm.csv --destroy 100 --breaking --method crmgc --seed 1 \\",
            "    --out-remaining remaining.csv",
            "usnet-opt simulate --positions swarm.csv --scenario general-01 --method crmgcm --information monitoring",
            "usnet-opt simulate --instance-set morphica-n1000 --destroyed 500 --case 3 --method cen",
        ],
    )
    parser.add_argument("--positions", default=None, help="initial swarm (CSV x,y,z or .npy)")
    add_instance_set_arguments(parser)
    ued = parser.add_mutually_exclusive_group()
    ued.add_argument("--destroy", type=int, metavar="K", help="destroy K random UAVs at t = 0")
    ued.add_argument("--destroy-indices", metavar="FILE", help="file of UAV indices to destroy at t = 0 (JSON list or one per line)")
    ued.add_argument("--scenario", metavar="NAME", help="a shipped general-UED scenario, e.g. general-01")
    ued.add_argument("--scenario-file", metavar="FILE", help="a JSON scenario file (first scenario, or --scenario-name)")
    parser.add_argument("--scenario-name", default=None, help="which scenario of --scenario-file to run")
    parser.add_argument("--breaking", action="store_true", help="with --destroy: only destructions that break connectivity")
    add_method_arguments(parser)
    add_seed_argument(parser, help="random seed (default: 0)")
    parser.add_argument("--horizon", type=int, default=None, help=f"time steps T (default: {DEFAULT_HORIZON_STEPS}, or the scenario's)")
    parser.add_argument(
        "--information", choices=("global", "monitoring"), default="global",
        help="what the UAVs know: true positions, or the monitoring mechanism's databases (default: %(default)s)",
    )
    parser.add_argument(
        "--out-remaining", metavar="FILE", default=None,
        help="with --destroy or --destroy-indices: write the surviving UAVs' positions here (.csv or .npy)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    add_link_model_argument(parser)
    parser.set_defaults(func=run, outputs=(OutputPath("--out-remaining", suffixes=POSITIONS_SUFFIXES),))
    parser.epilog = _json_keys_help() + "\n\n" + parser.epilog


#: What each key of ``simulate --json`` holds beyond :data:`usnet_opt.sim.simulator.RESULT_KEYS`.
COMMAND_KEYS: dict[str, str] = {
    "scenario": "the general UED's name (null for a one-off UED)",
    "link_model": "the link model, as usnet_opt.links describes it",
    "out_remaining": "with --out-remaining: the file the surviving UAVs' positions were written to",
    "instance": "with --instance-set: the case (instance set, destroyed count, case, seed index) and benchmark_step, the "
                "step the benchmark's own code logs for this run (its convention: MORPHICA's is steps_to_connect - 1, "
                "the MDSG logs' is steps_to_connect), censored at the benchmark's last step",
}


def json_keys() -> dict[str, str]:
    """Every key ``usnet-opt simulate --json`` may print, with what it holds (units, convention)."""
    from usnet_opt.sim.simulator import DEPRECATED_KEYS, RESULT_KEYS

    return {**RESULT_KEYS, **COMMAND_KEYS, **{key: f"deprecated: use {use}" for key, use in DEPRECATED_KEYS.items()}}


def _json_keys_help() -> str:
    """The "JSON keys" part of ``--help``: each key, then what it holds, wrapped and indented."""
    import textwrap

    lines = ["JSON keys (--json):"]
    for key, meaning in json_keys().items():
        lines.extend(textwrap.wrap(f"{key}: {meaning}", 98, initial_indent="  ", subsequent_indent="      "))
    return "\n".join(lines)


def _read_indices(path: str, n: int) -> list[int]:
    """The indices of ``--destroy-indices``: integers in [0, n - 1], each at most once."""
    shown = f"The indices file {path!r} (--destroy-indices)"
    try:
        text = Path(path).read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise DataFileError(f"{shown} could not be read: {exc}") from exc
    try:
        if text.lstrip().startswith("["):
            values = json.loads(text)
            if not isinstance(values, list):
                raise ValueError(f"Got a JSON {type(values).__name__} instead")
            bad = [v for v in values if not (isinstance(v, int) and not isinstance(v, bool))]
            if bad:
                raise ValueError(f"Got {bad[0]!r} instead")
        else:
            tokens = text.replace(",", " ").split()
            bad = [token for token in tokens if not token.lstrip("+-").isdigit()]
            if bad:
                raise ValueError(f"Got {bad[0]!r} instead")
            values = [int(token) for token in tokens]
    except (ValueError, TypeError) as exc:
        raise DataFileError(f"{shown} must hold integers (a JSON list or one per line). {exc}.") from exc
    if not values:
        # Destroying nothing is --destroy 0; an empty file is more likely a mistake than a wish.
        raise DataFileError(
            f"{shown} must list at least one UAV to destroy. Got {'an empty file' if not text.strip() else 'no index'} "
            f"instead (--destroy 0 destroys none)."
        )
    repeated = sorted({v for v in values if values.count(v) > 1})
    if repeated:
        raise DataFileError(f"{shown} must list each UAV once. Got {repeated} more than once instead.")
    outside = [v for v in values if not 0 <= v < n]
    if outside:
        raise DataFileError(
            f"{shown} must hold indices in [0, {n - 1}] (the swarm of --positions has {n} UAVs). "
            f"Got {outside} instead."
        )
    if n - len(values) < 1:
        raise DataFileError(f"{shown} must leave at least 1 of the {n} UAVs. Got all {n} instead.")
    return values


def _one_off(args: argparse.Namespace, positions: np.ndarray, link_model) -> np.ndarray:
    """The UAVs destroyed at t = 0 by ``--destroy`` (``--breaking``) or ``--destroy-indices``."""
    from usnet_opt.sim.ued import destroy_breaking, destroy_random

    n = positions.shape[0]
    if args.destroy_indices:
        return np.asarray(_read_indices(args.destroy_indices, n), dtype=int)
    if not args.breaking:
        k = check_int_option(args.destroy, "--destroy", "simulate", minimum=0, maximum=n - 1,
                             why=f" (the swarm of --positions has {n} UAVs; at least 1 must remain)")
        return destroy_random(n, k, seed=args.seed)
    k = check_int_option(args.destroy, "--destroy", "simulate", minimum=0, maximum=n - _MIN_REMAINING,
                         why=f" (with --breaking at least {_MIN_REMAINING} of the {n} UAVs of --positions must remain)")
    try:
        return destroy_breaking(positions, k, link_model=link_model, seed=args.seed)
    except DestructionNotFoundError as exc:
        raise DestructionNotFoundError(
            f"No destruction of {k} of the {n} UAVs that disconnects the swarm was found in the seeded draws of "
            f"--destroy {k} --breaking --seed {args.seed}; try another --destroy or --seed, or drop --breaking."
        ) from exc


def _scenario(args: argparse.Namespace, n: int):
    """The general UED of ``--scenario`` / ``--scenario-file``, refused if the swarm is too small."""
    from usnet_opt.sim.ued import load_scenario_file, scenario_by_name

    if args.scenario:
        option, given = "--scenario", args.scenario
        try:
            scenario = scenario_by_name(args.scenario)
        except InvalidParameterError as exc:
            if args.scenario.lower().endswith(".json") or Path(args.scenario).is_file():
                # A file given where a shipped scenario's name is meant: say which option reads files.
                raise InvalidParameterError(option_message(
                    "--scenario", "simulate", "a shipped scenario's name (general-01 .. general-10)", args.scenario,
                    because="a scenario file is read by --scenario-file FILE")) from exc
            raise reworded(exc, "simulate", {"scenario": ("--scenario", args.scenario)}) from exc
    else:
        option, given = "--scenario-file", args.scenario_file
        scenarios = load_scenario_file(args.scenario_file)
        if not scenarios:
            raise DataFileError(f"The scenario file {args.scenario_file!r} (--scenario-file) holds no scenario.")
        if args.scenario_name:
            matches = [s for s in scenarios if s.name == args.scenario_name]
            if not matches:
                raise InvalidParameterError(
                    option_message("--scenario-name", "simulate", f"one of {[s.name for s in scenarios]}", args.scenario_name)
                )
            scenario = matches[0]
        else:
            scenario = scenarios[0]
    indexed = sorted({i for event in scenario.events if event.indices is not None for i in event.indices})
    if indexed and (indexed[0] < 0 or indexed[-1] >= n):
        outside = indexed[-1] if indexed[-1] >= n else indexed[0]
        raise InvalidParameterError(option_message(
            option, "simulate", f"a scenario whose indices lie in [0, {n - 1}]", given,
            because=f"{scenario.name} destroys UAV {outside}, and the swarm of --positions has {n} UAVs",
        ))
    destroyed = scenario.total_destroyed + len(indexed)
    if n - destroyed < _MIN_REMAINING:
        raise InvalidParameterError(option_message(
            option, "simulate", f"a scenario that leaves at least {_MIN_REMAINING} UAVs to reconnect", given,
            because=f"{scenario.name} destroys {destroyed} UAVs in {len(scenario.events)} events, and the swarm of "
            f"--positions has {n}; use a swarm of at least {destroyed + _MIN_REMAINING} UAVs",
        ))
    return scenario


def _benchmark_step(benchmark, steps_to_connect: int | None) -> int:
    """The step the instance set's own code logs for a run (MORPHICA's: one less; the MDSG logs': the same)."""
    if benchmark.name.startswith("morphica-"):
        from usnet_opt.sim.morphica_instances import benchmark_setting, benchmark_step

        return benchmark_step(steps_to_connect, benchmark_setting(benchmark.n_uavs))
    return benchmark.censor_step if steps_to_connect is None else min(int(steps_to_connect), benchmark.censor_step)


def _check_flags(args: argparse.Namespace) -> None:
    one_off = args.destroy is not None or bool(args.destroy_indices)
    destruction = one_off or args.scenario or args.scenario_file
    if args.instance_set is not None:
        if args.positions is not None or destruction:
            raise InvalidParameterError(
                "The '--instance-set' option of usnet-opt simulate replaces --positions and the destruction options "
                "(--destroy, --destroy-indices, --scenario, --scenario-file): give the case with --destroyed D --case K.")
        return
    if args.positions is None:
        raise InvalidParameterError("usnet-opt simulate needs --positions FILE (or --instance-set NAME).")
    if not destruction:
        raise InvalidParameterError(
            "usnet-opt simulate needs one destruction: --destroy K, --destroy-indices FILE, --scenario NAME or "
            "--scenario-file FILE.")
    if args.breaking and args.destroy is None:
        raise InvalidParameterError("The '--breaking' option of usnet-opt simulate needs --destroy K (it chooses the K UAVs).")
    if args.scenario_name and not args.scenario_file:
        raise InvalidParameterError("The '--scenario-name' option of usnet-opt simulate needs --scenario-file FILE.")
    if args.out_remaining and not one_off:
        raise InvalidParameterError(
            "The '--out-remaining' option of usnet-opt simulate needs a one-off UED (--destroy K or "
            "--destroy-indices FILE): a general UED has no single set of remaining UAVs."
        )
    if args.horizon is not None:
        check_int_option(args.horizon, "--horizon", "simulate", minimum=1)


def run(args: argparse.Namespace) -> int:
    """Run the simulation; returns the exit status (0 whether or not the swarm healed)."""
    from usnet_opt.links import link_model_from_name
    from usnet_opt.sim.simulator import simulate
    from usnet_opt.swarm import load_positions, save_positions

    _check_flags(args)
    found = instance_case(args, "simulate")
    method = method_from_args(args)
    destroyed = scenario = None
    if found is not None:
        benchmark, case = found
        positions, link_model = benchmark.swarm(), benchmark.link_model()
        method = benchmark.prepare(method)
        destroyed = np.asarray(case.destroyed, dtype=int)
        args.horizon = args.horizon or benchmark.horizon
    else:
        positions = load_positions(args.positions, option="--positions")
        link_model = link_model_from_name(args.link_model)
    n = positions.shape[0]
    if found is not None:
        if args.out_remaining:
            save_positions(args.out_remaining, benchmark.remaining(case))
    elif args.destroy is not None or args.destroy_indices:
        destroyed = _one_off(args, positions, link_model)
        if args.out_remaining:
            keep = np.ones(n, dtype=bool)
            keep[destroyed] = False
            save_positions(args.out_remaining, positions[keep])
    else:
        scenario = _scenario(args, n)
    horizon = args.horizon or (scenario.horizon if scenario is not None else DEFAULT_HORIZON_STEPS)
    bar = step_progress(horizon, description=f"simulate {args.method}", unit="step", enabled=not args.no_progress)
    try:
        result = simulate(
            positions,
            method,
            destroyed=destroyed,
            scenario=scenario,
            horizon=horizon,
            link_model=link_model,
            seed=args.seed,
            information=args.information,
            progress=bar.update if bar is not None else None,
        )
    finally:
        if bar is not None:
            bar.close()
    payload = result.to_dict()
    payload["scenario"] = scenario.name if scenario is not None else None
    payload["link_model"] = link_model.describe()
    if args.out_remaining:
        payload["out_remaining"] = str(args.out_remaining)
    if found is not None:
        payload["instance"] = {**case.to_dict(), "benchmark_step": _benchmark_step(benchmark, result.steps_to_connect)}
    if scenario is None:
        lines = _one_off_lines(result, payload, args, n, destroyed, found)
    else:
        lines = _general_lines(result, scenario)
    emit(payload, as_json=args.json, lines=lines)
    return 0


def _one_off_lines(result: SimulationResult, payload: dict[str, Any], args: argparse.Namespace, n: int,
                   destroyed: np.ndarray | None, found: tuple[Any, Any] | None) -> list[str]:
    """The text report of a one-off UED: J_s in steps and metres, the plan's, the instance's."""
    lines = [
        f"method:              {result.method}",
        f"destroyed:           {len(result.events[0][1]) if result.events else 0} of {n}",
        f"healed:              {'yes' if result.healed else 'NO'}",
        f"steps to connect:    {result.steps_to_connect if result.healed else 'not healed'} (J_s in steps: the first "
        "step after the moves with one cluster)",
        f"J_s as flown:        {f'{result.J_s_m:.3f} m' if result.healed else 'not healed'} (the farthest "
        "UAV from its start at that step)",
        f"steps simulated:     {result.horizon}",
        f"clusters at end:     {int(result.clusters_per_step[-1])}",
        f"wall time:           {result.wall_time_s:.3f} s",
    ]
    if payload["plan_J_s_m"] is not None:
        lines.insert(5, f"plan's J_s:          {payload['plan_J_s_m']:.3f} m (its farthest target; the "
                        "swarm may connect before the UAVs reach their targets)")
    if found is not None:
        benchmark, case = found
        lines.insert(1, f"instance:            {benchmark.name}, {case.destroyed_count} destroyed, case {case.case} "
                        f"(seed index {case.seed_index})")
        lines.insert(5, f"benchmark's step:    {payload['instance']['benchmark_step']} (its own convention, "
                        f"censored at {benchmark.censor_step})")
    if args.out_remaining:
        lines.append(f"remaining UAVs ({n - len(destroyed)}) written to {args.out_remaining}")
    return lines


def _general_lines(result: SimulationResult, scenario: Scenario) -> list[str]:
    """The text report of a general UED: J_c and the disconnected stretches."""
    return [
        f"method:                  {result.method} ({result.information} information)",
        f"scenario:                {scenario.name} ({len(result.events)} destruction events)",
        f"J_c:                     {result.J_c:.4f}",
        f"steps connected:         {result.steps_connected} of {result.horizon}",
        f"longest disconnected:    {result.longest_disconnected_stretch} steps",
        f"clusters at end:         {int(result.clusters_per_step[-1])}",
        f"wall time:               {result.wall_time_s:.3f} s",
    ]
