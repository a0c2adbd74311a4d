"""Building a method from command-line options (private)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from usnet_opt.errors import InvalidParameterError, parameter_message

__all__ = ["add_method_arguments", "method_from_args", "parse_options"]


def add_method_arguments(parser: argparse.ArgumentParser, *, default: str | None = None) -> None:
    from usnet_opt.methods.registry import available_methods

    parser.add_argument(
        "--method",
        required=default is None,
        default=default,
        help=f"restoration method, one of: {', '.join(available_methods())}",
    )
    parser.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="constructor option of the method (repeatable; VALUE parsed as JSON when it can be), "
        "e.g. --option width=64 --option episodes=20",
    )
    parser.add_argument("--time-limit", type=float, default=None, help="solver time limit in seconds (solver methods)")


def parse_options(pairs: list[str]) -> dict[str, Any]:
    options: dict[str, Any] = {}
    for pair in pairs:
        if "=" not in pair:
            raise InvalidParameterError(parameter_message("option", "usnet-opt", "KEY=VALUE", pair))
        key, text = pair.split("=", 1)
        try:
            options[key.strip().replace("-", "_")] = json.loads(text)
        except json.JSONDecodeError:
            options[key.strip().replace("-", "_")] = text
    return options


def method_from_args(args: argparse.Namespace):
    from usnet_opt.methods.registry import get_method

    options = parse_options(args.option)
    if getattr(args, "time_limit", None) is not None:
        options["time_limit"] = args.time_limit
    try:
        return get_method(args.method, **options)
    except TypeError as exc:
        raise InvalidParameterError(
            f"The options {sorted(options)} are not accepted by method {args.method!r}: {exc}"
        ) from exc
