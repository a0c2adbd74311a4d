"""What every experiment module is made of: a strict record type and the spec of an experiment.

An experiment module (:mod:`validation.experiments.one_off`, ...) holds

* ``build_trials(profile) -> list[Trial]``: the campaign trials of a profile;
* its trial function ``function(parameters, seed) -> dict``, which returns ``Record(...).to_dict()``;
* ``Record``: a frozen dataclass derived from :class:`ExperimentRecord`, the one schema of what
  the store holds for that experiment. Figures and tables read ``Record.from_dict(metrics)``,
  which refuses a missing or an unknown field, so a renamed metric breaks the report's tests
  instead of leaving a figure empty;
* ``SPECS``: the :class:`ExperimentSpec` of each experiment the module runs (the figure, what
  the paper reports, the trial function, the record type and the version);
* ``EXPERIMENT``: its :class:`Experiment`, the one declaration the catalogue, the report and the
  manifest read: the specs, the trial builder, the report's figures and section, how the
  manifest names its instances, and its place in the report. Nothing else lists an experiment:
  :mod:`validation.experiments.catalogue` finds every module of this package that has an
  ``EXPERIMENT`` (and any declaration added with
  :func:`~validation.experiments.catalogue.register_experiment`).

The report is a layer above validation, so a declaration names the report's figures and
section builders by their ``"module:attribute"`` address (as a spec names its trial function),
resolved by :mod:`reports` when it renders; a declaration made outside the package (a test, a
plug-in) may give the objects themselves.

Records hold plain values: numbers, strings, None, tuples (stored as JSON lists), dicts, and
nested records (for example the per-method traces of Fig. 12).
"""

from __future__ import annotations

import functools
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar, TypeVar

from usnet_opt.campaign import Trial
from usnet_opt.errors import UsnetError
from usnet_opt.json_ready import to_json_ready

__all__ = ["Experiment", "ExperimentRecord", "ExperimentSpec", "InstanceHashes", "RecordSchemaError", "ReportSection",
           "INSTANCE_KIND_CHOICES"]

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


#: How a trial's instance is made, as the manifest names it: ``"one-off"`` (the seeded swarm and a
#: seeded breaking UED), ``"general"`` (the seeded swarm; a scenario's destructions drawn during
#: the run), ``"scale"``, ``"mdsg"``, ``"stored"`` (a benchmark's own cases), ``"none"`` (no
#: swarm: meta-training, the claims ledger). Whatever the kind, the trial that built the instance
#: stores its hashes in its record (:class:`InstanceHashes`); the manifest reads them there.
INSTANCE_KIND_CHOICES = ("one-off", "general", "scale", "mdsg", "stored", "none")


@dataclass(frozen=True)
class InstanceHashes(ExperimentRecord):
    """The hashes of the instance a trial built, stored in its record for the report's manifest.

    Attributes
    ----------
    swarm_sha256 : str
        The initial swarm (:func:`usnet_opt.hashing.positions_sha256`).
    positions_sha256 : str
        The positions the trial's method starts from (the remaining UAVs after a one-off UED; the
        whole swarm for a general UED, whose destructions come during the run).
    destroyed_sha256 : str
        The destroyed set (:func:`usnet_opt.hashing.indices_sha256`; for a general UED the UAVs
        its events destroyed).
    n_destroyed : int

    Examples
    --------
    >>> import numpy as np
    >>> hashes = InstanceHashes.of(np.zeros((3, 3)), [2], np.zeros((2, 3)))
    >>> hashes.n_destroyed, len(hashes.swarm_sha256)
    (1, 64)
    """

    schema_name = "InstanceHashes"

    swarm_sha256: str
    positions_sha256: str
    destroyed_sha256: str
    n_destroyed: int

    @classmethod
    def of(cls, swarm: Any, destroyed: Any, positions: Any) -> "InstanceHashes":
        """The hashes of an instance: its initial ``swarm``, its ``destroyed`` indices and the
        ``positions`` the method starts from."""
        from usnet_opt.hashing import indices_sha256, positions_sha256

        indices = [int(i) for i in destroyed]
        return cls(positions_sha256(swarm), positions_sha256(positions), indices_sha256(indices), len(indices))


