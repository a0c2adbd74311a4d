"""Seeded generation of initially connected swarms, and positions files (CSV ``x,y,z`` or .npy).

The paper's initial USNET is N = 200 UAVs uniform in a 1000 m x 1000 m x 100 m box (Sec. V);
its exact layout is not published, so swarms are drawn (seeded) and kept only when connected
under the link model (``method="rejection"``). That cannot succeed for thousands of UAVs at the
paper's density (:func:`paper_density_box`), so larger swarms are made by ``method="joined"``: one
uniform draw whose minority components are moved next to the largest one. Before drawing, the
memory a draw needs is estimated (:func:`swarm_memory_estimate`) and a swarm that cannot fit is
refused at once (:func:`swarm_memory_shortfall`).
"""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path
from typing import Literal

import numpy as np

from usnet_opt._validation import COORDINATE_LIMIT_M, COORDINATE_LIMIT_TEXT, as_positions, check_int
from usnet_opt.errors import DataFileError, DestructionNotFoundError, InvalidParameterError, parameter_message
from usnet_opt.graph import DENSE_LIMIT, cluster_labels, is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel
from usnet_opt.params import SwarmParameters

__all__ = [
    "POSITIONS_SUFFIXES",
    "GENERATION_METHODS",
    "REJECTION_LIMIT",
    "GenerationMethod",
    "paper_density_box",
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

GenerationMethod = Literal["auto", "rejection", "joined"]
#: The constructions of :func:`generate_connected_swarm`.
GENERATION_METHODS = ("auto", "rejection", "joined")
#: ``method="auto"`` draws by rejection up to this many UAVs (the paper's N, for which every stored
#: result, test and shipped swarm was drawn that way) and joins components beyond it.
REJECTION_LIMIT = 200
#: Rounds of candidate draws for the moved UAVs of the joined construction. A candidate is accepted
#: with probability at least pi / 6 for a distance threshold (the ball's share of its bounding
#: cube's octant), so the chance that a UAV is still unplaced after this many is below 1e-300.
_JOIN_ROUNDS = 1000
#: The paper's density: 200 UAVs per 1000 m x 1000 m x 100 m.
_PAPER_N, _PAPER_SIDE_M, _PAPER_HEIGHT_M = 200, 1000.0, 100.0


def paper_density_box(n: int) -> tuple[float, float, float]:
    """The box that holds ``n`` UAVs at the paper's density: x and y scaled by sqrt(n / 200).

    The height stays 100 m, as in the paper's 1000 m x 1000 m x 100 m box for N = 200 (Sec. V).

    Examples
    --------
    >>> paper_density_box(200)
    (1000.0, 1000.0, 100.0)
    >>> [round(side) for side in paper_density_box(10_000)]
    [7071, 7071, 100]
    """
    n = check_int(n, "n", "paper_density_box", minimum=1)
    side = _PAPER_SIDE_M * math.sqrt(n / _PAPER_N)
    return (side, side, _PAPER_HEIGHT_M)


def _resolve_method(method: str, n: int, owner: str) -> str:
    if method not in GENERATION_METHODS:
        raise InvalidParameterError(
            parameter_message("method", owner, "'auto', 'rejection' or 'joined'", method)
        )
    if method == "auto":
        return "rejection" if n <= REJECTION_LIMIT else "joined"
    return method


def uniform_positions(n: int, box: tuple[float, float, float], rng: np.random.Generator) -> np.ndarray:
    """n positions uniform in [0, box_x] x [0, box_y] x [0, box_z]."""
    return rng.uniform(0.0, 1.0, size=(n, 3)) * np.asarray(box, dtype=float)


def _link_probability(box: tuple[float, float, float], link_range: float) -> float:
    """P(two uniform points of the box are within ``link_range``), by a seeded Monte Carlo.

    The difference of two uniform points has the product density prod_i (a_i - |t_i|) / a_i^2 on
    [-a_i, a_i]; it is integrated over the ball by uniform samples of the ball's bounding box (cut
    to [-a_i, a_i]), so that the estimate keeps its relative accuracy in boxes far larger than
    the range (plain sampling of point pairs finds no linked pair there, and estimates 0).
    """
    sides = np.asarray(box, dtype=float)
    if link_range >= float(np.linalg.norm(sides)):
        return 1.0
    half = np.minimum(sides, link_range)
    rng = np.random.default_rng(0)
    samples = rng.uniform(-1.0, 1.0, size=(1 << 16, 3)) * half
    inside = np.einsum("ij,ij->i", samples, samples) <= link_range**2
    density = np.prod((sides - np.abs(samples[inside])) / sides**2, axis=1)
    return float(min(1.0, np.prod(2.0 * half) * density.sum() / samples.shape[0]))


def swarm_memory_estimate(
    n: int,
    *,
    box: tuple[float, float, float] = SwarmParameters().box_m,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    method: GenerationMethod = "auto",
) -> int:
    """Peak memory (bytes) of one draw of :func:`generate_connected_swarm`.

    A draw holds the positions twice (the draw and its scaled copy) and tests connectivity.
    By rejection up to :data:`usnet_opt.graph.DENSE_LIMIT` UAVs that takes n x n matrices;
    otherwise, and always for the joined construction, a KD-tree whose cost grows with the
    expected number of linked pairs, n (n - 1) / 2 times the probability that two uniform points
    of the box are within the link range. (The joined construction's second KD-tree, over the
    largest component, and its candidate draws for the moved UAVs take O(n) more, within the
    64 bytes per UAV allowed for the tree.)

    Examples
    --------
    >>> swarm_memory_estimate(200) < 10**6
    True
    >>> swarm_memory_estimate(100_000) > 10**10
    True
    """
    n = check_int(n, "n", "swarm_memory_estimate", minimum=0)
    method = _resolve_method(method, max(n, 1), "swarm_memory_estimate")
    positions = 48 * n
    if method == "rejection" and n <= DENSE_LIMIT:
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
    method: GenerationMethod = "auto",
) -> str | None:
    """Why a swarm of ``n`` UAVs cannot be generated in the memory available, or None if it can.

    The need is :func:`swarm_memory_estimate` for the same arguments; at most
    80% of :func:`available_memory_bytes` is planned for.

    Examples
    --------
    >>> swarm_memory_shortfall(200) is None
    True
    """
    need = swarm_memory_estimate(n, box=box, link_model=link_model, method=method)
    if need < _ALWAYS_FITS:
        return None
    available = available_memory_bytes()
    if available is None or need <= _MEMORY_SHARE * available:
        return None
    return (
        f"generating {n} UAVs in a box {tuple(box)} needs about {_gigabytes(need)}, and "
        f"{_gigabytes(available)} are available"
    )


