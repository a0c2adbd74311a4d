"""Seeded generation of initially connected swarms, and positions files (CSV ``x,y,z`` or .npy).

The paper's initial USNET is N = 200 UAVs uniform in a 1000 m x 1000 m x 100 m box (Sec. V);
its exact layout is not published, so swarms are drawn (seeded) and kept only when connected
under the link model. Before drawing, the memory a draw needs is estimated
(:func:`swarm_memory_estimate`) and a swarm that cannot fit is refused at once
(:func:`swarm_memory_shortfall`).
"""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path

import numpy as np

from usnet_opt._validation import as_positions, check_int
from usnet_opt.errors import DataFileError, DestructionNotFoundError, InvalidParameterError, parameter_message
from usnet_opt.graph import DENSE_LIMIT, is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel
from usnet_opt.params import SwarmParameters

__all__ = [
    "POSITIONS_SUFFIXES",
    "generate_connected_swarm",
    "uniform_positions",
    "save_positions",
    "load_positions",
    "swarm_memory_estimate",
    "available_memory_bytes",
    "swarm_memory_shortfall",
]

#: The file name endings of positions files: CSV with header ``x,y,z``, or NumPy's .npy.
POSITIONS_SUFFIXES = (".csv", ".npy")

#: Peak bytes per linked pair of the sparse (KD-tree) connectivity test (85 to 97 measured at
#: 8,000 to 30,000 UAVs in the paper's box), and per entry of the dense one's n x n matrices (10).
_BYTES_PER_PAIR = 100
_BYTES_PER_DENSE_ENTRY = 13
#: Only this share of the available memory is planned for (other processes need the rest).
_MEMORY_SHARE = 0.8
#: Below this estimate the available memory is not even looked up.
_ALWAYS_FITS = 1 << 28
_NPY_MAGIC = b"\x93NUMPY"


def uniform_positions(n: int, box: tuple[float, float, float], rng: np.random.Generator) -> np.ndarray:
    """n positions uniform in [0, box_x] x [0, box_y] x [0, box_z]."""
    return rng.uniform(0.0, 1.0, size=(n, 3)) * np.asarray(box, dtype=float)


def _link_probability(box: tuple[float, float, float], link_range: float) -> float:
    """P(two uniform points of the box are within ``link_range``), by a seeded Monte Carlo."""
    sides = np.asarray(box, dtype=float)
    if link_range >= float(np.linalg.norm(sides)):
        return 1.0
    rng = np.random.default_rng(0)
    samples = 1 << 16
    differences = (rng.uniform(size=(samples, 3)) - rng.uniform(size=(samples, 3))) * sides
    return float(np.count_nonzero(np.einsum("ij,ij->i", differences, differences) <= link_range**2)) / samples


def swarm_memory_estimate(
    n: int,
    *,
    box: tuple[float, float, float] = SwarmParameters().box_m,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
) -> int:
    """Peak memory (bytes) of one draw of :func:`generate_connected_swarm`.

    A draw holds the positions twice (the draw and its scaled copy) and tests connectivity:
    with n x n matrices up to :data:`usnet_opt.graph.DENSE_LIMIT` UAVs, beyond it with a
    KD-tree whose cost grows with the expected number of linked pairs, n (n - 1) / 2 times
    the probability that two uniform points of the box are within the link range.

    Examples
    --------
    >>> swarm_memory_estimate(200) < 10**6
    True
    >>> swarm_memory_estimate(100_000) > 10**10
    True
    """
    n = check_int(n, "n", "swarm_memory_estimate", minimum=0)
    positions = 48 * n
    if n <= DENSE_LIMIT:
        return positions + _BYTES_PER_DENSE_ENTRY * n * n
    pairs = n * (n - 1) / 2 * _link_probability(tuple(box), float(link_model.range))
    return int(positions + 64 * n + _BYTES_PER_PAIR * pairs)


def _read_kib(path: str, field: str) -> int | None:
    try:
        with open(path) as handle:
            for line in handle:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def _read_int(path: str) -> int | None:
    try:
        with open(path) as handle:
            return int(handle.read().strip())
    except (OSError, ValueError):
        return None  # missing, or "max" (no limit)


