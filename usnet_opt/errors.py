"""Exception hierarchy of usnet-opt.

Every error raised on purpose by the toolkit derives from :class:`UsnetError`, and also from
the builtin exception a caller would expect (``ValueError`` for bad values, ``FileNotFoundError``
style ``OSError`` for unreadable files, ``RuntimeError`` for failures of a computation), so
``except ValueError`` keeps working for code that does not know about usnet-opt.

Messages follow one template, e.g.
"The 'eta' parameter of virtual_graph must be in [0, 1]. Got 1.5 instead."
(:func:`parameter_message`); the command line speaks of its options the same way,
"The '--n' option of usnet-opt swarm must be an integer >= 1. Got 0 instead."
(:func:`option_message`).
"""

from __future__ import annotations

__all__ = [
    "UsnetError",
    "InvalidParameterError",
    "InvalidPositionsError",
    "TooFewUAVsError",
    "NoSuchMethodError",
    "DestructionNotFoundError",
    "DataFileError",
    "ConvergenceError",
    "SolverError",
    "SolverUnavailableError",
    "parameter_message",
    "option_message",
    "argument_message",
]


class UsnetError(Exception):
    """Base class of every error raised on purpose by usnet-opt."""


class InvalidParameterError(UsnetError, ValueError):
    """A hyper-parameter or option is outside its admissible range."""


class InvalidPositionsError(UsnetError, ValueError):
    """A positions array has the wrong shape or holds NaN / infinite coordinates."""


class TooFewUAVsError(UsnetError, ValueError):
    """An algorithm needs more remaining UAVs than it was given."""


class NoSuchMethodError(UsnetError, KeyError):
    """No restoration method is registered under the requested name."""

    def __str__(self) -> str:  # KeyError quotes its argument; keep the message readable
        return str(self.args[0]) if self.args else ""


class DestructionNotFoundError(UsnetError, RuntimeError):
    """No destruction with the requested property (e.g. breaking connectivity) was found."""


class DataFileError(UsnetError, OSError):
    """A positions, scenario or parameter file is unreadable, malformed or tampered with."""


class ConvergenceError(UsnetError, RuntimeError):
    """An iteration did not reach its goal within its bound."""


class SolverError(UsnetError, RuntimeError):
    """An optimisation solver failed or returned an unusable answer."""


class SolverUnavailableError(SolverError, ImportError):
    """A solver backend is not installed."""


def _message(subject: str, expected: str, got: object, because: str | None) -> str:
    reason = f": {because}." if because else "."
    return f"The {subject} must be {expected}. Got {got!r} instead{reason}"


def parameter_message(parameter: str, owner: str, expected: str, got: object, *, because: str | None = None) -> str:
    """Format the toolkit's standard message for a bad parameter value (``because``: why, appended).

    Examples
    --------
    >>> parameter_message("eta", "virtual_graph", "in [0, 1]", 1.5)
    "The 'eta' parameter of virtual_graph must be in [0, 1]. Got 1.5 instead."
    >>> parameter_message("n", "f", "small", 9, because="9 is too many")
    "The 'n' parameter of f must be small. Got 9 instead: 9 is too many."
    """
    return _message(f"'{parameter}' parameter of {owner}", expected, got, because)


def option_message(option: str, command: str, expected: str, got: object, *, because: str | None = None) -> str:
    """Format the standard message for a bad value of a command-line option.

    Examples
    --------
    >>> option_message("--n", "swarm", "an integer >= 1", 0)
    "The '--n' option of usnet-opt swarm must be an integer >= 1. Got 0 instead."
    """
    return _message(f"'{option}' option of usnet-opt {command}", expected, got, because)


def argument_message(name: str, owner: str, expected: str, got: object, *, because: str | None = None) -> str:
    """:func:`option_message` when ``name`` is a command-line option (``--only``, with ``owner``
    the command, ``"usnet-opt report"``), :func:`parameter_message` otherwise: one check can
    serve the Python API and the CLI, each in its own words.

    Examples
    --------
    >>> argument_message("--only", "usnet-opt report", "experiment names", ["x"])
    "The '--only' option of usnet-opt report must be experiment names. Got ['x'] instead."
    >>> argument_message("only", "campaign_trials", "experiment names", ["x"])
    "The 'only' parameter of campaign_trials must be experiment names. Got ['x'] instead."
    """
    if name.startswith("--"):
        return option_message(name, owner.removeprefix("usnet-opt "), expected, got, because=because)
    return parameter_message(name, owner, expected, got, because=because)
