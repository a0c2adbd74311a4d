"""Trial specification and its content key.

A trial is one deterministic unit of work of a campaign: an experiment name, a dictionary of
JSON-ready parameters and an integer seed, evaluated by a *trial function*
``function(parameters, seed) -> dict`` into a record of metrics. Its key is the SHA-256 of the
canonical JSON of exactly what changes the result -- the experiment name, the parameters, the
seed and, when given, the version string of the experiment function -- and of nothing else
(never store paths, executors, worker counts, logging or output options, nor the tag of the run
that asked for it, such as a report's profile), so a campaign that is re-run with other run
options, or for another profile that plans the same trial, finds and reuses every finished trial.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.json_ready import to_json_ready

__all__ = ["Trial", "canonical_json", "trial_key", "KEY_SCHEME"]

#: Identifies the key derivation; it is hashed into every key so that a future change of the
#: derivation can never silently collide with keys of the current one.
KEY_SCHEME = "usnet-opt-trial/1"


def canonical_json(value: Any, *, where: str = "value") -> str:
    """Serialise ``value`` to canonical JSON: sorted keys, compact separators, no NaN.

    Two values that are equal as JSON documents (whatever the order of their dictionary keys)
    give the same text, which is what makes :func:`trial_key` a content key.

    Parameters
    ----------
    value : object
        A JSON-ready value; NumPy scalars/arrays and tuples are converted to plain JSON.
    where : str, optional
        How to name the value in an error message.

    Returns
    -------
    str
        The canonical JSON text.

    Raises
    ------
    InvalidParameterError
        If ``value`` holds something that is not JSON-ready or a non-finite float.

    Examples
    --------
    >>> canonical_json({"b": 1, "a": [1.5, None]})
    '{"a":[1.5,null],"b":1}'
    """
    return json.dumps(
        to_json_ready(value, strict=True, where=where),
        sort_keys=True,
        separators=(",", ":"),
        ensure_ascii=False,
        allow_nan=False,
    )


def trial_key(experiment: str, parameters: Mapping[str, Any], seed: int, version: str | None = None) -> str:
    """Return the content key of a trial: the hex SHA-256 of its canonical JSON description.

    Only the experiment name, the parameters, the seed and the experiment function's version
    string enter the key (together with :data:`KEY_SCHEME`).

    Parameters
    ----------
    experiment : str
        Experiment name.
    parameters : Mapping[str, object]
        JSON-ready parameters (key order does not matter).
    seed : int
        The trial's seed.
    version : str or None, optional
        Version string of the experiment function.

    Returns
    -------
    str
        64 hexadecimal digits.

    Raises
    ------
    InvalidParameterError
        If the parameters are not JSON-ready or hold a non-finite float.

    Examples
    --------
    >>> trial_key("demo", {"x": 1, "y": 2}, 0) == trial_key("demo", {"y": 2, "x": 1}, 0)
    True
    >>> trial_key("demo", {"x": 1}, 0) == trial_key("demo", {"x": 1}, 1)
    False
    """
    description = {
        "scheme": KEY_SCHEME,
        "experiment": experiment,
        "parameters": parameters,
        "seed": seed,
        "version": version,
    }
    text = canonical_json(description, where="trial description")
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@dataclass(frozen=True, eq=False)
class Trial:
    """One unit of a campaign: ``(experiment, parameters, seed)`` evaluated into a metrics record.

    Parameters
    ----------
    experiment : str
        Name of the experiment; selects the trial function when the campaign is given a
        registry (a mapping of experiment name to ``"module:function"``).
    parameters : Mapping[str, object]
        JSON-ready parameters passed to the trial function. They are normalised on
        construction (tuples become lists, NumPy values become plain numbers), and the trial
        function receives exactly this normalised copy, so the key describes what ran. A string
        entry ``"preset"`` is recorded as the trial's preset name in the store's provenance.
    seed : int
        Non-negative seed passed to the trial function, which must be a pure function of
        ``(parameters, seed)``.
    version : str or None, optional
        Version string of the experiment function. Changing it changes the key, so results
        computed by an older version of an experiment are not reused.

    Attributes
    ----------
    key : str
        The content key (hex SHA-256), see :func:`trial_key`.

    Examples
    --------
    >>> t = Trial("demo", {"x": (1, 2)}, seed=3)
    >>> t.parameters
    {'x': [1, 2]}
    >>> len(t.key)
    64
    """

    experiment: str
    parameters: dict[str, Any]
    seed: int
    version: str | None = None
    key: str = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.experiment, str) or not self.experiment:
            raise InvalidParameterError(
                parameter_message("experiment", "Trial", "a non-empty string", self.experiment)
            )
        if not isinstance(self.parameters, Mapping):
            raise InvalidParameterError(
                parameter_message("parameters", "Trial", "a mapping of str to JSON-ready values", self.parameters)
            )
        seed = self.seed
        if hasattr(seed, "item") and not isinstance(seed, (int, bool)):  # NumPy integer
            seed = seed.item()
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise InvalidParameterError(parameter_message("seed", "Trial", "an integer >= 0", self.seed))
        if self.version is not None and not isinstance(self.version, str):
            raise InvalidParameterError(
                parameter_message("version", "Trial", "a string or None", self.version)
            )
        normalised = json.loads(canonical_json(self.parameters, where="'parameters' of Trial"))
        object.__setattr__(self, "parameters", normalised)
        object.__setattr__(self, "seed", int(seed))
        object.__setattr__(self, "key", trial_key(self.experiment, normalised, int(seed), self.version))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Trial) and other.key == self.key

    def __hash__(self) -> int:
        return hash(self.key)

    @property
    def preset(self) -> str | None:
        """The preset name the parameters carry (``parameters["preset"]``), if it is a string."""
        value = self.parameters.get("preset")
        return value if isinstance(value, str) else None

    def to_dict(self) -> dict[str, Any]:
        """Return the trial as a plain dict (experiment, parameters, seed, version, key)."""
        return {
            "experiment": self.experiment,
            "parameters": json.loads(json.dumps(self.parameters)),
            "seed": self.seed,
            "version": self.version,
            "key": self.key,
        }
