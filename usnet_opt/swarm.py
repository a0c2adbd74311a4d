"""Seeded generation of initially connected swarms, and positions files (CSV ``x,y,z`` or .npy).

The paper's initial USNET is N = 200 UAVs uniform in a 1000 m x 1000 m x 100 m box (Sec. V);
its exact layout is not published, so swarms are drawn (seeded) and kept only when connected
under the link model.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from usnet_opt._validation import as_positions, check_int
from usnet_opt.errors import DataFileError, DestructionNotFoundError
from usnet_opt.graph import is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel
from usnet_opt.params import SwarmParameters

__all__ = ["generate_connected_swarm", "uniform_positions", "save_positions", "load_positions"]


def uniform_positions(n: int, box: tuple[float, float, float], rng: np.random.Generator) -> np.ndarray:
    """n positions uniform in [0, box_x] x [0, box_y] x [0, box_z]."""
    return rng.uniform(0.0, 1.0, size=(n, 3)) * np.asarray(box, dtype=float)


def generate_connected_swarm(
    n: int = 200,
    *,
    box: tuple[float, float, float] = SwarmParameters().box_m,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    seed: int | None = 0,
    max_attempts: int = 10_000,
) -> np.ndarray:
    """Draw uniform swarms until one is connected under ``link_model``.

    Raises
    ------
    DestructionNotFoundError
        When no connected swarm appears within ``max_attempts`` draws (too few UAVs for the
        box and range).

    Examples
    --------
    >>> swarm = generate_connected_swarm(200, seed=0)
    >>> swarm.shape, is_connected(swarm)
    ((200, 3), True)
    """
    n = check_int(n, "n", "generate_connected_swarm", minimum=1)
    max_attempts = check_int(max_attempts, "max_attempts", "generate_connected_swarm", minimum=1)
    SwarmParameters(n_uavs=n, box_m=tuple(box))  # validates the box
    rng = np.random.default_rng(seed)
    for _ in range(max_attempts):
        positions = uniform_positions(n, box, rng)
        if is_connected(positions, link_model):
            return positions
    raise DestructionNotFoundError(
        f"generate_connected_swarm found no connected swarm of {n} UAVs in a box {tuple(box)} "
        f"with link range {link_model.range:.1f} m after {max_attempts} draws; use more UAVs or a smaller box."
    )


def save_positions(path: str | Path, positions: np.ndarray) -> Path:
    """Write positions to ``path``: ``.npy`` as a float array, anything else as CSV ``x,y,z``."""
    positions = as_positions(positions, "save_positions")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".npy":
        np.save(path, positions, allow_pickle=False)
    else:
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(["x", "y", "z"])
        writer.writerows([[repr(float(v)) for v in row] for row in positions])
        path.write_text(buffer.getvalue())
    return path


def load_positions(path: str | Path) -> np.ndarray:
    """Read positions from a ``.npy`` file or a CSV with header ``x,y,z``.

    Raises
    ------
    DataFileError
        When the file is missing, unreadable, lacks the header, or holds non-numeric,
        NaN / infinite values or the wrong number of columns.
    """
    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"The positions file {str(path)!r} does not exist or is not a file.")
    try:
        if path.suffix == ".npy":
            array = np.load(path, allow_pickle=False)
        else:
            with path.open(newline="") as handle:
                rows = list(csv.reader(handle))
            if not rows or [cell.strip().lower() for cell in rows[0]] != ["x", "y", "z"]:
                raise DataFileError(
                    f"The positions file {str(path)!r} must start with the header 'x,y,z'. "
                    f"Got {','.join(rows[0]) if rows else 'an empty file'!r} instead."
                )
            body = [row for row in rows[1:] if any(cell.strip() for cell in row)]
            for number, row in enumerate(body, start=2):
                if len(row) != 3:
                    raise DataFileError(
                        f"Line {number} of the positions file {str(path)!r} must have 3 values. Got {len(row)} instead."
                    )
            array = np.array([[float(cell) for cell in row] for row in body], dtype=float).reshape(-1, 3)
    except DataFileError:
        raise
    except (OSError, ValueError) as exc:
        raise DataFileError(f"The positions file {str(path)!r} could not be read: {exc}") from exc
    try:
        return as_positions(array, f"load_positions({str(path)!r})")
    except ValueError as exc:
        raise DataFileError(str(exc)) from exc
