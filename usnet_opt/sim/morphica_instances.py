"""MORPHICA's one-off damage benchmark: the field's N = 1,000 instance set, and its smaller swarms.

Sources (provenance with the sha256 of every shipped file: ``usnet_opt/data/morphica_provenance.json``):

* the benchmark's rules: lytxzt/morphica-swarm-repair at commit b151586, ``Configurations.py``
  and ``Experiment_Statistic.py``;
* the swarms: lytxzt/Damage-Attentive-Graph-Learning (ML-DAGL, the same group) at commit e11a3e1,
  ``Configurations/swarm_positions_{20,50,100,200,500,1000}.xlsx``, shipped as
  ``dagl_swarm_positions_N.csv``. MORPHICA's own 1,000-UAV file is binary in its repository; that
  the two are the same swarm is checked against MORPHICA's logs (below), not assumed;
* the published results: MORPHICA's ``Paper/tables/main_n1000.csv``, shipped as
  ``morphica_n1000_table.csv`` (:func:`morphica_published_table`).

What the benchmark does, and this module reproduces:

* 3-D positions in an area of W x W x 100 m, W by N (20: 320 m, 50: 500, 100: 750, 200: 1,000,
  500: 1,600, 1,000: 2,250; :data:`AREA_WIDTHS_M`); range 120 m (a link at exactly 120 m counts);
  1 m per step; a run lasts ``int(0.8 W)`` steps (1,800 at N = 1,000) and one that has not
  reconnected by then is logged at its last step, 1,799 (:attr:`BenchmarkSetting.censor_step`);
* for seed index c = 0, 1, 2, ... the destroyed set is ``random.seed(seed[c] + 1718)``, then
  ``random.sample(range(N), D)`` with ``seed = range(7, 10007)``, i.e.
  ``random.Random(c + 1725).sample(range(N), D)`` (:func:`benchmark_destroyed`; nothing consumes
  the generator in between); a draw that leaves the remaining UAVs connected is skipped, and the
  first 50 disconnecting seed indices are the cases of each destroyed count
  (:func:`benchmark_cases`), D = 50, 100, ..., 950 at N = 1,000 (950 cases).

The swarm is theirs: at D = 500 every one of the seed indices 0-49 disconnects the shipped swarm,
so the cases are exactly the seed indices 0-49 that MORPHICA's ablation log
(``Logs/manuscript_revision/ablation/no-P_d500_50cases.txt``) lists; at D = 50, 81 of the first
131 draws leave the swarm connected and are skipped (the first cases are seed indices 4, 7, 12,
17, ...), so a different swarm would give a different case list there.

The smaller swarms follow the same rules; their destroyed counts are the nineteen multiples of
N / 20 rounded half up (3, 5, 8, 10, ... at N = 50), as at N = 1,000, less any that would leave
fewer than two UAVs (so 1, ..., 18 at N = 20). The published table's aggregates are the means of
its per-count rows (50 cases each): MORPHICA 226.9 steps, CEN 950.4, HERO 1,725.7.

Examples
--------
>>> setting = benchmark_setting(1000)
>>> setting.area_m, setting.max_steps, setting.censor_step
((2250.0, 2250.0, 100.0), 1800, 1799)
>>> [case.seed_index for case in benchmark_cases(500)][:5]
[0, 1, 2, 3, 4]
>>> [case.seed_index for case in benchmark_cases(50)][:4]
[4, 7, 12, 17]
"""

from __future__ import annotations

import csv
import io
import json
import math
import random
import re
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from usnet_opt._validation import check_int
from usnet_opt.errors import DataFileError, InvalidParameterError, parameter_message
from usnet_opt.graph import is_connected
from usnet_opt.links import DistanceThreshold, LinkModel
from usnet_opt.sim.instance_sets import InstanceCase, InstanceSet
from usnet_opt.sim.shipped_data import checked_package_text, indices_sha256, package_data_text, positions_from_csv_text

