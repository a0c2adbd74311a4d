"""The ``usnet-opt`` command.

Subcommands are discovered from the modules of :mod:`usnet_opt.commands`; each defines
``register(subparsers)``. Heavy imports (torch, solvers, validation, reports) happen inside the
command that needs them, so ``usnet-opt --help`` stays fast and ``usnet_opt`` never imports the
packages above it at import time.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from typing import Sequence

from usnet_opt.errors import UsnetError

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every discovered subcommand."""
    from usnet_opt import __version__, commands

    parser = argparse.ArgumentParser(
        prog="usnet-opt",
        description=(
            "Resilient UAV swarm networks: reproduce, verify and report the CR-MGC paper "
            "(GCN-based connectivity restoration after destructions)."
        ),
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
    """Entry point of the console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except UsnetError as exc:
        print(f"usnet-opt {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"usnet-opt {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
