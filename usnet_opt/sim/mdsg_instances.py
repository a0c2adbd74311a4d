"""The MDSG repository's instance set: its 200-UAV swarm, its destruction draws and its 2-D setting.

Source: lytxzt/Multi-hop-Differential-Topology-based-Algorithms-for-Resilient-Network-of-UAV-Swarm
at commit 4e66ff9 (arXiv 2411.11342); the provenance ships beside the data as
``usnet_opt/data/mdsg_provenance.json``.

What their damage experiment (``Experiment_Statistic.py``) does, and this module reproduces:

* the swarm is ``Configurations/swarm_positions_200.xlsx`` (shipped here as
  ``mdsg_swarm_positions_200.csv``, integer metres); ``config_dimension = 2``, so only x and y
  are used: the logged runs are planar;
* for each destroyed count D in 10, 20, ..., 190 it walks a fixed list of seeds, seeds
  Python's ``random`` with each and draws
  ``random.sample(range(0, 200), D)`` (``Environment.stochastic_destroy(mode=2)``; nothing else
  consumes the generator in between); a draw that leaves the 2-D swarm connected is skipped, and
  the walk stops after 50 breaking draws (so D = 10 and D = 20 have only 17 and 43 cases);
* range 120 m (a link at exactly 120 m counts), speed 1 m per step, at most 500 steps; the log
  stores the step at which the swarm was connected, equal to the toolkit's ``steps_to_connect``
  (CEN, the same rule in both codes, matches it exactly), and 499 for a run that never
  reconnected (counted into the mean).

Which seed list. ``Experiment_Statistic.py`` at 4e66ff9 walks a local list of 100 seeds
(:data:`MDSG_SCRIPT_SEEDS`, with repeats), but the logs were not made with it: their case
indices run up to 243 (``Logs/damage/d10/CEN_d10.txt``: cases 26, 30, 69, ..., 243). The 250
seeds of ``Configurations.py`` (``config_random_seed``, :data:`MDSG_SEEDS`) reproduce the logs
exactly: the same 17 case indices at D = 10, 43 cases at D = 20 and 50 from D = 30 on. So the
generator walks :data:`MDSG_SEEDS` by default (``seeds="logs"``); ``seeds="script"`` walks the
script's list (11 and 20 cases at D = 10 and 20).

Toolkit positions are (n, 3). The planar setting is the x and y of the swarm with z fixed at
:data:`MDSG_PLANE_Z` = 50 m (half the area's height, the z of the box-centre rally point of SIDR,
DEMD and MDSG-GC in 3-D, so that those keep z as well); with one z for every UAV, the 3-D
distance is the 2-D one. :func:`planar` wraps any toolkit method so that it moves in that plane
only (a planner's targets keep each UAV's z, a controller's velocities lose their z part).

Examples
--------
>>> swarm = mdsg_swarm()
>>> swarm.shape, float(swarm[:, 2].min()), float(swarm[:, 2].max())
((200, 3), 50.0, 50.0)
>>> [len(mdsg_cases(d)) for d in (10, 20)]  # the logs' case counts
[17, 43]
>>> [case.case for case in mdsg_cases(10)][:4]  # the logs' first case indices at D = 10
[26, 30, 69, 72]
"""

from __future__ import annotations

import csv
import io
import json
import random
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from usnet_opt._validation import check_int
from usnet_opt.errors import DataFileError, InvalidParameterError, parameter_message
from usnet_opt.graph import is_connected
from usnet_opt.links import DistanceThreshold, LinkModel
from usnet_opt.methods.base import Controller, MethodStyle, Observation, Planner, Proposal, RestorationMethod
from usnet_opt.sim.shipped_data import checked_package_text, indices_sha256, package_data_text, positions_from_csv_text

__all__ = [
    "MDSG_REPOSITORY",
    "MDSG_COMMIT",
    "MDSG_SEEDS",
    "MDSG_SCRIPT_SEEDS",
    "MDSG_PLANE_Z",
    "MDSG_LOG_METHODS",
    "MDSGSetting",
    "MDSG_SETTING",
    "MDSGCase",
    "MDSGLogRow",
    "mdsg_provenance",
    "mdsg_swarm",
    "mdsg_link_model",
    "mdsg_destroyed",
    "mdsg_cases",
    "mdsg_damage_logs",
    "indices_sha256",
    "planar",
    "PlanarPlanner",
    "PlanarController",
]