__all__ = [
    "MORPHICA_REPOSITORY",
    "MORPHICA_COMMIT",
    "SWARM_REPOSITORY",
    "SWARM_COMMIT",
    "SEED_INDEX_OFFSET",
    "MAX_SEED_INDICES",
    "SWARM_SIZES",
    "AREA_WIDTHS_M",
    "BenchmarkSetting",
    "PublishedRow",
    "morphica_provenance",
    "benchmark_setting",
    "benchmark_swarm",
    "benchmark_link_model",
    "benchmark_destroyed",
    "benchmark_cases",
    "benchmark_case",
    "morphica_published_table",
    "PUBLISHED_METHODS",
    "benchmark_step",
    "benchmark_healed",
]

MORPHICA_REPOSITORY = "lytxzt/morphica-swarm-repair"
MORPHICA_COMMIT = "b151586"
SWARM_REPOSITORY = "lytxzt/Damage-Attentive-Graph-Learning"
SWARM_COMMIT = "e11a3e1"

#: ``seed[c] + 1718`` with ``seed = range(7, 10007)``: the generator of seed index c is seeded with c + 1725.
SEED_INDEX_OFFSET = 1725
#: The seed list's length: their walk stops there even with fewer than 50 cases.
MAX_SEED_INDICES = 10_000

#: The swarm sizes shipped (the ML-DAGL repository's configurations).
SWARM_SIZES: tuple[int, ...] = (20, 50, 100, 200, 500, 1000)
#: Width (= length) of the area by N (``config_range_list`` of MORPHICA's ``Configurations.py``).
AREA_WIDTHS_M: dict[int, float] = {20: 320.0, 50: 500.0, 100: 750.0, 200: 1000.0, 500: 1600.0, 1000: 2250.0,
                                   2000: 3200.0}
_HEIGHT_M = 100.0
_RANGE_M = 120.0


@dataclass(frozen=True)
class BenchmarkSetting:
    """The benchmark's setting at one swarm size.

    Attributes
    ----------
    n_uavs : int
    area_m : tuple of 3 floats
        Width, length, height of the area [m]: the box the learned methods place outputs in, and
        whose centre (``area_m / 2``) is the rally point of the methods that use one.
    communication_range_m : float
        A link holds at a distance <= this.
    speed_m_per_step : float
    max_steps : int
        Steps simulated per case, ``int(0.8 W)``.
    destroyed_counts : tuple of int
    max_cases : int
        Disconnecting draws kept per destroyed count.
    """

    n_uavs: int
    area_m: tuple[float, float, float]
    communication_range_m: float = _RANGE_M
    speed_m_per_step: float = 1.0
    max_steps: int = 1800
    destroyed_counts: tuple[int, ...] = ()
    max_cases: int = 50

    @property
    def censor_step(self) -> int:
        """The step a run that never reconnected is logged at (``max_steps - 1``; 1,799 at N = 1,000)."""
        return self.max_steps - 1

    @property
    def centre_m(self) -> tuple[float, float, float]:
        """The area's centre."""
        return tuple(0.5 * side for side in self.area_m)  # type: ignore[return-value]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready copy."""
        return {"n_uavs": self.n_uavs, "area_m": list(self.area_m), "communication_range_m": self.communication_range_m,
                "speed_m_per_step": self.speed_m_per_step, "max_steps": self.max_steps,
                "censor_step": self.censor_step, "destroyed_counts": list(self.destroyed_counts),
                "max_cases": self.max_cases}


def _check_size(n_uavs: Any, owner: str) -> int:
    n_uavs = check_int(n_uavs, "n_uavs", owner, minimum=1)
    if n_uavs not in SWARM_SIZES:
        raise InvalidParameterError(parameter_message("n_uavs", owner, f"one of the shipped swarm sizes {list(SWARM_SIZES)}",
                                                      n_uavs))
    return n_uavs


def _destroyed_counts(n_uavs: int) -> tuple[int, ...]:
    # Nineteen multiples of N / 20 (50, 100, ..., 950 at N = 1,000), rounded half up where N / 20
    # is not whole; a count must leave at least two UAVs to reconnect.
    counts = {math.floor(k * n_uavs / 20 + 0.5) for k in range(1, 20)}
    return tuple(sorted(count for count in counts if 1 <= count <= n_uavs - 2))


