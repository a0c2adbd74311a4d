"""Helpers shared by the subcommands (private)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

__all__ = ["add_link_model_argument", "emit", "json_default"]


def add_link_model_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--link-model",
        default="threshold",
        help="link model: 'threshold' (120 m, the paper's simplification), 'threshold:R', "
        "'clec-rician', 'clec-printed' or 'clec-none' (default: %(default)s)",
    )


def json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def emit(payload: dict[str, Any], *, as_json: bool, lines: list[str]) -> None:
    """Print ``payload`` as one JSON object, or the human-readable ``lines``."""
    if as_json:
        json.dump(payload, sys.stdout, default=json_default, allow_nan=False)
        sys.stdout.write("\n")
    else:
        print("\n".join(lines))