MDSG_REPOSITORY = "lytxzt/Multi-hop-Differential-Topology-based-Algorithms-for-Resilient-Network-of-UAV-Swarm"
MDSG_COMMIT = "4e66ff9"

#: The local seed list of ``Experiment_Statistic.py`` at 4e66ff9 (100 entries, repeats included);
#: it does not reproduce the logs (see the module docstring).
MDSG_SCRIPT_SEEDS: tuple[int, ...] = (
    61, 29, 83, 3, 59, 22, 8, 96, 80, 20, 39, 19, 89, 75, 79, 55, 61, 74, 8, 89, 83, 3, 38, 88, 56, 68, 67, 46,
    48, 63, 54, 43, 52, 72, 75, 21, 64, 44, 50, 77, 39, 14, 18, 66, 82, 51, 65, 90, 57, 35, 92, 74, 9, 64, 52,
    91, 56, 87, 77, 82, 34, 38, 38, 97, 3, 85, 67, 15, 86, 21, 67, 68, 98, 99, 32, 100, 48, 19, 85, 67, 81, 25,
    64, 23, 37, 87, 31, 8, 96, 47, 63, 57, 1, 66, 18, 89, 54, 60, 58, 25,
)

#: ``config_random_seed`` of ``Configurations.py`` (250 entries): the seeds the logs were made with.
MDSG_SEEDS: tuple[int, ...] = (
    927, 1501, 1391, 5916, 2771, 5049, 4122, 9928, 3477, 9942, 586, 9523, 2595, 7057, 6448, 8341, 6096, 8916,
    7289, 8226, 4395, 589, 450, 5965, 7617, 5218, 6227, 6941, 8614, 2695, 9184, 2908, 3869, 3779, 391, 2896,
    5328, 2845, 2240, 8359, 8360, 5894, 8418, 9174, 2980, 7302, 6794, 8608, 5968, 9724, 5797, 5930, 7304, 2641,
    6552, 7560, 8690, 4095, 8029, 4573, 8161, 8206, 8445, 5799, 7450, 7554, 5748, 9302, 9136, 7481, 7973, 3635,
    5320, 2721, 4394, 7861, 5072, 4970, 8262, 9211, 8483, 8313, 9633, 6663, 5110, 3405, 8011, 8387, 6007, 1235,
    5595, 138, 3136, 1740, 963, 9412, 802, 4475, 9695, 3713, 1742, 8559, 2237, 4356, 4012, 3449, 990, 6930, 523,
    931, 5937, 5902, 2817, 4088, 385, 1359, 1888, 1106, 416, 670, 347, 6113, 4190, 2094, 2575, 3011, 8571, 32,
    6318, 9658, 708, 4061, 2481, 595, 69, 5640, 1854, 4687, 5525, 8008, 505, 5053, 7351, 9036, 9915, 750, 4325,
    6584, 2515, 7747, 3696, 1532, 5183, 1672, 397, 7338, 2090, 8492, 9584, 6439, 7978, 8435, 5374, 2357, 5588,
    4246, 4290, 9930, 6878, 296, 9142, 2304, 4145, 550, 2158, 2797, 1571, 7429, 3796, 8328, 515, 4043, 3809,
    7286, 1206, 4109, 1318, 9687, 3739, 5896, 4205, 6931, 4567, 8622, 80, 2476, 582, 6304, 6697, 2626, 1822,
    8390, 1439, 3947, 1670, 1635, 325, 2978, 3794, 1724, 3562, 401, 8532, 7609, 7437, 5075, 8775, 6226, 3481,
    3443, 7107, 6974, 8381, 350, 9521, 9689, 840, 6849, 8603, 9525, 2970, 1537, 7862, 6000, 320, 8507, 1943,
    6005, 4745, 6099, 5051, 313, 6755, 1658, 1721, 5013, 3251, 258, 7397, 983,
)

#: z of every UAV in the planar setting [m] (half the area's height).
MDSG_PLANE_Z = 50.0

#: The logs' method names and the toolkit's registered method of each.
MDSG_LOG_METHODS: dict[str, str] = {
    "CEN": "cen",
    "CR-MGC": "crmgc",
    "DEMD": "demd",
    "GCN_2017": "gcn2017",
    "HERO": "hero",
    "MDSG-APF": "mdsg-apf",
    "MDSG-GC": "mdsg-gc",
    "SIDR": "sidr",
}