def benchmark_setting(n_uavs: int = 1000) -> BenchmarkSetting:
    """The benchmark's setting for the shipped swarm of ``n_uavs`` UAVs.

    Raises
    ------
    InvalidParameterError
        For a size that is not one of :data:`SWARM_SIZES`.
    """
    n_uavs = _check_size(n_uavs, "benchmark_setting")
    width = AREA_WIDTHS_M[n_uavs]
    return BenchmarkSetting(n_uavs=n_uavs, area_m=(width, width, _HEIGHT_M), max_steps=int(0.8 * width),
                            destroyed_counts=_destroyed_counts(n_uavs))


@lru_cache(maxsize=1)
def morphica_provenance() -> dict[str, Any]:
    """The shipped provenance (repositories, commits, sources and sha256 of every file)."""
    return json.loads(package_data_text("morphica_provenance.json"))


def _checked_text(name: str) -> str:
    try:
        expected = morphica_provenance()["files"][name]["sha256"]
    except KeyError as exc:
        raise DataFileError(f"usnet_opt/data/morphica_provenance.json lists no sha256 for {name}.") from exc
    return checked_package_text(name, expected)


@lru_cache(maxsize=len(SWARM_SIZES))
def _swarm(n_uavs: int) -> np.ndarray:
    name = f"dagl_swarm_positions_{n_uavs}.csv"
    positions = positions_from_csv_text(_checked_text(name), name)
    if positions.shape[0] != n_uavs:
        raise DataFileError(f"The package data file usnet_opt/data/{name} must hold {n_uavs} UAVs; it holds {positions.shape[0]}.")
    return positions


def benchmark_swarm(n_uavs: int = 1000) -> np.ndarray:
    """The benchmark's swarm of ``n_uavs`` UAVs as (n, 3) positions in metres (a fresh copy).

    Raises
    ------
    InvalidParameterError
        For a size that is not shipped.
    DataFileError
        When the shipped file is missing or fails its sha256 check.
    """
    return np.array(_swarm(_check_size(n_uavs, "benchmark_swarm")), dtype=float)


def benchmark_link_model() -> LinkModel:
    """The benchmark's link model: a link holds at a distance <= 120 m."""
    return DistanceThreshold(_RANGE_M)


def benchmark_destroyed(seed_index: int, count: int, *, n_uavs: int = 1000) -> list[int]:
    """The UAVs that seed index ``seed_index`` destroys, in the order drawn.

    ``random.Random(seed_index + 1725).sample(range(n_uavs), count)``: MORPHICA's
    ``random.seed(seed[c] + 1718)`` with ``seed = range(7, 10007)`` before
    ``Environment.stochastic_destroy(mode=2)`` on a full swarm.

    Raises
    ------
    InvalidParameterError
        For a negative seed index, or a count outside [1, n_uavs - 1].

    Examples
    --------
    >>> import random
    >>> benchmark_destroyed(0, 3) == random.Random(1725).sample(range(1000), 3)
    True
    """
    seed_index = check_int(seed_index, "seed_index", "benchmark_destroyed", minimum=0)
    n_uavs = check_int(n_uavs, "n_uavs", "benchmark_destroyed", minimum=2)
    count = check_int(count, "count", "benchmark_destroyed", minimum=1)
    if count >= n_uavs:
        raise InvalidParameterError(parameter_message("count", "benchmark_destroyed", f"at most {n_uavs - 1}", count))
    return random.Random(seed_index + SEED_INDEX_OFFSET).sample(range(n_uavs), count)


@lru_cache(maxsize=256)
def _cases(n_uavs: int, count: int, max_cases: int) -> tuple[InstanceCase, ...]:
    swarm = _swarm(n_uavs)
    link_model = benchmark_link_model()
    alive = np.ones(n_uavs, dtype=bool)
    cases: list[InstanceCase] = []
    for seed_index in range(MAX_SEED_INDICES):
        if len(cases) >= max_cases:
            break
        destroyed = sorted(benchmark_destroyed(seed_index, count, n_uavs=n_uavs))
        alive[:] = True
        alive[destroyed] = False
        if is_connected(swarm[alive], link_model):
            continue  # their walk skips a draw that leaves the swarm connected
        cases.append(InstanceCase(f"morphica-n{n_uavs}", count, len(cases), seed_index, tuple(destroyed),
                                  indices_sha256(destroyed)))
    return tuple(cases)


