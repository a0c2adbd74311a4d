"""What every experiment module is made of: a strict record type and the spec of an experiment.

An experiment module (:mod:`validation.experiments.one_off`, ...) holds

* ``build_trials(profile) -> list[Trial]``: the campaign trials of a profile;
* its trial function ``function(parameters, seed) -> dict``, which returns ``Record(...).to_dict()``;
* ``Record``: a frozen dataclass derived from :class:`ExperimentRecord`, the one schema of what
  the store holds for that experiment. Figures and tables read ``Record.from_dict(metrics)``,
  which refuses a missing or an unknown field, so a renamed metric breaks the report's tests
  instead of leaving a figure empty;
* ``SPECS``: the :class:`ExperimentSpec` of each experiment the module runs (the figure, what
  the paper reports, the trial function, the record type and the version).

Records hold plain values: numbers, strings, None, tuples (stored as JSON lists), dicts, and
nested records (for example the per-method traces of Fig. 12).
"""

from __future__ import annotations

import functools
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, ClassVar, TypeVar

from usnet_opt.campaign import Trial
from usnet_opt.errors import UsnetError
from usnet_opt.json_ready import to_json_ready

__all__ = ["ExperimentRecord", "ExperimentSpec", "RecordSchemaError"]

_R = TypeVar("_R", bound="ExperimentRecord")


class RecordSchemaError(UsnetError, ValueError):
    """A stored record does not have the fields of its experiment's record type."""


@dataclass(frozen=True)
class ExperimentRecord:
    """Base of the experiments' records: a frozen dataclass with a strict dict round trip.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True)
    ... class Point(ExperimentRecord):
    ...     x: float
    ...     tags: tuple[str, ...]
    >>> Point.from_dict({"x": 1.5, "tags": ["a", "b"]})
    Point(x=1.5, tags=('a', 'b'))
    >>> Point(2.0, ("c",)).to_dict()
    {'x': 2.0, 'tags': ['c']}
    >>> Point.from_dict({"x": 1.5, "tag": []})
    Traceback (most recent call last):
    ...
    validation.experiments.base.RecordSchemaError: A Point record must have the fields ['tags', 'x']; missing: ['tags']; unknown: ['tag']. The store holds records of another schema: run the experiment again (its version changes with the schema).
    """

    #: How error messages name the record type (set by the subclasses: ``"one_off.Record"``).
    schema_name: ClassVar[str] = ""

    def to_dict(self) -> dict[str, Any]:
        """The record as plain JSON types (tuples become lists, nested records dicts)."""
        return {item.name: _plain(getattr(self, item.name)) for item in fields(self)}

    @classmethod
    def from_dict(cls: type[_R], data: Mapping[str, Any]) -> _R:
        """The record of ``data`` (what :meth:`to_dict` wrote, e.g. a stored trial's metrics).

        Raises
        ------
        RecordSchemaError
            If ``data`` is not a mapping, lacks a field or has a field the record does not know.
        """
        name = cls.schema_name or cls.__qualname__
        if not isinstance(data, Mapping):
            raise RecordSchemaError(f"A {name} record must be a mapping of its fields. Got {type(data).__name__} instead.")
        names = [item.name for item in fields(cls)]
        missing = [field_name for field_name in names if field_name not in data]
        unknown = sorted(str(key) for key in data if key not in names)
        if missing or unknown:
            raise RecordSchemaError(
                f"A {name} record must have the fields {sorted(names)}; missing: {missing}; unknown: {unknown}. "
                "The store holds records of another schema: run the experiment again (its version changes with "
                "the schema)."
            )
        hints = _hints(cls)
        return cls(**{field_name: _decode(hints[field_name], data[field_name], f"{name}.{field_name}") for field_name in names})


def _plain(value: Any) -> Any:
    if isinstance(value, ExperimentRecord):
        return value.to_dict()
    if isinstance(value, Mapping):
        return {str(key): _plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(item) for item in value]
    return to_json_ready(value)


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    # Resolved once per class: the annotations are strings (postponed evaluation).
    return typing.get_type_hints(cls)


def _decode(hint: Any, value: Any, where: str) -> Any:
    """``value`` (plain JSON) as the type ``hint`` names: tuples, nested records, dicts of them."""
    if value is None:
        return None
    origin = typing.get_origin(hint)
    if origin is typing.Union or origin is types.UnionType:
        options = [arg for arg in typing.get_args(hint) if arg is not type(None)]
        return _decode(options[0], value, where) if len(options) == 1 else value
    if isinstance(hint, type) and issubclass(hint, ExperimentRecord):
        return hint.from_dict(value)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise RecordSchemaError(f"The field {where} must be a list. Got {type(value).__name__} instead.")
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_decode(args[0], item, where) for item in value)
        if len(args) != len(value):
            raise RecordSchemaError(f"The field {where} must hold {len(args)} values. Got {len(value)} instead.")
        return tuple(_decode(arg, item, where) for arg, item in zip(args, value))
    if origin is dict:
        if not isinstance(value, Mapping):
            raise RecordSchemaError(f"The field {where} must be a mapping. Got {type(value).__name__} instead.")
        _, item_hint = typing.get_args(hint)
        return {key: _decode(item_hint, item, where) for key, item in value.items()}
    return value


@dataclass(frozen=True)
class ExperimentSpec:
    """One experiment: a figure of the paper (or a study of ours), its trials' function and record.

    Attributes
    ----------
    name : str
        The experiment's name in the store (``"fig11"``) and for ``usnet-opt report --only``.
    figure : str
        The paper's figure(s) it reproduces (``"Fig. 11 and Fig. 17"``), or ``"(ours)"``.
    title : str
    paper_says : str
        What the paper reports, shown beside what the records show.
    function : str
        The trial function, ``"module:function"``.
    record : type
        The :class:`ExperimentRecord` subclass of the trial function's records.
    version : str
        The trial version: part of every trial key, bumped whenever the records change, so
        results of an older version are never reused.
    """

    name: str
    figure: str
    title: str
    paper_says: str
    function: str
    record: type[ExperimentRecord]
    version: str

    def trial(self, parameters: Mapping[str, Any], seed: int) -> Trial:
        """A trial of this experiment (its name and version) with ``parameters`` and ``seed``."""
        return Trial(self.name, dict(parameters), seed=seed, version=self.version)