@dataclass(frozen=True)
class MDSGSetting:
    """The setting of the logged runs (``Configurations.py``, ``Experiment_Statistic.py``).

    Attributes
    ----------
    dimension : int
        2: the runs use x and y of the positions.
    n_uavs : int
    communication_range_m : float
        A link holds at a distance <= this.
    area_m : tuple of 3 floats
        Width, length, height of the area (the networks' output box).
    speed_m_per_step : float
    max_steps : int
        Steps simulated per case.
    logged_cap : int
        What the log writes for a run that never reconnected (``max_steps - 1``).
    destroyed_counts : tuple of int
    max_cases : int
        Breaking draws kept per destroyed count.
    """

    dimension: int = 2
    n_uavs: int = 200
    communication_range_m: float = 120.0
    area_m: tuple[float, float, float] = (1000.0, 1000.0, 100.0)
    speed_m_per_step: float = 1.0
    max_steps: int = 500
    logged_cap: int = 499
    destroyed_counts: tuple[int, ...] = tuple(range(10, 200, 10))
    max_cases: int = 50

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready copy."""
        return {
            "dimension": self.dimension, "n_uavs": self.n_uavs, "communication_range_m": self.communication_range_m,
            "area_m": list(self.area_m), "speed_m_per_step": self.speed_m_per_step, "max_steps": self.max_steps,
            "logged_cap": self.logged_cap, "destroyed_counts": list(self.destroyed_counts),
            "max_cases": self.max_cases,
        }


MDSG_SETTING = MDSGSetting()


@lru_cache(maxsize=1)
def mdsg_provenance() -> dict[str, Any]:
    """The shipped provenance of the MDSG data (repository, commit, sources, sha256 per file)."""
    return json.loads(package_data_text("mdsg_provenance.json"))


def _checked_text(name: str) -> str:
    return checked_package_text(name, mdsg_provenance()["files"][name]["sha256"])


@lru_cache(maxsize=1)
def _swarm_xyz() -> np.ndarray:
    return positions_from_csv_text(_checked_text("mdsg_swarm_positions_200.csv"), "mdsg_swarm_positions_200.csv")


def mdsg_swarm(*, dimension: int = 2, z: float = MDSG_PLANE_Z) -> np.ndarray:
    """The MDSG repository's 200-UAV swarm as (200, 3) positions in metres.

    Parameters
    ----------
    dimension : {2, 3}
        2 (the logged runs): x and y of the positions with every z set to ``z``; 3: x, y, z.
    z : float
        The plane's height in the 2-D setting.

    Returns
    -------
    ndarray (200, 3)
        A fresh copy.

    Raises
    ------
    InvalidParameterError
        For a dimension other than 2 or 3 or a non-finite z.
    """
    if isinstance(dimension, bool) or dimension not in (2, 3):
        raise InvalidParameterError(parameter_message("dimension", "mdsg_swarm", "2 or 3", dimension))
    if not np.isfinite(z):
        raise InvalidParameterError(parameter_message("z", "mdsg_swarm", "a finite height", z))
    positions = np.array(_swarm_xyz(), dtype=float)
    if dimension == 2:
        positions[:, 2] = float(z)
    return positions


def mdsg_link_model() -> LinkModel:
    """The logged runs' link model: a link holds at a distance <= 120 m."""
    return DistanceThreshold(MDSG_SETTING.communication_range_m)


def mdsg_destroyed(seed: int, count: int, *, n_uavs: int = MDSG_SETTING.n_uavs) -> list[int]:
    """The UAVs one draw of their damage experiment destroys, in the order drawn.

    ``random.seed(seed); random.sample(range(0, n_uavs), count)`` exactly as
    ``Environment.stochastic_destroy(mode=2)`` does on a full swarm.

    Raises
    ------
    InvalidParameterError
        For a negative seed, or a count not in [1, n_uavs - 1] (their code refuses to destroy
        every UAV).

    Examples
    --------
    >>> import random
    >>> random.seed(61); expected = random.sample(range(0, 200), 3)
    >>> mdsg_destroyed(61, 3) == expected
    True
    """
    seed = check_int(seed, "seed", "mdsg_destroyed", minimum=0)
    n_uavs = check_int(n_uavs, "n_uavs", "mdsg_destroyed", minimum=2)
    count = check_int(count, "count", "mdsg_destroyed", minimum=1)
    if count >= n_uavs:
        raise InvalidParameterError(parameter_message("count", "mdsg_destroyed", f"at most {n_uavs - 1}", count))
    return random.Random(seed).sample(range(0, n_uavs), count)