def available_memory_bytes() -> int | None:
    """Memory this process may still allocate, or None where it cannot be told.

    The smallest of the system's available memory (``MemAvailable``), the cgroup's limit less
    its usage (v2 or v1) and the address-space limit (``ulimit -v``) less the process's size.
    """
    limits = [value for value in (_read_kib("/proc/meminfo", "MemAvailable"),) if value is not None]
    for limit_file, usage_file in (
        ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
        ("/sys/fs/cgroup/memory/memory.limit_in_bytes", "/sys/fs/cgroup/memory/memory.usage_in_bytes"),
    ):
        limit, usage = _read_int(limit_file), _read_int(usage_file)
        if limit is not None and usage is not None and limit < 1 << 60:
            limits.append(max(limit - usage, 0))
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft != resource.RLIM_INFINITY:
            limits.append(max(soft - (_read_kib("/proc/self/status", "VmSize") or 0), 0))
    except (ImportError, OSError, ValueError):
        pass
    return min(limits) if limits else None


def _gigabytes(count: float) -> str:
    return f"{count / 1e9:,.1f} GB"


def swarm_memory_shortfall(
    n: int,
    *,
    box: tuple[float, float, float] = SwarmParameters().box_m,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
) -> str | None:
    """Why a swarm of ``n`` UAVs cannot be generated in the memory available, or None if it can.

    Examples
    --------
    >>> swarm_memory_shortfall(200) is None
    True
    """
    need = swarm_memory_estimate(n, box=box, link_model=link_model)
    if need < _ALWAYS_FITS:
        return None
    available = available_memory_bytes()
    if available is None or need <= _MEMORY_SHARE * available:
        return None
    return (
        f"generating {n} UAVs in a box {tuple(box)} needs about {_gigabytes(need)}, and "
        f"{_gigabytes(available)} are available"
    )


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
    InvalidParameterError
        For a bad argument, or when a draw of ``n`` UAVs would not fit in the available memory
        (checked before anything is allocated; the message gives the estimate).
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
    shortfall = swarm_memory_shortfall(n, box=tuple(box), link_model=link_model)
    if shortfall is not None:
        raise InvalidParameterError(
            parameter_message("n", "generate_connected_swarm", "small enough for the available memory", n,
                              because=shortfall)
        )
    rng = np.random.default_rng(seed)
    for _ in range(max_attempts):
        positions = uniform_positions(n, box, rng)
        if is_connected(positions, link_model):
            return positions
    raise DestructionNotFoundError(
        f"generate_connected_swarm found no connected swarm of {n} UAVs in a box {tuple(box)} "
        f"with link range {link_model.range:.1f} m after {max_attempts} draws; use more UAVs or a smaller box."
    )


def _suffix(path: Path) -> str:
    return path.suffix.lower()


