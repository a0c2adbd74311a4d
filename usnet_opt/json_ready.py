"""One conversion of Python, NumPy and toolkit values to plain JSON types.

:func:`to_json_ready` is the toolkit's one JSON sanitiser: the CLI's ``--json`` output, the
campaign's stored metrics and trial keys, solver results, property verdicts and the claims
ledger all go through it. It imports nothing heavy (NumPy scalars, arrays and torch tensors are
recognised by their ``item`` / ``tolist`` methods), so any layer may use it.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import os
from collections.abc import Mapping
from typing import Any

from usnet_opt.errors import InvalidParameterError

__all__ = ["to_json_ready"]


def to_json_ready(value: Any, *, strict: bool = False, where: str = "value") -> Any:
    """Return ``value`` as plain JSON types (dict with str keys, list, str, int, float, bool, None).

    Parameters
    ----------
    value : object
        What to convert. Always accepted: None, bool, str, int, float, mappings, lists and
        tuples, NumPy scalars and arrays (anything with ``tolist`` or ``item``, e.g. torch
        tensors). Accepted unless ``strict``: enums (their value), objects with a ``to_dict()``
        method, other dataclasses (their fields), paths (their text), sets (sorted) and
        mapping keys that are not strings (their text).
    strict : bool, optional
        Refuse what has no single JSON spelling instead of converting it: non-finite floats,
        non-string keys and every type outside the always-accepted ones. Content keys (trial
        keys) use this, so that two different values can never give the same text.
    where : str, optional
        How to name ``value`` in the error message of ``strict`` mode.

    Returns
    -------
    object
        The JSON-ready copy. Non-finite floats become None (JSON has no NaN or infinity).

    Raises
    ------
    InvalidParameterError
        In ``strict`` mode, for a non-finite float, a non-string key or an unsupported type.
    TypeError
        Otherwise, for a value of a type it does not know.

    Examples
    --------
    >>> import numpy as np
    >>> to_json_ready({"a": np.float32(0.5), "b": np.arange(3), "c": (1, float("nan"))})
    {'a': 0.5, 'b': [0, 1, 2], 'c': [1, None]}
    >>> to_json_ready({1: np.bool_(True)})
    {'1': True}
    >>> to_json_ready(float("inf"), strict=True, where="parameters of trial 'e'")
    Traceback (most recent call last):
    ...
    usnet_opt.errors.InvalidParameterError: The parameters of trial 'e' must hold finite numbers (JSON has no NaN or infinity). Got inf instead.
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, enum.Enum) and not strict:
        return to_json_ready(value.value, where=where)
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        if math.isfinite(value):
            return float(value)
        if strict:
            raise InvalidParameterError(
                f"The {where} must hold finite numbers (JSON has no NaN or infinity). Got {value!r} instead."
            )
        return None
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for name, item in value.items():
            if not isinstance(name, str):
                if strict:
                    raise InvalidParameterError(f"The {where} must have string keys. Got the key {name!r} instead.")
                name = str(to_json_ready(name, where=where))
            out[name] = to_json_ready(item, strict=strict, where=where)
        return out
    if isinstance(value, (list, tuple)):
        return [to_json_ready(item, strict=strict, where=where) for item in value]
    # NumPy scalars / arrays (and torch tensors) without importing NumPy here.
    if callable(getattr(value, "tolist", None)):
        return to_json_ready(value.tolist(), strict=strict, where=where)
    if callable(getattr(value, "item", None)):
        return to_json_ready(value.item(), strict=strict, where=where)
    if not strict:
        if callable(getattr(value, "to_dict", None)):
            return to_json_ready(value.to_dict(), where=where)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            return to_json_ready(dataclasses.asdict(value), where=where)
        if isinstance(value, os.PathLike):
            return os.fspath(value)
        if isinstance(value, (set, frozenset)):
            items = [to_json_ready(item, where=where) for item in value]
            return sorted(items, key=repr)
        raise TypeError(f"Object of type {type(value).__name__} is not JSON serializable")
    raise InvalidParameterError(
        f"The {where} must be JSON-ready (dict, list, str, int, float, bool or None). "
        f"Got a value of type {type(value).__name__} instead."
    )
