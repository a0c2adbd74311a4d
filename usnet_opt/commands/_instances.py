"""The commands' ``--instance-set NAME --destroyed D --case K`` (a case of a peer's benchmark) and
``--speed V`` (the bracket on the best possible recovery step).

An instance set (:mod:`usnet_opt.sim.instance_sets`) replaces ``--positions`` and the destruction
options: the command reads the set's swarm, the case's destroyed UAVs and the set's link model
and horizon, so ``usnet-opt simulate --instance-set morphica-n1000 --destroyed 500 --case 3``
flies exactly the benchmark's case 3 at 500 destroyed.
"""

from __future__ import annotations

import argparse
from typing import Any

from usnet_opt.errors import InvalidParameterError, option_message

__all__ = ["INSTANCE_SET_NAMES", "add_instance_set_arguments", "instance_case", "add_speed_argument", "check_speed", "recovery_bracket_lines"]


#: The names of :data:`usnet_opt.sim.instance_sets.INSTANCE_SETS` (a test keeps them equal). The
#: parsers name them without importing the simulator, whose SciPy imports would cost every
#: command, ``--help`` and a refused option included, about a second of start-up.
INSTANCE_SET_NAMES: tuple[str, ...] = (
    "mdsg", "morphica-n100", "morphica-n1000", "morphica-n20", "morphica-n200", "morphica-n50", "morphica-n500",
)


def add_instance_set_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--instance-set``, ``--destroyed`` and ``--case``."""
    group = parser.add_argument_group("a case of a peer's benchmark (instead of --positions)")
    group.add_argument("--instance-set", metavar="NAME", default=None,
                       help=f"an instance set: {', '.join(INSTANCE_SET_NAMES)}")
    group.add_argument("--destroyed", type=int, metavar="D", default=None,
                       help="with --instance-set: the destroyed count of the case (e.g. 500)")
    group.add_argument("--case", type=int, metavar="K", default=None,
                       help="with --instance-set: the case number among those of --destroyed, 0-based (default 0)")


def instance_case(args: argparse.Namespace, command: str) -> tuple[Any, Any] | None:
    """(instance set, case) of ``--instance-set``, or None when the option is not given.

    Raises
    ------
    InvalidParameterError
        For --destroyed or --case without --instance-set, an unknown set, a count the set does not
        have or a case number beyond its cases, each naming the option.
    """
    from usnet_opt.sim.instance_sets import INSTANCE_SETS, instance_set

    if args.instance_set is None:
        for option, value in (("--destroyed", args.destroyed), ("--case", args.case)):
            if value is not None:
                raise InvalidParameterError(f"The '{option}' option of usnet-opt {command} needs --instance-set NAME.")
        return None
    if args.instance_set not in INSTANCE_SETS:
        raise InvalidParameterError(option_message("--instance-set", command, f"one of {sorted(INSTANCE_SETS)}",
                                                   args.instance_set))
    benchmark = instance_set(args.instance_set)
    if args.destroyed is None or args.destroyed not in benchmark.destroyed_counts:
        raise InvalidParameterError(option_message(
            "--destroyed", command, f"one of the destroyed counts of {benchmark.name}, {list(benchmark.destroyed_counts)}",
            args.destroyed))
    cases = benchmark.cases(args.destroyed)
    number = 0 if args.case is None else args.case
    if not 0 <= number < len(cases):
        raise InvalidParameterError(option_message(
            "--case", command, f"a case number in [0, {len(cases) - 1}] ({benchmark.name} has {len(cases)} cases at "
            f"{args.destroyed} destroyed)", number))
    return benchmark, cases[number]


def add_speed_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--speed V`` (metres per step) for the recovery-step bracket."""
    parser.add_argument(
        "--speed", type=float, default=None, metavar="V",
        help="metres per step: also print the bracket on the best possible recovery step (no method reconnects "
             "before ceil(bound / V) steps; a plan flown straight reconnects by ceil(J_s / V))")


def check_speed(args: argparse.Namespace, command: str) -> float | None:
    """``--speed`` as a positive finite float, or None.

    Raises
    ------
    InvalidParameterError
        For a speed that is not a positive finite number.
    """
    import math

    if args.speed is None:
        return None
    if not (math.isfinite(args.speed) and args.speed > 0):
        raise InvalidParameterError(option_message("--speed", command, "a positive finite speed in metres per step",
                                                   args.speed))
    return float(args.speed)


def recovery_bracket_lines(lower_bound_m: float, plan_J_s_m: float | None, speed: float) -> tuple[dict[str, Any], list[str]]:
    """The recovery-step bracket as JSON fields and the human lines.

    ``plan_J_s_m`` is None when no connected plan bounds it from above (only the earliest step is
    then known). The steps are :func:`solvers.limits.recovery_steps`'.
    """
    from solvers.limits import recovery_steps

    earliest, latest = recovery_steps(lower_bound_m, max(lower_bound_m, plan_J_s_m or 0.0), speed)
    payload: dict[str, Any] = {"speed_m_per_step": speed, "earliest_recovery_step": earliest, "latest_recovery_step": None}
    lines = [f"recovery at {speed:g} m/step: no method before step {earliest}"]
    if plan_J_s_m is not None:
        payload["latest_recovery_step"] = latest
        lines[0] += f"; this plan flown straight by step {latest}"
    return payload, lines
