"""Reading the instance sets' shipped data files, each checked against the sha256 of its provenance.

The peers' swarms, logs and tables ship in ``usnet_opt/data`` beside a provenance JSON that gives
each file's source and sha256; a file that fails its check is refused (:class:`DataFileError`),
so a tampered or truncated copy never becomes an instance. :func:`indices_sha256` (from
:mod:`usnet_opt.hashing`) is the one encoding of a destroyed index set that every instance set
and experiment stores.
"""

from __future__ import annotations

import csv
import hashlib
import io
from importlib import resources

import numpy as np

from usnet_opt.errors import DataFileError
from usnet_opt.hashing import indices_sha256

__all__ = ["indices_sha256", "package_data_text", "checked_package_text", "positions_from_csv_text"]


def _package_bytes(name: str) -> bytes:
    try:
        return resources.files("usnet_opt.data").joinpath(name).read_bytes()
    except OSError as exc:
        raise DataFileError(
            f"The package data file usnet_opt/data/{name} cannot be read ({exc}); the package-data entry of "
            "pyproject.toml must ship usnet_opt/data/*.csv and *.json."
        ) from exc


def package_data_text(name: str) -> str:
    """The text of ``usnet_opt/data/NAME`` (UTF-8), unchecked: for the provenance files themselves.

    Raises
    ------
    DataFileError
        When the file is missing or not UTF-8.
    """
    try:
        return _package_bytes(name).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DataFileError(f"The package data file usnet_opt/data/{name} is not UTF-8 text ({exc}).") from exc


def checked_package_text(name: str, expected_sha256: str) -> str:
    """The text of ``usnet_opt/data/NAME`` after its bytes pass the sha256 check.

    Hashed as bytes: text mode would translate line endings and change the hash.

    Raises
    ------
    DataFileError
        When the file is missing, not UTF-8, or its sha256 is not ``expected_sha256``.
    """
    raw = _package_bytes(name)
    if hashlib.sha256(raw).hexdigest() != expected_sha256:
        raise DataFileError(f"The package data file usnet_opt/data/{name} fails its sha256 check (expected {expected_sha256}).")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DataFileError(f"The package data file usnet_opt/data/{name} is not UTF-8 text ({exc}).") from exc


def positions_from_csv_text(text: str, name: str) -> np.ndarray:
    """(n, 3) positions of a shipped ``x,y,z`` CSV, read-only.

    Raises
    ------
    DataFileError
        When a row lacks a column or holds a value that is not a finite number.
    """
    try:
        rows = list(csv.DictReader(io.StringIO(text)))
        array = np.array([[float(row["x"]), float(row["y"]), float(row["z"])] for row in rows], dtype=float)
    except (KeyError, TypeError, ValueError) as exc:
        raise DataFileError(f"The package data file usnet_opt/data/{name} is not an x,y,z positions CSV ({exc!r}).") from exc
    if array.ndim != 2 or array.shape[1] != 3 or not np.isfinite(array).all():
        raise DataFileError(f"The package data file usnet_opt/data/{name} must hold finite x, y, z rows.")
    array.setflags(write=False)
    return array