def _rejection(n: int, box: tuple[float, float, float], link_model: LinkModel, rng: np.random.Generator,
               max_attempts: int) -> np.ndarray:
    for _ in range(max_attempts):
        positions = uniform_positions(n, box, rng)
        if is_connected(positions, link_model):
            return positions
    raise DestructionNotFoundError(
        f"generate_connected_swarm found no connected swarm of {n} UAVs in a box {tuple(box)} "
        f"with link range {link_model.range:g} m after {max_attempts} draws; use more UAVs, a smaller box "
        f"or method='joined'."
    )


def _joined(n: int, box: tuple[float, float, float], link_model: LinkModel, rng: np.random.Generator) -> np.ndarray:
    positions = uniform_positions(n, box, rng)
    count, labels = cluster_labels(positions, link_model, representation="sparse")
    if count <= 1:
        return positions
    # Ties for the largest component go to the lowest label (the one with the lowest UAV index).
    in_giant = labels == int(np.argmax(np.bincount(labels)))
    giant = positions[in_giant]
    movers = np.flatnonzero(~in_giant)
    # SciPy's spatial package is half a second of every command's start-up (the parsers import
    # this module for its constants): imported where it is used.
    from scipy.spatial import cKDTree

    anchors = giant[cKDTree(giant).query(positions[movers])[1]]
    sides = np.asarray(box, dtype=float)
    reach = float(link_model.range)
    # Candidates are uniform in the ball's bounding cube cut to the box, so the accepted ones are
    # uniform on {p in box : linked(|p - anchor|)}; the box keeps the anchor, so that set is never
    # empty and every accepted UAV links to a UAV that stays put: one pass connects the swarm.
    low, high = np.maximum(anchors - reach, 0.0), np.minimum(anchors + reach, sides)
    pending = np.arange(movers.size)
    for _ in range(_JOIN_ROUNDS):
        candidates = low[pending] + rng.uniform(0.0, 1.0, size=(pending.size, 3)) * (high[pending] - low[pending])
        offset = candidates - anchors[pending]
        squares = offset * offset
        # Summed in the order of graph._pair_distances, so a link accepted here is one the graph sees.
        accepted = link_model.linked(np.sqrt((squares[:, 0] + squares[:, 1]) + squares[:, 2]))
        positions[movers[pending[accepted]]] = candidates[accepted]
        pending = pending[~accepted]
        if pending.size == 0:
            return positions
    raise DestructionNotFoundError(
        f"generate_connected_swarm could not place {pending.size} UAVs within the link range of the largest "
        f"component after {_JOIN_ROUNDS} candidate draws each; the link model links too few distances up to "
        f"its range {reach:.1f} m."
    )