def save_positions(path: str | Path, positions: np.ndarray) -> Path:
    """Write positions to ``path``: ``.npy`` as a float array, ``.csv`` as CSV ``x,y,z``.

    Raises
    ------
    InvalidParameterError
        When ``path`` ends in neither ``.csv`` nor ``.npy``.
    InvalidPositionsError
        When ``positions`` is not an (n, 3) array of finite numbers.
    """
    positions = as_positions(positions, "save_positions")
    path = Path(path)
    if _suffix(path) not in POSITIONS_SUFFIXES:
        raise InvalidParameterError(
            parameter_message("path", "save_positions", "a file name ending in .csv or .npy", str(path))
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    if _suffix(path) == ".npy":
        with path.open("wb") as handle:  # a handle: np.save would append ".npy" to "x.NPY"
            np.save(handle, positions, allow_pickle=False)
    else:
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(["x", "y", "z"])
        writer.writerows([[repr(float(v)) for v in row] for row in positions])
        path.write_text(buffer.getvalue())
    return path


def _load_npy(path: Path) -> np.ndarray:
    shown = str(path)
    with path.open("rb") as handle:
        magic = handle.read(len(_NPY_MAGIC))
    if magic != _NPY_MAGIC:
        raise DataFileError(
            f"The positions file {shown!r} is not a valid .npy array file: it does not start with NumPy's "
            f".npy header (write one with numpy.save or usnet-opt swarm --out FILE.npy)."
        )
    try:
        array = np.load(path, allow_pickle=False)
    except ValueError as exc:
        if "pickle" in str(exc):
            raise DataFileError(
                f"The positions file {shown!r} is not a valid .npy array file of numbers: it holds Python "
                f"objects, which are not loaded (they could run code)."
            ) from exc
        raise DataFileError(f"The positions file {shown!r} is not a valid .npy array file: {exc}") from exc
    if array.ndim != 2 or array.shape[1] != 3 or not np.issubdtype(array.dtype, np.number):
        raise DataFileError(
            f"The positions file {shown!r} must hold a numeric array of shape (n, 3). "
            f"Got {array.dtype} of shape {array.shape} instead."
        )
    array = array.astype(float)
    bad = np.flatnonzero(~np.isfinite(array).all(axis=1))
    if bad.size:
        raise DataFileError(
            f"The positions file {shown!r} must hold finite coordinates. "
            f"Got a NaN or infinite value in array row {int(bad[0])} (counted from 0) instead."
        )
    return array


def _parse_cell(cell: str, line: int, shown: str) -> float:
    try:
        value = float(cell)
    except ValueError:
        raise DataFileError(
            f"Line {line} of the positions file {shown!r} must hold 3 numbers. Got {cell.strip()!r} instead."
        ) from None
    if not math.isfinite(value):
        raise DataFileError(
            f"Line {line} of the positions file {shown!r} must hold finite numbers. Got {cell.strip()!r} instead."
        )
    return value


def _load_csv(path: Path) -> np.ndarray:
    shown = str(path)
    values: list[list[float]] = []
    with path.open(newline="") as handle:
        reader = csv.reader(handle)
        header = next(reader, None)
        if header is None or [cell.strip().lower() for cell in header] != ["x", "y", "z"]:
            raise DataFileError(
                f"The positions file {shown!r} must start with the header 'x,y,z'. "
                f"Got {','.join(header) if header is not None else 'an empty file'!r} instead."
            )
        for row in reader:
            if not any(cell.strip() for cell in row):
                continue
            line = reader.line_num  # the file's line number (1 is the header)
            if len(row) != 3:
                raise DataFileError(
                    f"Line {line} of the positions file {shown!r} must have 3 values. Got {len(row)} instead."
                )
            values.append([_parse_cell(cell, line, shown) for cell in row])
    return np.array(values, dtype=float).reshape(-1, 3)


def load_positions(path: str | Path, *, min_count: int = 1) -> np.ndarray:
    """Read positions from a ``.npy`` file or a CSV with header ``x,y,z``.

    Parameters
    ----------
    path : str or Path
        A ``.npy`` file (an (n, 3) float array); any other name is read as CSV.
    min_count : int, optional
        The fewest UAVs the file may hold (1 by default: a file without UAVs is refused).

    Raises
    ------
    DataFileError
        When the file is missing, unreadable, lacks the header, is not a valid .npy array file,
        holds non-numeric, NaN / infinite values or the wrong number of columns (a CSV file's
        problems are given with the file's line number), or holds fewer than ``min_count`` UAVs.
    """
    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"The positions file {str(path)!r} does not exist or is not a file.")
    min_count = check_int(min_count, "min_count", "load_positions", minimum=0)
    try:
        array = _load_npy(path) if _suffix(path) == ".npy" else _load_csv(path)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        if isinstance(exc, DataFileError):
            raise
        raise DataFileError(f"The positions file {str(path)!r} could not be read: {exc}") from exc
    if array.shape[0] < min_count:
        raise DataFileError(
            f"The positions file {str(path)!r} must hold at least {min_count} UAV{'s' if min_count != 1 else ''}. "
            f"Got {array.shape[0]} UAVs instead."
        )
    return as_positions(array, f"load_positions({os.fspath(path)!r})")