@dataclass(frozen=True)
class MDSGCase:
    """One case of the damage experiment: a draw that breaks the 2-D swarm.

    Attributes
    ----------
    destroyed_count : int
    case : int
        Index into the seed list walked (what their log calls the case).
    seed : int
        The seed at that index.
    destroyed : tuple of int
        The destroyed UAVs, sorted.
    destroyed_sha256 : str
        :func:`indices_sha256` of ``destroyed``.
    """

    destroyed_count: int
    case: int
    seed: int
    destroyed: tuple[int, ...]
    destroyed_sha256: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready copy."""
        return {"destroyed_count": self.destroyed_count, "case": self.case, "seed": self.seed,
                "destroyed": list(self.destroyed), "destroyed_sha256": self.destroyed_sha256}


_SEED_LISTS = {"logs": MDSG_SEEDS, "script": MDSG_SCRIPT_SEEDS}


@lru_cache(maxsize=64)
def _cases(count: int, max_cases: int, seeds: str) -> tuple[MDSGCase, ...]:
    swarm = mdsg_swarm(dimension=2)
    link_model = mdsg_link_model()
    alive = np.ones(len(swarm), dtype=bool)
    cases = []
    for case, seed in enumerate(_SEED_LISTS[seeds]):
        if len(cases) >= max_cases:
            break
        destroyed = sorted(mdsg_destroyed(seed, count, n_uavs=len(swarm)))
        alive[:] = True
        alive[destroyed] = False
        if is_connected(swarm[alive], link_model):
            continue  # their script skips a draw that leaves the swarm connected
        cases.append(MDSGCase(count, case, seed, tuple(destroyed), indices_sha256(destroyed)))
    return tuple(cases)


def mdsg_cases(count: int, *, max_cases: int = MDSG_SETTING.max_cases, seeds: str = "logs") -> list[MDSGCase]:
    """The cases of the damage experiment at ``count`` destroyed UAVs (the UED generator).

    Walks the seed list in order, keeps each draw that disconnects the 2-D swarm and stops
    after ``max_cases`` of them, as ``Experiment_Statistic.py`` does.

    Parameters
    ----------
    count : int
        Destroyed UAVs, in [1, 199].
    max_cases : int
    seeds : {"logs", "script"}
        :data:`MDSG_SEEDS` (what reproduces the logs) or :data:`MDSG_SCRIPT_SEEDS`.

    Returns
    -------
    list of MDSGCase

    Raises
    ------
    InvalidParameterError
        For a count outside [1, 199], a max_cases below 1 or an unknown seed list.
    """
    if seeds not in _SEED_LISTS:
        raise InvalidParameterError(parameter_message("seeds", "mdsg_cases", f"one of {sorted(_SEED_LISTS)}", seeds))
    count = check_int(count, "count", "mdsg_cases", minimum=1)
    if count >= MDSG_SETTING.n_uavs:
        raise InvalidParameterError(parameter_message("count", "mdsg_cases", f"at most {MDSG_SETTING.n_uavs - 1}", count))
    max_cases = check_int(max_cases, "max_cases", "mdsg_cases", minimum=1)
    return list(_cases(count, max_cases, seeds))


@dataclass(frozen=True)
class MDSGLogRow:
    """One destroyed count x method of their damage logs.

    Attributes
    ----------
    destroyed : int
    method : str
        Their name (``CR-MGC``, ``GCN_2017``, ...).
    toolkit_method : str
        The registered method it corresponds to (:data:`MDSG_LOG_METHODS`).
    cases : int
    mean_steps : float
        Their logged ``avg_connect_step``, capped runs counted as 499.
    capped : int
        Runs logged as 499 (never reconnected).
    steps : tuple of int
        The logged steps, case by case.

    Notes
    -----
    In 9 of the 152 rows the logged ``avg_connect_step`` is not the mean of the steps listed in
    the same log file (e.g. ``Logs/damage/d30/SIDR_d30.txt``: 76.68 printed, 130.68 the mean of
    its 50 steps), so :attr:`steps_mean` is kept beside it and is what comparisons use.
    """

    destroyed: int
    method: str
    toolkit_method: str
    cases: int
    mean_steps: float
    capped: int
    steps: tuple[int, ...]

    @property
    def steps_mean(self) -> float:
        """The mean of :attr:`steps` (capped runs at 499)."""
        return float(np.mean(self.steps))

    @property
    def mean_consistent(self) -> bool:
        """Whether the logged mean equals the mean of the logged steps (to 1e-6)."""
        return abs(self.steps_mean - self.mean_steps) <= 1e-6


@lru_cache(maxsize=1)
def _log_rows() -> tuple[MDSGLogRow, ...]:
    name = "mdsg_damage_logs.csv"
    rows = []
    for line, row in enumerate(csv.DictReader(io.StringIO(_checked_text(name))), start=2):
        try:
            steps = tuple(int(value) for value in row["connect_steps"].split())
            item = MDSGLogRow(int(row["destroyed"]), row["method"], MDSG_LOG_METHODS[row["method"]],
                              int(row["cases"]), float(row["avg_connect_step"]), int(row["capped_at_499"]), steps)
        except (KeyError, ValueError, TypeError) as exc:
            raise DataFileError(f"usnet_opt/data/{name}, line {line}: cannot be read ({exc!r}).") from exc
        if len(steps) != item.cases or sum(step == MDSG_SETTING.logged_cap for step in steps) != item.capped:
            raise DataFileError(f"usnet_opt/data/{name}, line {line}: the steps do not match the case count or the capped count.")
        rows.append(item)
    return tuple(rows)


def mdsg_damage_logs() -> list[MDSGLogRow]:
    """Their logged steps per destroyed count and method (the shipped ``mdsg_damage_logs.csv``).

    Raises
    ------
    DataFileError
        When the file is missing, fails its sha256 check, or a row's steps disagree with its
        case count or capped count.
    """
    return list(_log_rows())


# --- the planar setting for toolkit methods -------------------------------------------------


class PlanarPlanner(Planner):
    """A planner whose targets keep each UAV's z (the planar setting).

    Projecting onto the plane shortens every distance between two targets, so a connected plan
    stays connected and J_s does not grow.
    """

    def __init__(self, inner: Planner) -> None:
        self.inner = inner
        self.name = inner.name  # type: ignore[misc]

    def style(self) -> MethodStyle:  # type: ignore[override]
        return self.inner.style()

    def describe(self) -> dict[str, Any]:
        return {**self.inner.describe(), "planar": True}

    def _targets(self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> Proposal:
        plan = self.inner.plan(positions, link_model=link_model, seed=seed)
        targets = np.array(plan.targets, dtype=float)
        targets[:, 2] = positions[:, 2]
        return Proposal(targets, {**plan.info, "planar": True})


class PlanarController(Controller):
    """A controller whose velocities lose their z component (the planar setting)."""

    def __init__(self, inner: Controller) -> None:
        self.inner = inner
        self.name = inner.name  # type: ignore[misc]

    def describe(self) -> dict[str, Any]:
        return {**self.inner.describe(), "planar": True}

    def reset(self, initial_positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> None:
        self.inner.reset(initial_positions, link_model=link_model, seed=seed)

    def velocities(self, observation: Observation) -> np.ndarray:
        velocity = np.array(self.inner.velocities(observation), dtype=float)
        velocity[:, 2] = 0.0
        return velocity

    def run_info(self) -> dict[str, Any]:
        """The inner controller's run facts, when it keeps any."""
        info = getattr(self.inner, "run_info", None)
        return dict(info()) if callable(info) else {}


def planar(method: RestorationMethod) -> RestorationMethod:
    """``method`` restricted to the plane of the 2-D setting (:class:`PlanarPlanner` or
    :class:`PlanarController`).

    Raises
    ------
    InvalidParameterError
        When ``method`` is neither a planner nor a controller.
    """
    if isinstance(method, Planner):
        return PlanarPlanner(method)
    if isinstance(method, Controller):
        return PlanarController(method)
    raise InvalidParameterError(parameter_message("method", "planar", "a Planner or a Controller", type(method).__name__))