@dataclass(frozen=True)
class ReportSection:
    """A section of the report of its own, declared by the experiment whose records it shows.

    Attributes
    ----------
    key : str
        The section's anchor (``"mdsg"``) and its context's name in the template (an identifier).
    title : str
        Its heading (and its entry in the table of contents).
    context : str or callable
        ``context(ok, *, failed, specs, store_path, chosen) -> dict``: what the template shows,
        built from the store's records only (``ok`` and ``failed``: the report's records;
        ``specs``: the experiments' specs by name; ``chosen``: the experiments ``--only`` keeps,
        or None); a ``"module:function"`` address of the report layer, or the function.
    template : str
        The Jinja2 template of the section (under ``reports/templates``), which reads the
        context as ``section.context``.
    after : str, optional
        The report's section this one follows (default ``"provenance"``: near the end).
    """

    key: str
    title: str
    context: str | Callable[..., Mapping[str, Any]]
    template: str
    after: str = "provenance"


@dataclass(frozen=True)
class Experiment:
    """Everything the toolkit knows of one experiment module, in one declaration.

    Attributes
    ----------
    specs : tuple of ExperimentSpec
        The experiments the module runs (their names, trial functions, records and versions).
    build_trials : callable
        ``build_trials(profile) -> list[Trial]`` (the sizes come from the profile); an experiment
        that ``compares_methods`` takes ``build_trials(profile, methods)`` too.
    order : float
        Its place in the catalogue and the report (smaller first).
    instance_kind : str
        One of :data:`INSTANCE_KIND_CHOICES`, as the manifest names the trials' instances.
    figures : tuple of str or objects
        The report's figures of its records: ``"module:NAME"`` addresses of
        :class:`reports.figure_spec.FigureSpec` objects (or the objects), in the report's order.
    tables : tuple of str or objects
        The report's result tables of its records: ``"module:NAME"`` addresses of
        :class:`reports.figure_spec.TableSpec` objects (or the objects), in the report's order.
    section : ReportSection, optional
        Its own section of the report, if it has one.
    compares_methods : bool or tuple of str
        Whether ``campaign_trials(methods=...)`` restricts it to the methods asked for: True for
        all its experiments, or the names of those that compare methods.
    items : tuple of (str, str), optional
        ``(field, column)`` of a record that holds one item per planner or method: the per-instance
        table (CSV, Parquet) has one row per item, named in ``column``.
    """

    specs: tuple[ExperimentSpec, ...]
    build_trials: Callable[..., list[Trial]]
    order: float
    instance_kind: str = "none"
    figures: tuple[Any, ...] = ()
    tables: tuple[Any, ...] = ()
    section: ReportSection | None = None
    compares_methods: bool | tuple[str, ...] = False
    items: tuple[str, str] | None = None
    names: tuple[str, ...] = field(init=False)

    def __post_init__(self) -> None:
        from usnet_opt.errors import InvalidParameterError, parameter_message

        if not self.specs or not all(isinstance(spec, ExperimentSpec) for spec in self.specs):
            raise InvalidParameterError(parameter_message("specs", "Experiment", "a non-empty tuple of ExperimentSpec",
                                                          self.specs))
        if self.instance_kind not in INSTANCE_KIND_CHOICES:
            raise InvalidParameterError(parameter_message("instance_kind", "Experiment", f"one of {INSTANCE_KIND_CHOICES}",
                                                          self.instance_kind))
        object.__setattr__(self, "specs", tuple(self.specs))
        object.__setattr__(self, "figures", tuple(self.figures))
        object.__setattr__(self, "tables", tuple(self.tables))
        object.__setattr__(self, "names", tuple(spec.name for spec in self.specs))
        if isinstance(self.compares_methods, tuple) and not set(self.compares_methods) <= set(self.names):
            raise InvalidParameterError(parameter_message("compares_methods", "Experiment",
                                                          f"True, False or names from {self.names}", self.compares_methods))

    @property
    def comparisons(self) -> tuple[str, ...]:
        """The names of its experiments that compare methods (:attr:`compares_methods`)."""
        if isinstance(self.compares_methods, tuple):
            return self.compares_methods
        return self.names if self.compares_methods else ()

    def trials(self, profile: str, methods: tuple[str, ...] | None = None) -> list[Trial]:
        """The trials of ``profile`` (only ``methods``, where it compares methods and some are asked for)."""
        if self.compares_methods and methods:
            return self.build_trials(profile, methods)
        return self.build_trials(profile)
