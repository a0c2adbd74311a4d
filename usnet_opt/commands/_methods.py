"""Building a method from command-line options (private).

Errors of the methods' constructors speak of their Python parameters ("The 'width' parameter
of GCNSettings ..."); :func:`method_from_args` re-words them in the command's options
(``--method``, ``--option KEY=VALUE``, ``--time-limit``).
"""

from __future__ import annotations

import argparse
import json
import re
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
    parser.add_argument("--time-limit", type=float, default=None, metavar="S",
                        help="time limit in seconds of a solver method (mst-socp, misocp, nlp); for plan, of the "
                        "whole command, start-up included (so at least 1): the solver returns its best certified "
                        "plan by then")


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


def _no_time_limit(args: argparse.Namespace, command: str) -> InvalidParameterError:
    """``--time-limit`` given to a method that has no time limit."""
    return InvalidParameterError(option_message(
        "--time-limit", command, "given only with a method that takes a time limit (the solver methods mst-socp, "
        "misocp and nlp)", args.time_limit, because=f"method {args.method!r} has none",
    ))


def _option_error(exc: InvalidParameterError, args: argparse.Namespace, command: str) -> InvalidParameterError:
    """The constructor's error in the words of ``--option`` / ``--time-limit``."""
    parts = parse_parameter_message(str(exc))
    pairs = {_key(pair): pair for pair in args.option}
    method = args.method
    timed = getattr(args, "time_limit", None) is not None and "time_limit" not in pairs
    if parts is not None and timed and parts["got"].strip("'\"") == "time_limit":
        return _no_time_limit(args, command)  # an unknown key: --time-limit's, e.g. GCNSettings.with_changes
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


def _why_refused(message: str, method: str) -> str:
    """A constructor's TypeError in the command's words (it names Python's class and arguments)."""
    unknown = re.search(r"unexpected keyword argument '([^']+)'", message)
    if unknown:
        return f"method {method!r} has no option {unknown.group(1)!r}"
    if "takes no arguments" in message or "takes no keyword arguments" in message:
        return f"method {method!r} takes no options"
    return f"method {method!r} refused them ({message})"


def method_from_args(args: argparse.Namespace, *, time_limit: float | None = None):
    """Instantiate ``args.method`` with the ``--option`` pairs and ``--time-limit``.

    Parameters
    ----------
    args : argparse.Namespace
    time_limit : float, optional
        The solver's time limit in place of ``args.time_limit`` (what is left of it when the
        command's start-up counts, :func:`usnet_opt.commands._common.time_limit_left`); errors
        still name the value given.

    Raises
    ------
    NoSuchMethodError, InvalidParameterError
        Worded in the command's options.
    """
    from usnet_opt.methods.registry import available_methods, get_method

    command = getattr(args, "command", None) or "plan"
    options = parse_options(args.option, command=command)
    if getattr(args, "time_limit", None) is not None:
        options["time_limit"] = args.time_limit if time_limit is None else time_limit
    try:
        method = get_method(args.method, **options)
    except NoSuchMethodError as exc:
        if args.method in available_methods():
            raise  # registered but broken: the registry's own message says why
        raise NoSuchMethodError(option_message("--method", command, f"one of {available_methods()}", args.method)) from exc
    except InvalidParameterError as exc:
        raise _option_error(exc, args, command) from exc
    except TypeError as exc:
        if getattr(args, "time_limit", None) is not None and ("'time_limit'" in str(exc) or not args.option):
            raise _no_time_limit(args, command) from exc
        raise InvalidParameterError(option_message(
            "--option", command, f"options that method {args.method!r} accepts", " ".join(args.option),
            because=_why_refused(str(exc), args.method),
        )) from exc
    # A method that passes its options on (CR-MGCM to its planner) may take --time-limit without
    # using it: only one whose settings hold a time limit keeps the promise.
    if getattr(args, "time_limit", None) is not None and "time_limit" not in method.describe():
        raise _no_time_limit(args, command)
    return method