def benchmark_cases(count: int, *, n_uavs: int = 1000, max_cases: int = 50) -> list[InstanceCase]:
    """The cases of ``count`` destroyed UAVs (the benchmark's UED generator).

    Walks the seed indices 0, 1, ... (at most :data:`MAX_SEED_INDICES`), keeps each draw that
    disconnects the swarm and stops after ``max_cases`` of them, as ``Experiment_Statistic.py`` does.

    Parameters
    ----------
    count : int
        Destroyed UAVs, in [1, n_uavs - 2].
    n_uavs : int
        One of :data:`SWARM_SIZES`.
    max_cases : int

    Returns
    -------
    list of InstanceCase
        Each with its number among the cases (0-49), its seed index and the sha256 of its set.

    Raises
    ------
    InvalidParameterError
        For a size that is not shipped, a count outside [1, n_uavs - 2] or a max_cases below 1.
    """
    n_uavs = _check_size(n_uavs, "benchmark_cases")
    count = check_int(count, "count", "benchmark_cases", minimum=1)
    if count > n_uavs - 2:
        raise InvalidParameterError(parameter_message("count", "benchmark_cases",
                                                      f"at most {n_uavs - 2} (two UAVs must remain to reconnect)", count))
    max_cases = check_int(max_cases, "max_cases", "benchmark_cases", minimum=1)
    return list(_cases(n_uavs, count, max_cases))


def benchmark_case(count: int, case: int, *, n_uavs: int = 1000) -> InstanceCase:
    """Case number ``case`` (0-based, among the 50) of ``count`` destroyed UAVs.

    Raises
    ------
    InvalidParameterError
        When there is no such case.
    """
    cases = benchmark_cases(count, n_uavs=n_uavs)
    case = check_int(case, "case", "benchmark_case", minimum=0)
    if case >= len(cases):
        raise InvalidParameterError(parameter_message("case", "benchmark_case", f"a case number in [0, {len(cases) - 1}]", case))
    return cases[case]


#: The published table's method names, in its order.
PUBLISHED_METHODS: tuple[str, ...] = ("MORPHICA", "ML-DAGL", "DEMD", "CEN", "CR-MGC", "GDR-TS", "Hybrid-MADDPG", "HERO",
                                      "SIDR")


