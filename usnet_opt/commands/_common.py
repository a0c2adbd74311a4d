"""Helpers shared by the subcommands (private).

* :func:`add_command` -- a subcommand's parser with an example and the exit statuses in its
  ``--help``;
* :class:`OutputPath` and :func:`check_output_path` -- output paths checked before any work
  starts (:func:`check_outputs` runs the checks a parser declares);
* :func:`reworded` -- an error of the Python API re-worded in the command's option names;
* :func:`step_progress` -- a progress bar on stderr for long runs;
* :func:`emit` -- one JSON object on stdout, or human-readable lines.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import tempfile
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from usnet_opt.errors import InvalidParameterError, UsnetError, option_message
from usnet_opt.json_ready import to_json_ready

__all__ = [
    "add_command",
    "add_link_model_argument",
    "add_seed_argument",
    "check_seeds",
    "SEED_MAX",
    "MIN_UAVS",
    "COMMAND_CLOCK",
    "seconds_since_start",
    "time_limit_left",
    "check_time_limits",
    "MIN_TIME_LIMIT_S",
    "OutputPath",
    "check_output_path",
    "check_outputs",
    "check_int_option",
    "parse_parameter_message",
    "reworded",
    "reworded_for_args",
    "step_progress",
    "elapsed_progress",
    "emit",
    "json_default",
]

#: Exit statuses every command shares; a command may add its own meaning of 1.
EXIT_OK = (0, "success")
EXIT_BAD_INPUT = (2, "bad input: an unknown option or value, an unreadable input or an unwritable output "
                     "(one line on stderr, no traceback)")
EXIT_INTERRUPTED = (130, "interrupted (Ctrl-C)")


def add_command(
    subparsers: argparse._SubParsersAction,
    name: str,
    *,
    help: str,
    description: str,
    examples: Sequence[str],
    exit_one: str | None = None,
) -> argparse.ArgumentParser:
    """Add the subcommand ``name`` whose ``--help`` ends with examples and the exit statuses.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``.
    name, help, description : str
        The command, its one-line help in ``usnet-opt --help`` and its description (wrapped).
    examples : sequence of str
        Command lines shown under "examples:"; a line starting with ``#`` is a comment.
    exit_one : str, optional
        What exit status 1 means for this command (omitted: the command never exits 1).
    """
    statuses = [EXIT_OK] + ([(1, exit_one)] if exit_one else []) + [EXIT_BAD_INPUT, EXIT_INTERRUPTED]
    epilog = "examples:\n" + "\n".join(f"  {line}" for line in examples)
    epilog += "\n\nexit status:\n" + "\n".join(f"  {code:<5}{meaning}" for code, meaning in statuses)
    return subparsers.add_parser(
        name,
        help=help,
        description="\n\n".join(textwrap.fill(part, 100) for part in description.split("\n\n")),
        epilog=epilog,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


def add_link_model_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--link-model",
        default="threshold",
        help="link model: 'threshold' (120 m, the paper's simplification), 'threshold:R', "
        "'clec-rician', 'clec-printed' or 'clec-none' (default: %(default)s)",
    )


#: The fewest UAVs a positions file of ``plan``, ``check`` and ``bound`` may hold: problem P1
#: (reconnect the remaining UAVs) needs two; a lone UAV has no network to restore.
MIN_UAVS = 2

#: The largest seed a command accepts. Seeds feed NumPy's SeedSequence (any integer >= 0), torch's
#: ``manual_seed`` (below 2**64) and the store's SQLite integers (below 2**63), and some are
#: derived (``seed * 1000 + repetition`` in the claims ledger); 2**32 - 1, the range of NumPy's
#: classic ``RandomState``, keeps every derived seed inside all three.
SEED_MAX = 2**32 - 1


def add_seed_argument(parser: argparse.ArgumentParser, *, option: str = "--seed", help: str) -> None:
    """Add a seed option (default 0) that :func:`check_seeds` checks before the command starts."""
    parser.add_argument(option, type=int, default=0, help=help)
    parser.set_defaults(seed_options=(*(parser.get_default("seed_options") or ()), option))


def check_seeds(args: argparse.Namespace) -> None:
    """Refuse a seed outside [0, :data:`SEED_MAX`] of the options :func:`add_seed_argument` declared.

    Raises
    ------
    InvalidParameterError
        Naming the option, e.g. "The '--seed' option of usnet-opt swarm must be an integer in
        [0, 4294967295]. Got -1 instead."
    """
    for option in getattr(args, "seed_options", ()):
        value = getattr(args, option.lstrip("-").replace("-", "_"))
        check_int_option(value, option, args.command, minimum=0, maximum=SEED_MAX)


# ------------------------------------------------------------------------------ time limits

#: When this module was imported: the start of the process where /proc cannot say (the command
#: line imports it first thing).
_IMPORTED_AT = time.monotonic()

#: The least time a solver is given: one whose limit was spent before it started still returns
#: its first certified plan (with status ``time_limit``).
MIN_SOLVE_S = 1e-3

#: The least ``--time-limit`` a command accepts. The promise is the command's wall time, start-up
#: included, within 10% or 0.5 s; the interpreter, the imports of NumPy, SciPy and cvxpy and the
#: first certified plan (the tree SOCP every solver method starts from) take 1.0-1.5 s on this
#: project's 2-core machine before any limit can be obeyed, so a shorter limit could only be
#: broken (``benchmarks/bench_time_limits.py``). The Python API, which has no start-up to count,
#: takes any positive limit.
MIN_TIME_LIMIT_S = 1.0

#: What a command keeps of its time limit for after the solve: the re-check and the output
#: (the console script then exits without the interpreter's teardown, usnet_opt.cli.console).
END_RESERVE_S = 0.2


def _process_age_s() -> float:
    """Seconds since this process started, its interpreter's start-up included.

    Linux: from the process's start time in ``/proc/self/stat`` (clock ticks since boot) and
    ``CLOCK_BOOTTIME``; elsewhere, or when that reads oddly, since this module was imported.
    """
    since_import = time.monotonic() - _IMPORTED_AT
    try:
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        started = int(fields[19]) / os.sysconf("SC_CLK_TCK")  # field 22 of stat(5)
        elapsed = time.clock_gettime(time.CLOCK_BOOTTIME) - started
    except (OSError, ValueError, IndexError, AttributeError):
        return since_import
    # Clock ticks are 10 ms; a value below the time since the import cannot be right.
    return elapsed if since_import <= elapsed < since_import + 3600.0 else since_import


class _CommandClock:
    """When the running command started: its process's start for the console script (the whole
    process is the command), the call of :func:`usnet_opt.cli.main` for a caller in Python."""

    def __init__(self) -> None:
        self.whole_process = False
        self.started = time.monotonic()

    def start(self, *, whole_process: bool | None = None) -> None:
        if whole_process is not None:
            self.whole_process = whole_process
        self.started = time.monotonic()

    def elapsed(self) -> float:
        return _process_age_s() if self.whole_process else time.monotonic() - self.started


#: The clock of the command that runs (usnet_opt.cli.main and console start it).
COMMAND_CLOCK = _CommandClock()


def seconds_since_start() -> float:
    """Seconds since the running command started (:data:`COMMAND_CLOCK`): for ``usnet-opt`` its
    process's start, interpreter and imports included."""
    return COMMAND_CLOCK.elapsed()


