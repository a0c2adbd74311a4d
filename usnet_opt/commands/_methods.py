"""Building a method from command-line options (private).

Errors of the methods' constructors speak of their Python parameters ("The 'width' parameter
of GCNSettings ..."); :func:`method_from_args` re-words them in the command's options
(``--method``, ``--option KEY=VALUE``, ``--time-limit``).
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from usnet_opt.commands._common import parse_parameter_message
from usnet_opt.errors import InvalidParameterError, NoSuchMethodError, option_message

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


def _key(pair: str) -> str:
    return pair.split("=", 1)[0].strip().replace("-", "_")


def parse_options(pairs: list[str], *, command: str = "plan") -> dict[str, Any]:
    """``KEY=VALUE`` pairs as keyword options (VALUE read as JSON when it can be)."""
    options: dict[str, Any] = {}
    for pair in pairs:
        if "=" not in pair or not _key(pair):
            raise InvalidParameterError(option_message("--option", command, "KEY=VALUE", pair))
        text = pair.split("=", 1)[1]
        try:
            options[_key(pair)] = json.loads(text)
        except json.JSONDecodeError:
            options[_key(pair)] = text
    return options


def _option_error(exc: InvalidParameterError, args: argparse.Namespace, command: str) -> InvalidParameterError:
    """The constructor's error in the words of ``--option`` / ``--time-limit``."""
    parts = parse_parameter_message(str(exc))
    pairs = {_key(pair): pair for pair in args.option}
    method = args.method
    if parts is not None and parts["name"] == "time_limit" and getattr(args, "time_limit", None) is not None:
        message = option_message("--time-limit", command, parts["expected"], args.time_limit)
    elif parts is not None and parts["name"] in pairs:
        message = option_message(
            "--option", command, f"a value of {parts['name']!r} that method {method!r} accepts ({parts['expected']})",
            pairs[parts["name"]],
        )
    elif parts is not None and parts["got"].strip("'\"") in pairs:  # an unknown key (e.g. GCNSettings.with_changes)
        message = option_message(
            "--option", command, f"KEY=VALUE with a KEY that method {method!r} accepts, {parts['expected']}",
            pairs[parts["got"].strip("'\"")],
        )
    else:
        return exc
    return InvalidParameterError(message)


def method_from_args(args: argparse.Namespace):
    """Instantiate ``args.method`` with the ``--option`` pairs and ``--time-limit``.

    Raises
    ------
    NoSuchMethodError, InvalidParameterError
        Worded in the command's options.
    """
    from usnet_opt.methods.registry import available_methods, get_method

    command = getattr(args, "command", None) or "plan"
    options = parse_options(args.option, command=command)
    if getattr(args, "time_limit", None) is not None:
        options["time_limit"] = args.time_limit
    try:
        return get_method(args.method, **options)
    except NoSuchMethodError as exc:
        if args.method in available_methods():
            raise  # registered but broken: the registry's own message says why
        raise NoSuchMethodError(option_message("--method", command, f"one of {available_methods()}", args.method)) from exc
    except InvalidParameterError as exc:
        raise _option_error(exc, args, command) from exc
    except TypeError as exc:
        given = " ".join(args.option + ([f"--time-limit {args.time_limit}"] if args.time_limit is not None else []))
        raise InvalidParameterError(
            option_message("--option", command, f"options that method {args.method!r} accepts", given, because=str(exc))
        ) from exc
