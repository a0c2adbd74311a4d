"""The ``usnet-opt`` command.

Subcommands are discovered from the modules of :mod:`usnet_opt.commands`; each defines
``register(subparsers)``. Heavy imports (torch, solvers, validation, reports) happen inside the
command that needs them, so ``usnet-opt --help`` stays fast and ``usnet_opt`` never imports the
packages above it at import time.
"""

from __future__ import annotations

import argparse
import atexit
import importlib
import os
import pkgutil
import sys
from typing import NoReturn, Sequence

from usnet_opt.errors import UsnetError

__all__ = ["build_parser", "console", "main"]

#: The status when stdout is closed before the output is written: 128 + SIGPIPE, as a shell
#: reports a program that the closed pipe stopped.
EXIT_BROKEN_PIPE = 141


class _Parser(argparse.ArgumentParser):
    """argparse's parser whose usage errors are one line, as the toolkit's own errors are.

    argparse prints the whole usage (up to a dozen lines) above its message; the message
    already names the option and what it expected, and ``--help`` shows the usage.
    """

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every discovered subcommand."""
    from usnet_opt import __version__, commands

    parser = _Parser(
        prog="usnet-opt",
        description=(
            "Resilient UAV swarm networks: reproduce, verify and report the CR-MGC paper "
            "(GCN-based connectivity restoration after destructions)."
        ),
        epilog=(
            "example:\n  usnet-opt swarm --n 200 --seed 0 --out swarm.csv\n  usnet-opt COMMAND --help\n\n"
            "exit status: 0 success, 1 as the command's --help says, 2 bad input, 130 interrupted, "
            f"{EXIT_BROKEN_PIPE} its output was closed early (| head)"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"usnet-opt {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module_info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if module_info.name.startswith("_"):
            continue
        module = importlib.import_module(f"usnet_opt.commands.{module_info.name}")
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status.

    0 on success; 1 where a command says so (``plan``: the plan is not connected; ``verify``: a
    check crashed); 2 for bad input (argparse's usage errors, every :class:`UsnetError`, an
    unwritable output path found before any work starts, running out of memory), printed as
    one line without a traceback; 130 when interrupted; 141 when stdout was closed early.
    """
    from usnet_opt.commands._common import COMMAND_CLOCK

    COMMAND_CLOCK.start()  # a time limit counts from here (from the process's start for console())
    parser = build_parser()
    args = parser.parse_args(argv)
    # The command line as given, for the messages that say how to run it again (resume a campaign).
    args.argv = list(sys.argv[1:] if argv is None else argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    from usnet_opt.commands._common import check_outputs, check_seeds, check_time_limits, reworded_for_args

    try:
        check_seeds(args)
        check_time_limits(args)
        check_outputs(args)  # before any work: an unwritable output fails at once
        return int(args.func(args) or 0)
    except UsnetError as exc:
        print(f"usnet-opt {args.command}: error: {reworded_for_args(exc, args)}", file=sys.stderr)
        return 2
    except MemoryError as exc:
        detail = f" ({exc})" if str(exc) else ""
        print(
            f"usnet-opt {args.command}: error: out of memory{detail}; try a smaller input (fewer UAVs).",
            file=sys.stderr,
        )
        return 2
    except KeyboardInterrupt:
        print(f"usnet-opt {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # Whoever read stdout stopped (`usnet-opt bound ... | head -1`): no traceback, and none
        # at exit either, when Python flushes what is left into the closed pipe.
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):  # a stdout without a file (captured)
            pass
        return EXIT_BROKEN_PIPE


def console() -> NoReturn:
    """The ``usnet-opt`` console script: :func:`main`, then an exit without the interpreter's teardown.

    Its time limits (``plan --time-limit``) count from the process's start, not from main's call.

    Clearing the modules of cvxpy, SciPy and PySCIPOpt at exit took 0.6 s of a 2 s ``plan`` at
    load 12 (0.05 s without it), and ``--time-limit`` promises the command's wall time. The exit
    handlers still run (logging, temporary folders, multiprocessing) and stdout and stderr are
    flushed first; only the teardown of the modules is skipped.
    """
    from usnet_opt.commands._common import COMMAND_CLOCK

    COMMAND_CLOCK.start(whole_process=True)  # the process is the command: its start-up counts
    status = main()
    atexit._run_exitfuncs()  # what Python runs at exit before its teardown
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing more can be said
            pass
    os._exit(status)


if __name__ == "__main__":  # pragma: no cover
    console()