#: The commands' wall-clock limits, checked by :func:`check_time_limits` before any work.
_TIME_LIMIT_OPTIONS = ("--time-limit", "--exact-time-limit")


def check_time_limits(args: argparse.Namespace) -> None:
    """Refuse a command's time limit that no run can keep, before anything is read or imported
    (:func:`time_limit_left` says why), so that the refusal itself is prompt.

    Raises
    ------
    InvalidParameterError
        Naming the option, as :func:`time_limit_left`.
    """
    for option in _TIME_LIMIT_OPTIONS:
        value = getattr(args, option.lstrip("-").replace("-", "_"), None)
        if value is not None:
            _check_time_limit(value, option, args.command)


def _check_time_limit(value: float, option: str, command: str) -> None:
    if not (math.isfinite(value) and value >= MIN_TIME_LIMIT_S):
        raise InvalidParameterError(option_message(
            option, command, f"a finite number of seconds >= {MIN_TIME_LIMIT_S:g}", value,
            because=f"the limit counts the whole command, and its start-up and first certified plan take about "
                    f"{MIN_TIME_LIMIT_S:g} s",
        ))


def time_limit_left(value: float | None, option: str, command: str) -> float | None:
    """The seconds left now of a command's time limit (``--time-limit``), which counts from the
    command's start (:func:`seconds_since_start`): the promise is the command's wall time,
    start-up included, so the solver gets the limit less the time since the start and
    :data:`END_RESERVE_S`.

    Returns None for no limit, and at least :data:`MIN_SOLVE_S`.
    A limit below :data:`MIN_TIME_LIMIT_S` is refused: no command can keep it.

    Raises
    ------
    InvalidParameterError
        When ``value`` is not a finite number > 0, naming ``option``.
    """
    if value is None:
        return None
    _check_time_limit(value, option, command)
    return max(value - seconds_since_start() - END_RESERVE_S, MIN_SOLVE_S)


# ------------------------------------------------------------------------------ output paths


def _exists(path: Path) -> bool:
    try:
        return path.exists()
    except OSError:  # e.g. a permission error on a parent
        return False