@dataclass(frozen=True)
class PublishedRow:
    """One destroyed count x method of MORPHICA's published N = 1,000 table (steps; censored at 1,799).

    Attributes
    ----------
    destroyed : int
    method : str
        Their name (:data:`PUBLISHED_METHODS`).
    rmst_steps, rmst_ci_low, rmst_ci_high : float
        Restricted mean recovery time up to the horizon and its 95% interval.
    median_steps, q1_steps, q3_steps : float
    failures : int
        Runs not reconnected by the horizon.
    cases : int
    """

    destroyed: int
    method: str
    rmst_steps: float
    rmst_ci_low: float
    rmst_ci_high: float
    median_steps: float
    q1_steps: float
    q3_steps: float
    failures: int
    cases: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready copy."""
        return dict(self.__dict__)


_NUMBER = re.compile(r"^-?\d+(\.\d+)?$")


@lru_cache(maxsize=1)
def _published_rows() -> tuple[PublishedRow, ...]:
    name = "morphica_n1000_table.csv"
    rows = []
    for line, row in enumerate(csv.DictReader(io.StringIO(_checked_text(name))), start=2):
        try:
            numbers = [row[key] for key in ("rmst_steps", "rmst_ci_low", "rmst_ci_high", "median_steps", "q1_steps", "q3_steps")]
            if not all(_NUMBER.match(value or "") for value in numbers):
                raise ValueError(f"non-numeric steps {numbers}")
            item = PublishedRow(int(row["destroyed"]), row["method"], *(float(value) for value in numbers),
                                failures=int(row["failures"]), cases=int(row["cases"]))
        except (KeyError, ValueError, TypeError) as exc:
            raise DataFileError(f"usnet_opt/data/{name}, line {line}: cannot be read ({exc!r}).") from exc
        if item.method not in PUBLISHED_METHODS or not 0 <= item.failures <= item.cases:
            raise DataFileError(f"usnet_opt/data/{name}, line {line}: unknown method or failures outside [0, cases].")
        rows.append(item)
    return tuple(rows)


def morphica_published_table() -> list[PublishedRow]:
    """MORPHICA's published N = 1,000 results, one row per destroyed count and method.

    Raises
    ------
    DataFileError
        When the shipped table is missing, fails its sha256 check, or a row cannot be read.

    Examples
    --------
    >>> rows = morphica_published_table()
    >>> len(rows), sorted({row.destroyed for row in rows})[:3]
    (171, [50, 100, 150])
    >>> [(row.rmst_steps, row.failures) for row in rows if row.method == "MORPHICA" and row.destroyed == 500]
    [(120.5, 0)]
    """
    return list(_published_rows())


def _censor_step(setting: BenchmarkSetting | InstanceSet, owner: str) -> int:
    censor = getattr(setting, "censor_step", None)
    if isinstance(censor, bool) or not isinstance(censor, (int, np.integer)) or censor < 0:
        raise InvalidParameterError(parameter_message("setting", owner, "a BenchmarkSetting or InstanceSet",
                                                      type(setting).__name__))
    return int(censor)


def benchmark_step(steps_to_connect: int | None, setting: BenchmarkSetting | InstanceSet) -> int:
    """The step MORPHICA's logs record for a run the toolkit's simulator reports ``steps_to_connect`` for.

    Their ``Swarm.solve`` runs ``for step in range(max_steps)``: move every UAV once, count the
    clusters, ``break`` at one cluster, and return ``step``. The toolkit's simulator counts the
    moves (``steps_to_connect`` is the first t >= 1 after t moves with one cluster), so a run
    that reconnects after t moves is logged as t - 1, and one that never does as the last index
    ``max_steps - 1`` (1,799 at N = 1,000): the benchmark's censoring step. A run that
    reconnects at the very last move is logged at the same index, and the published table
    counts both as failures (``tools/build_manuscript_supplement.py``: an event is a logged step
    below the cutoff; RMST is the mean of the logged steps); :func:`benchmark_healed` says which.
    A case that is connected at once (``steps_to_connect = 0``) is logged at 0.

    Parameters
    ----------
    steps_to_connect : int or None
        :attr:`usnet_opt.sim.simulator.SimulationResult.steps_to_connect` of a run over the
        benchmark's horizon (``setting.max_steps`` / ``InstanceSet.horizon``); None when it
        never reconnected.
    setting : BenchmarkSetting or InstanceSet
        Gives the censoring step.

    Returns
    -------
    int
        ``min(max(steps_to_connect - 1, 0), censor_step)``; ``censor_step`` for None.

    Raises
    ------
    InvalidParameterError
        For a negative or non-integer ``steps_to_connect`` or a setting without a censoring step.

    Examples
    --------
    >>> setting = benchmark_setting(1000)
    >>> benchmark_step(1059, setting), benchmark_step(None, setting), benchmark_step(1800, setting)
    (1058, 1799, 1799)
    >>> benchmark_step(0, setting), benchmark_step(1, setting)
    (0, 0)
    """
    censor = _censor_step(setting, "benchmark_step")
    if steps_to_connect is None:
        return censor
    steps = check_int(steps_to_connect, "steps_to_connect", "benchmark_step", minimum=0)
    return min(max(steps - 1, 0), censor)


def benchmark_healed(steps_to_connect: int | None, setting: BenchmarkSetting | InstanceSet) -> bool:
    """Whether the published table counts the run as reconnected: its logged step is below the censoring step.

    Examples
    --------
    >>> setting = benchmark_setting(1000)
    >>> benchmark_healed(1799, setting), benchmark_healed(1800, setting), benchmark_healed(None, setting)
    (True, False, False)
    """
    return benchmark_step(steps_to_connect, setting) < _censor_step(setting, "benchmark_healed")
