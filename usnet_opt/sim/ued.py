"""Unpredictable external destructions (UEDs) of Sec. II-C.

* one-off UEDs: k UAVs destroyed at once (seeded), optionally only draws that break the
  connectivity of the swarm, as Appendix A restricts the study to;
* regional UEDs: every UAV within a radius of a point;
* general UEDs: a schedule of (step, destruction) events; the ten scenarios of the paper's
  general-UED experiments ship as package data (``general-01`` .. ``general-10``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Sequence

import numpy as np

from usnet_opt._validation import as_positions, check_int, check_positive
from usnet_opt.errors import (
    DataFileError,
    DestructionNotFoundError,
    InvalidParameterError,
    parameter_message,
)
from usnet_opt.graph import is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel
from usnet_opt.params import DEFAULT_HORIZON_STEPS

__all__ = [
    "destroy_random",
    "destroy_breaking",
    "destroy_region",
    "DestructionEvent",
    "Scenario",
    "load_scenarios",
    "scenario_by_name",
    "scenario_names",
    "load_scenario_file",
]


def destroy_random(
    n_alive: int | np.ndarray, k: int, *, seed: int | None = 0, rng: np.random.Generator | None = None
) -> np.ndarray:
    """Indices of ``k`` UAVs drawn uniformly without replacement.

    ``n_alive`` is either the number of UAVs (indices 0..n-1) or an array of candidate indices.
    """
    candidates = np.arange(n_alive) if np.ndim(n_alive) == 0 else np.asarray(n_alive, dtype=int)
    k = check_int(k, "k", "destroy_random", minimum=0)
    if k > candidates.size:
        raise InvalidParameterError(
            parameter_message("k", "destroy_random", f"at most the {candidates.size} candidate UAVs", k)
        )
    generator = rng if rng is not None else np.random.default_rng(seed)
    return np.sort(generator.choice(candidates, size=k, replace=False)).astype(int)


def destroy_breaking(
    positions: np.ndarray,
    k: int,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    seed: int | None = 0,
    max_attempts: int = 1000,
    min_remaining: int = 2,
) -> np.ndarray:
    """A one-off UED of ``k`` UAVs whose remaining swarm is disconnected (Appendix A).

    Draws are repeated (seeded) until the remaining UAVs do not form a CCN.

    Raises
    ------
    DestructionNotFoundError
        When no such draw appears within ``max_attempts`` (e.g. a very dense swarm, or k so
        large that fewer than ``min_remaining`` UAVs would remain).
    """
    positions = as_positions(positions, "destroy_breaking")
    n = positions.shape[0]
    k = check_int(k, "k", "destroy_breaking", minimum=0)
    if n - k < min_remaining:
        raise DestructionNotFoundError(
            f"destroy_breaking cannot destroy {k} of {n} UAVs and leave at least {min_remaining} to reconnect."
        )
    rng = np.random.default_rng(seed)
    keep = np.ones(n, dtype=bool)
    for _ in range(check_int(max_attempts, "max_attempts", "destroy_breaking", minimum=1)):
        destroyed = destroy_random(n, k, rng=rng)
        keep[:] = True
        keep[destroyed] = False
        if not is_connected(positions[keep], link_model):
            return destroyed
    raise DestructionNotFoundError(
        f"destroy_breaking found no destruction of {k} of {n} UAVs that disconnects the swarm "
        f"in {max_attempts} seeded draws (seed={seed})."
    )


def destroy_region(positions: np.ndarray, centre: Sequence[float], radius: float) -> np.ndarray:
    """Indices of every UAV within ``radius`` metres of ``centre`` (a regional UED)."""
    positions = as_positions(positions, "destroy_region")
    centre_array = np.asarray(centre, dtype=float)
    if centre_array.shape != (3,) or not np.all(np.isfinite(centre_array)):
        raise InvalidParameterError(parameter_message("centre", "destroy_region", "3 finite coordinates", centre))
    radius = check_positive(radius, "radius", "destroy_region", allow_zero=True)
    return np.flatnonzero(np.linalg.norm(positions - centre_array, axis=1) <= radius).astype(int)


@dataclass(frozen=True)
class DestructionEvent:
    """One event of a general UED: at ``step`` destroy ``count`` random remaining UAVs, or the
    given ``indices`` (if set), or those in a region (``region_centre``, ``region_radius``)."""

    step: int
    count: int = 0
    indices: tuple[int, ...] | None = None
    region_centre: tuple[float, float, float] | None = None
    region_radius: float | None = None

    def __post_init__(self) -> None:
        check_int(self.step, "step", "DestructionEvent", minimum=0)
        check_int(self.count, "count", "DestructionEvent", minimum=0)

    def choose(self, positions: np.ndarray, alive: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The indices this event destroys given the current swarm (only remaining UAVs)."""
        if self.indices is not None:
            chosen = np.asarray(self.indices, dtype=int)
            return np.sort(chosen[alive[chosen]])
        if self.region_centre is not None:
            inside = destroy_region(positions, self.region_centre, float(self.region_radius or 0.0))
            return np.sort(inside[alive[inside]])
        candidates = np.flatnonzero(alive)
        # Never more than are left: a scenario written for 200 UAVs may run on a smaller swarm.
        return destroy_random(candidates, min(self.count, candidates.size), rng=rng)