def _probe_folder(folder: Path) -> str | None:
    """Why no file can be created in ``folder``, or None when one can."""
    try:
        handle, name = tempfile.mkstemp(dir=folder, prefix=".usnet-opt-write-test-")
    except OSError as exc:
        return f"no file can be created in {str(folder)!r} ({exc.strerror or exc})"
    os.close(handle)
    os.unlink(name)
    return None


def _unwritable(path: Path, kind: str, creates: Sequence[Path] = ()) -> str | None:
    if _exists(path):
        if kind == "folder":
            return _probe_folder(path) if path.is_dir() else f"{str(path)!r} is a file, not a folder"
        if path.is_dir():
            return f"{str(path)!r} is a folder"
        try:
            with path.open("ab"):
                pass
        except OSError as exc:
            return f"it cannot be opened for writing ({exc.strerror or exc})"
        return None
    ancestor = path.parent
    while not _exists(ancestor) and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        return f"{str(ancestor)!r} is a file, not a folder"
    if kind == "file" and ancestor != path.parent and path.parent not in creates:
        return f"its folder {str(path.parent)!r} does not exist (create it first)"
    return _probe_folder(ancestor)


def check_output_path(
    value: str | os.PathLike[str],
    *,
    option: str,
    command: str,
    kind: str = "file",
    suffixes: Sequence[str] | None = None,
    creates: Sequence[Path] = (),
) -> Path:
    """Return ``value`` as a Path once it is known that the command can write it.

    A file (``kind="file"``) must end in one of ``suffixes`` (when given) and be writable: an
    existing file that opens for writing, or a new one in an existing folder that accepts files
    (a missing folder is refused: a typo in its name must not create a tree of folders), or in
    one of ``creates``, the folders the command itself creates (``report --store`` in its
    ``--out``), when that can be created. A folder (``kind="folder"``) must be an existing folder
    that accepts files, or a new one that can be created. Nothing is left behind.

    Raises
    ------
    InvalidParameterError
        Naming ``option`` of ``usnet-opt command``, with the reason.
    """
    path = Path(value)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise InvalidParameterError(
            option_message(option, command, f"a file name ending in {' or '.join(suffixes)}", str(value))
        )
    problem = _unwritable(path, kind, tuple(Path(folder) for folder in creates))
    if problem is not None:
        expected = "a file that can be written" if kind == "file" else "a folder that can be written"
        raise InvalidParameterError(option_message(option, command, expected, str(value), because=problem))
    return path


@dataclass(frozen=True)
class OutputPath:
    """An output option that :func:`check_outputs` checks before the command starts.

    Attributes
    ----------
    option : str
        The option, e.g. ``"--out"`` (its value is read from ``args.<dest>``).
    kind : {"file", "folder"}
    suffixes : tuple of str, optional
        The accepted file name endings.
    unless : str, optional
        A flag (``dest``) that makes the output moot when set (e.g. ``list``).
    """

    option: str
    kind: str = "file"
    suffixes: tuple[str, ...] | None = None
    unless: str | None = None

    def value(self, args: argparse.Namespace) -> Any:
        """The option's value in ``args``, or None when it is not given or moot."""
        value = getattr(args, self.option.lstrip("-").replace("-", "_"), None)
        return value if value and not (self.unless and getattr(args, self.unless, False)) else None

    def check(self, args: argparse.Namespace, command: str, creates: Sequence[Path] = ()) -> None:
        """Raise InvalidParameterError when the option's value cannot be written."""
        value = self.value(args)
        if value:
            check_output_path(value, option=self.option, command=command, kind=self.kind, suffixes=self.suffixes,
                              creates=creates)


def check_outputs(args: argparse.Namespace) -> None:
    """Run the :class:`OutputPath` checks a parser declared with ``set_defaults(outputs=...)``.

    A file may lie in a folder output of the same command (which the command creates).
    """
    outputs = getattr(args, "outputs", ())
    folders = [Path(output.value(args)) for output in outputs if output.kind == "folder" and output.value(args)]
    for output in outputs:
        output.check(args, args.command, creates=folders)


def check_int_option(value: Any, option: str, command: str, *, minimum: int, maximum: int | None = None,
                     why: str = "") -> int:
    """Return ``value`` if it is an integer in [minimum, maximum], else raise InvalidParameterError."""
    if value < minimum or (maximum is not None and value > maximum):
        bounds = f"an integer >= {minimum}" if maximum is None else f"an integer in [{minimum}, {maximum}]"
        raise InvalidParameterError(option_message(option, command, bounds + why, value))
    return int(value)


# ------------------------------------------------------------------------------ messages

_TEMPLATE = re.compile(
    r"^The '(?P<name>[^']+)' parameter(?: of (?P<owner>.+?))? must be (?P<expected>.+?)\. "
    r"Got (?P<got>.+) instead\.(?P<rest>.*)$",
    re.S,
)