def generate_connected_swarm(
    n: int = 200,
    *,
    box: tuple[float, float, float] = SwarmParameters().box_m,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    seed: int | None = 0,
    max_attempts: int = 10_000,
    method: GenerationMethod = "auto",
) -> np.ndarray:
    """A seeded swarm of ``n`` UAVs in ``box`` that is connected under ``link_model``.

    Parameters
    ----------
    n : int
        Number of UAVs.
    box : tuple of 3 floats
        Sides of the box [0, x] x [0, y] x [0, z] in metres; :func:`paper_density_box` gives the
        paper's density for any ``n``.
    link_model : LinkModel
        Decides which distances link (120 m threshold by default).
    seed : int or None
        Seed of ``numpy.random.default_rng``.
    max_attempts : int
        Draws tried by the rejection construction.
    method : {"auto", "rejection", "joined"}
        The construction, and so the distribution drawn from:

        - ``"rejection"``: n i.i.d. uniform points of the box, drawn again until the swarm is
          connected; the result is the uniform distribution on box^n *conditioned on
          connectivity*. Its success probability falls exponentially with n at a fixed density
          (none in 300 s at 10,000 UAVs of the paper's density).
        - ``"joined"``: uniform in the box, conditioned by moving the UAVs of minority
          components. X_0 is n i.i.d. uniform points of the box; G is the largest connected
          component of X_0 (the lowest-labelled on ties) and keeps its places; every UAV j
          outside G is redrawn, independently, uniform on {p in box : linked(|p - a_j|)}, where
          a_j is the UAV of G nearest to X_0[j]. Every moved UAV links to a UAV of G, so the
          result is connected after this one pass (each candidate is accepted with probability
          at least pi / 6 under a distance threshold, and the draws are bounded). This is not
          the conditioned uniform law: moved UAVs sit within the link range of G, so they lie
          closer to other UAVs than uniform ones would. At the paper's density few are moved
          (seed 0: 3% of 1,000 UAVs, 0.3% of 10,000).
        - ``"auto"`` (default): ``"rejection"`` for n <= :data:`REJECTION_LIMIT` (200, the
          paper's N; all stored results were drawn so, and they stay bit for bit the same, with
          the same ``max_attempts`` failure), ``"joined"`` beyond.

    Returns
    -------
    ndarray of shape (n, 3)

    Raises
    ------
    InvalidParameterError
        For a bad argument, or when a draw of ``n`` UAVs would not fit in the available memory
        (checked before anything is allocated; the message gives the estimate).
    DestructionNotFoundError
        When rejection finds no connected swarm within ``max_attempts`` draws (too few UAVs for
        the box and range; ``method="joined"`` always succeeds under a distance threshold).

    See Also
    --------
    swarm_memory_estimate : the memory the chosen construction needs.

    Examples
    --------
    >>> swarm = generate_connected_swarm(200, seed=0)
    >>> swarm.shape, is_connected(swarm)
    ((200, 3), True)
    >>> big = generate_connected_swarm(2000, box=paper_density_box(2000), seed=0)
    >>> big.shape, is_connected(big)
    ((2000, 3), True)
    """
    n = check_int(n, "n", "generate_connected_swarm", minimum=1)
    max_attempts = check_int(max_attempts, "max_attempts", "generate_connected_swarm", minimum=1)
    method = _resolve_method(method, n, "generate_connected_swarm")
    SwarmParameters(n_uavs=n, box_m=tuple(box))  # validates the box
    shortfall = swarm_memory_shortfall(n, box=tuple(box), link_model=link_model, method=method)
    if shortfall is not None:
        raise InvalidParameterError(
            parameter_message("n", "generate_connected_swarm", "small enough for the available memory", n,
                              because=shortfall)
        )
    rng = np.random.default_rng(seed)
    if method == "rejection":
        return _rejection(n, tuple(box), link_model, rng, max_attempts)
    return _joined(n, tuple(box), link_model, rng)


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


def _load_npy(path: Path, subject: str) -> np.ndarray:
    with path.open("rb") as handle:
        magic = handle.read(len(_NPY_MAGIC))
    if magic != _NPY_MAGIC:
        raise DataFileError(
            f"The {subject} is not a valid .npy array file: it does not start with NumPy's "
            f".npy header (write one with numpy.save or usnet-opt swarm --out FILE.npy)."
        )
    try:
        array = np.load(path, allow_pickle=False)
    except ValueError as exc:
        if "pickle" in str(exc):
            raise DataFileError(
                f"The {subject} is not a valid .npy array file of numbers: it holds Python "
                f"objects, which are not loaded (they could run code)."
            ) from exc
        raise DataFileError(f"The {subject} is not a valid .npy array file: {exc}") from exc
    real = np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)
    if array.ndim != 2 or array.shape[1] != 3 or not real:
        raise DataFileError(
            f"The {subject} must hold a real numeric array of shape (n, 3). "
            f"Got {array.dtype} of shape {array.shape} instead."
        )
    array = array.astype(float)
    bad = np.flatnonzero(~np.isfinite(array).all(axis=1))
    if bad.size:
        raise DataFileError(
            f"The {subject} must hold finite coordinates. "
            f"Got a NaN or infinite value in array row {int(bad[0])} (counted from 0) instead."
        )
    far = np.flatnonzero((np.abs(array) > COORDINATE_LIMIT_M).any(axis=1))
    if far.size:
        raise DataFileError(
            f"The {subject} must hold {COORDINATE_LIMIT_TEXT}. "
            f"Got {np.abs(array[far[0]]).max():g} in array row {int(far[0])} (counted from 0) instead."
        )
    return array