@dataclass(frozen=True)
class Scenario:
    """A general UED: a named schedule of destruction events over ``horizon`` steps."""

    name: str
    events: tuple[DestructionEvent, ...]
    horizon: int = DEFAULT_HORIZON_STEPS
    description: str = ""

    def events_at(self, step: int) -> list[DestructionEvent]:
        return [event for event in self.events if event.step == step]

    @property
    def total_destroyed(self) -> int:
        return sum(event.count for event in self.events)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "horizon": self.horizon,
            "events": [{"step": e.step, "destroy": e.count} for e in self.events],
        }


#: What a scenario file holds, as the errors show it.
_SCENARIO_LAYOUT = '{"scenarios": [{"name": ..., "events": [{"step": ..., "destroy": ...}]}]}'


def _whole(value: object, what: str, source: str, minimum: int) -> int:
    """``value`` of a scenario file if it is an integer >= ``minimum`` (JSON's 3 or 3.0), else a DataFileError."""
    whole = isinstance(value, int) and not isinstance(value, bool)
    if isinstance(value, float) and value.is_integer():
        value, whole = int(value), True
    if not whole or value < minimum:  # type: ignore[operator]
        raise DataFileError(
            f"The scenario file {source} must give {what} as an integer >= {minimum}. Got {value!r} instead."
        )
    return int(value)  # type: ignore[arg-type]


def _parse_scenarios(data: object, source: str) -> list[Scenario]:
    if not isinstance(data, dict) or "scenarios" not in data:
        got = f"an object with the keys {sorted(data)}" if isinstance(data, dict) else f"a JSON {type(data).__name__}"
        raise DataFileError(f"The scenario file {source} must hold a JSON object {_SCENARIO_LAYOUT}. Got {got} instead.")
    try:
        horizon = _whole(data.get("horizon_steps", DEFAULT_HORIZON_STEPS), "'horizon_steps'", source, 1)
        scenarios = []
        for entry in data["scenarios"]:  # type: ignore[index]
            events = []
            for number, event in enumerate(entry["events"], start=1):
                where = f"event {number} of scenario {entry['name']!r}"
                indices = event.get("indices")
                if indices is not None:
                    indices = [_whole(i, f"the 'indices' of {where}", source, 0) for i in indices]
                    repeated = sorted({i for i in indices if indices.count(i) > 1})
                    if repeated:
                        raise DataFileError(
                            f"The scenario file {source} must list each UAV of {where} once. Got {repeated} more "
                            f"than once instead."
                        )
                step = _whole(event["step"], f"the 'step' of {where}", source, 0)
                if step > horizon:
                    raise DataFileError(
                        f"The scenario file {source} must time {where} within its horizon of {horizon} steps "
                        f"('horizon_steps'). Got step {step} instead."
                    )
                events.append(
                    DestructionEvent(
                        step=step,
                        count=_whole(event.get("destroy", 0), f"the 'destroy' count of {where}", source, 0),
                        indices=tuple(indices) if indices is not None else None,
                    )
                )
            scenarios.append(
                Scenario(name=str(entry["name"]), events=tuple(sorted(events, key=lambda e: e.step)), horizon=horizon)
            )
    except DataFileError:
        raise
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        why = f"an entry lacks the key {exc}" if isinstance(exc, KeyError) else str(exc)
        raise DataFileError(f"The scenario file {source} must hold a JSON object {_SCENARIO_LAYOUT}: {why}.") from exc
    return scenarios


def load_scenarios() -> list[Scenario]:
    """The ten general-UED scenarios shipped with the package (from the published configuration)."""
    text = resources.files("usnet_opt.data").joinpath("general_ued_scenarios.json").read_text()
    return _parse_scenarios(json.loads(text), "general_ued_scenarios.json")


def scenario_names() -> list[str]:
    return [scenario.name for scenario in load_scenarios()]


def scenario_by_name(name: str) -> Scenario:
    """One shipped scenario by name (``general-01`` .. ``general-10``)."""
    for scenario in load_scenarios():
        if scenario.name == name:
            return scenario
    raise InvalidParameterError(
        parameter_message("scenario", "scenario_by_name", f"one of {scenario_names()}", name)
    )


def load_scenario_file(path: str | Path) -> list[Scenario]:
    """Scenarios from a JSON file with the shipped file's layout, ``{"scenarios": [...]}``.

    Raises
    ------
    DataFileError
        When the file is missing, unreadable, empty, not JSON or not of that layout.
    """
    path = Path(path)
    shown = f"The scenario file {str(path)!r}"
    if not path.is_file():
        raise DataFileError(f"{shown} does not exist or is not a file.")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise DataFileError(f"{shown} could not be read: {exc}") from exc
    if not text.strip():
        raise DataFileError(f"{shown} must hold a JSON object {_SCENARIO_LAYOUT}. Got an empty file instead.")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise DataFileError(
            f"{shown} must hold a JSON object {_SCENARIO_LAYOUT}. Got text that is not JSON instead "
            f"(line {exc.lineno}, column {exc.colno}: {exc.msg})."
        ) from exc
    return _parse_scenarios(data, repr(str(path)))