def parse_parameter_message(text: str) -> dict[str, str] | None:
    """The parts of a :func:`usnet_opt.errors.parameter_message` text, or None for another text.

    Examples
    --------
    >>> parse_parameter_message("The 'k' parameter of destroy_random must be an integer >= 0. Got -1 instead.")
    {'name': 'k', 'owner': 'destroy_random', 'expected': 'an integer >= 0', 'got': '-1', 'rest': ''}
    """
    match = _TEMPLATE.match(text)
    return match.groupdict() if match else None


def reworded(exc: UsnetError, command: str, options: Mapping[str, tuple[str, Any]]) -> UsnetError:
    """``exc`` re-worded for the command line, or ``exc`` itself.

    When ``exc`` follows the parameter template and names a parameter in ``options`` (parameter
    name -> (option, value given)), the new error of the same class says "The '--option' option
    of usnet-opt COMMAND must be ..." with what the parameter expected.
    """
    parts = parse_parameter_message(str(exc))
    if parts is None or parts["name"] not in options:
        return exc
    option, value = options[parts["name"]]
    error = type(exc)(option_message(option, command, parts["expected"], value) + parts["rest"])
    error.__cause__ = exc
    return error


def reworded_for_args(exc: UsnetError, args: argparse.Namespace) -> UsnetError:
    """``exc`` re-worded in the options of ``args.command`` (:func:`reworded`).

    The parameters mapped are ``link_model`` (``--link-model``, for every command that has it)
    and those a parser declares with ``set_defaults(parameter_options={"name": "--option"})``.
    """
    names = dict(getattr(args, "parameter_options", {}) or {})
    if hasattr(args, "link_model"):
        names.setdefault("link_model", "--link-model")
    options = {name: (option, getattr(args, option.lstrip("-").replace("-", "_"), None)) for name, option in names.items()}
    return reworded(exc, args.command, options)


# ------------------------------------------------------------------------------ output


def step_progress(total: int, *, description: str, unit: str, enabled: bool) -> Any:
    """A tqdm bar on stderr that appears only when the run lasts more than 2 s (or None).

    On a terminal it refreshes often; when stderr is not a terminal (a log file, CI) it writes
    a line at most every 30 s and at the end, like the campaign's bar.
    """
    if not enabled:
        return None
    from tqdm import tqdm

    from usnet_opt.campaign.progress import NON_TTY_INTERVAL_S

    is_tty = bool(getattr(sys.stderr, "isatty", lambda: False)())
    return tqdm(
        total=total, desc=description, unit=unit, file=sys.stderr, delay=2.0, leave=not is_tty,
        mininterval=0.1 if is_tty else NON_TTY_INTERVAL_S, dynamic_ncols=is_tty,
    )


class elapsed_progress:
    """A tqdm bar on stderr that counts the seconds of one long call (shown after 2 s).

    For work that reports no steps of its own (a solver within its time limit, a network's
    training): a daemon thread advances the bar every half second until the ``with`` block ends.

    Parameters
    ----------
    limit_s : float or None
        The expected maximum (a time limit) as the bar's total; None shows a counter only.
    description : str
    enabled : bool
    """

    def __init__(self, limit_s: float | None, *, description: str, enabled: bool) -> None:
        self.limit_s = limit_s
        self.description = description
        self.enabled = enabled
        self._bar: Any = None
        self._thread: Any = None
        self._stop: Any = None

    def __enter__(self) -> "elapsed_progress":
        if not self.enabled:
            return self
        import threading
        import time

        total = None if self.limit_s is None else round(float(self.limit_s), 1)
        self._bar = step_progress(total, description=self.description, unit="s", enabled=True)  # type: ignore[arg-type]
        self._stop = threading.Event()
        start = time.perf_counter()

        def tick() -> None:
            # update() (not refresh()) so that tqdm's 2 s delay and its log-file interval hold.
            while not self._stop.wait(0.5):
                elapsed = round(time.perf_counter() - start, 1)
                target = min(elapsed, total) if total is not None else elapsed
                self._bar.update(round(target - self._bar.n, 1))

        self._thread = threading.Thread(target=tick, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc_info: Any) -> None:
        if self._bar is None:
            return
        self._stop.set()
        self._thread.join()
        self._bar.close()


#: ``json.dump(..., default=json_default)`` for callers that dump their own payloads; prefer
#: ``json.dump(to_json_ready(payload), ...)``, which also turns NaN and infinity into null.
json_default: Callable[[Any], Any] = to_json_ready


def emit(payload: dict[str, Any], *, as_json: bool, lines: list[str]) -> None:
    """Print ``payload`` as one JSON object, or the human-readable ``lines``."""
    if as_json:
        json.dump(to_json_ready(payload), sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
    else:
        print("\n".join(lines))