def _parse_cell(cell: str, line: int, subject: str) -> float:
    try:
        value = float(cell)
    except ValueError:
        raise DataFileError(
            f"Line {line} of the {subject} must hold 3 numbers. Got {cell.strip()!r} instead."
        ) from None
    if not math.isfinite(value):
        raise DataFileError(
            f"Line {line} of the {subject} must hold finite numbers. Got {cell.strip()!r} instead."
        )
    if abs(value) > COORDINATE_LIMIT_M:
        raise DataFileError(
            f"Line {line} of the {subject} must hold {COORDINATE_LIMIT_TEXT}. Got {cell.strip()!r} instead."
        )
    return value


def _load_csv(path: Path, subject: str) -> np.ndarray:
    values: list[list[float]] = []
    # utf-8-sig: a spreadsheet's CSV starts with a byte-order mark; the csv module reads its
    # CRLF line ends.
    with path.open(newline="", encoding="utf-8-sig") as handle:
        reader = csv.reader(handle)
        header = next(reader, None)
        if header is None or [cell.strip().lower() for cell in header] != ["x", "y", "z"]:
            raise DataFileError(
                f"The {subject} must start with the header 'x,y,z'. "
                f"Got {','.join(header) if header is not None else 'an empty file'!r} instead."
            )
        for row in reader:
            if not any(cell.strip() for cell in row):
                continue
            line = reader.line_num  # the file's line number (1 is the header)
            if len(row) != 3:
                raise DataFileError(
                    f"Line {line} of the {subject} must have 3 values. Got {len(row)} instead."
                )
            values.append([_parse_cell(cell, line, subject) for cell in row])
    return np.array(values, dtype=float).reshape(-1, 3)


def load_positions(
    path: str | Path, *, min_count: int = 1, label: str = "positions file", option: str | None = None
) -> np.ndarray:
    """Read positions from a ``.npy`` file or a CSV with header ``x,y,z``.

    Parameters
    ----------
    path : str or Path
        A ``.npy`` file (an (n, 3) float array); any other name is read as CSV (UTF-8, with or
        without a byte-order mark, LF or CRLF line ends: a spreadsheet's CSV reads as it is).
    min_count : int, optional
        The fewest UAVs the file may hold (1 by default: a file without UAVs is refused).
    label : str, optional
        What the file is, in the errors ("positions file", "targets file", ...).
    option : str, optional
        The command-line option that named the file, given in the errors (``"--targets"``).

    Raises
    ------
    DataFileError
        When the file is missing, unreadable, lacks the header, is not a valid .npy array file,
        holds non-numeric, NaN / infinite values, coordinates beyond
        :data:`usnet_opt._validation.COORDINATE_LIMIT_M` (1e9 m), or the wrong number of columns
        (a CSV file's problems are given with the file's line number), or holds fewer than
        ``min_count`` UAVs.

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> _ = (folder / "excel.csv").write_bytes(b"\\xef\\xbb\\xbfx,y,z\\r\\n0,0,0\\r\\n100,0,0\\r\\n")
    >>> load_positions(folder / "excel.csv").tolist()
    [[0.0, 0.0, 0.0], [100.0, 0.0, 0.0]]
    """
    path = Path(path)
    subject = f"{label} {str(path)!r}" + (f" ({option})" if option else "")
    if not path.is_file():
        raise DataFileError(f"The {subject} does not exist or is not a file.")
    min_count = check_int(min_count, "min_count", "load_positions", minimum=0)
    try:
        array = _load_npy(path, subject) if _suffix(path) == ".npy" else _load_csv(path, subject)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        if isinstance(exc, DataFileError):
            raise
        raise DataFileError(f"The {subject} could not be read: {exc}") from exc
    if array.shape[0] < min_count:
        raise DataFileError(
            f"The {subject} must hold at least {min_count} UAV{'s' if min_count != 1 else ''}. "
            f"Got {array.shape[0]} UAV{'s' if array.shape[0] != 1 else ''} instead."
        )
    return as_positions(array, f"load_positions({os.fspath(path)!r})")
