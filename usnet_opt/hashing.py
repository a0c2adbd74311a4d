"""The toolkit's one encoding of an instance's hashes: positions and destroyed index sets.

Every record, manifest and instance set hashes its instances with these two functions, so that
a trial stored by one experiment and an instance rebuilt by another can be matched by hash.

Examples
--------
>>> indices_sha256([3, 1]) == indices_sha256(np.array([1, 3]))
True
>>> positions_sha256(np.zeros((0, 3)))
'e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855'
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable

import numpy as np

__all__ = ["POSITIONS_ENCODING", "DESTROYED_ENCODING", "positions_sha256", "indices_sha256"]

POSITIONS_ENCODING = "sha256 of the C-order bytes of the (n, 3) positions as little-endian float64 ('<f8')"
DESTROYED_ENCODING = "sha256 of the bytes of the sorted destroyed indices as little-endian int64 ('<i8')"


def positions_sha256(positions: np.ndarray) -> str:
    """The sha256 (hex) of a positions array (:data:`POSITIONS_ENCODING`): the array as a C-ordered
    ``(n, 3)`` array of little-endian float64, its raw bytes, no header or shape."""
    array = np.ascontiguousarray(np.asarray(positions, dtype="<f8").reshape(-1, 3))
    return hashlib.sha256(array.tobytes()).hexdigest()


def indices_sha256(indices: Iterable[int] | np.ndarray) -> str:
    """The sha256 (hex) of a destroyed index set (:data:`DESTROYED_ENCODING`): the indices sorted
    ascending as little-endian int64, their raw bytes, so the order of the draw does not matter."""
    array = np.sort(np.asarray(list(indices), dtype="<i8"))
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()
