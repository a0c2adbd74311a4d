"""The peers' instance sets by name, behind one interface (the CLI's ``--instance-set``).

An instance set is a shipped swarm, a link model, a horizon and a rule that draws the destroyed
UAVs of each case. Two families ship:

* ``morphica-n1000`` (and ``morphica-n20`` ... ``morphica-n500``): MORPHICA's one-off damage
  benchmark on the ML-DAGL swarms (:mod:`usnet_opt.sim.morphica_instances`), 3-D;
* ``mdsg``: the MDSG repository's 200-UAV damage experiment (:mod:`usnet_opt.sim.mdsg_instances`),
  planar: its methods move in the plane z = 50 m (:meth:`InstanceSet.prepare`).

A case is named by its destroyed count and its number (0-based) among the cases of that count;
:class:`InstanceCase` also keeps the seed index the peer's code walks and the sha256 of the
destroyed set, so stored trials can be matched to the peer's logs.

Examples
--------
>>> benchmark = instance_set("morphica-n1000")
>>> benchmark.n_uavs, benchmark.horizon, benchmark.censor_step
(1000, 1800, 1799)
>>> case = benchmark.case(500, 3)
>>> case.seed_index, len(case.destroyed)
(3, 500)
>>> sorted(INSTANCE_SETS)[:2]
['mdsg', 'morphica-n100']
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from usnet_opt._validation import check_int
from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import RestorationMethod

__all__ = ["InstanceCase", "InstanceSet", "INSTANCE_SETS", "instance_set"]


@dataclass(frozen=True)
class InstanceCase:
    """One case of an instance set.

    Attributes
    ----------
    instance_set : str
    destroyed_count : int
    case : int
        Its number among the cases of its destroyed count (0-based).
    seed_index : int
        The index the peer's code walks to draw it (MORPHICA's seed index, the MDSG logs' case).
    destroyed : tuple of int
        The destroyed UAVs, sorted.
    destroyed_sha256 : str
    """

    instance_set: str
    destroyed_count: int
    case: int
    seed_index: int
    destroyed: tuple[int, ...]
    destroyed_sha256: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready copy."""
        return {"instance_set": self.instance_set, "destroyed_count": self.destroyed_count, "case": self.case,
                "seed_index": self.seed_index, "destroyed": list(self.destroyed),
                "destroyed_sha256": self.destroyed_sha256}


@dataclass(frozen=True)
class InstanceSet:
    """A named instance set: its swarm, setting and cases.

    Attributes
    ----------
    name, description : str
    n_uavs : int
    area_m : tuple of 3 floats
        The area the swarm lives in (the learned methods' output box, the rally point's frame).
    horizon : int
        Steps simulated per case.
    censor_step : int
        The step a run that never reconnected is logged at.
    speed_m_per_step : float
    destroyed_counts : tuple of int
    planar : bool
        Whether methods are restricted to the plane of the swarm (the MDSG setting).
    """

    name: str
    description: str
    n_uavs: int
    area_m: tuple[float, float, float]
    horizon: int
    censor_step: int
    speed_m_per_step: float
    destroyed_counts: tuple[int, ...]
    planar: bool
    _swarm: Callable[[], np.ndarray]
    _link_model: Callable[[], LinkModel]
    _cases: Callable[[int], list[InstanceCase]]

    def swarm(self) -> np.ndarray:
        """The swarm before the destruction, (n, 3) [m], a fresh copy."""
        return self._swarm()

    def link_model(self) -> LinkModel:
        """The set's link model."""
        return self._link_model()

    def cases(self, destroyed_count: int) -> list[InstanceCase]:
        """Every case of ``destroyed_count`` destroyed UAVs.

        Raises
        ------
        InvalidParameterError
            For a count the set does not have.
        """
        count = check_int(destroyed_count, "destroyed_count", f"the {self.name} instance set", minimum=1)
        if count not in self.destroyed_counts:
            raise InvalidParameterError(parameter_message(
                "destroyed_count", f"the {self.name} instance set", f"one of {list(self.destroyed_counts)}", count))
        return self._cases(count)

    def case(self, destroyed_count: int, case: int) -> InstanceCase:
        """Case number ``case`` (0-based) of ``destroyed_count`` destroyed UAVs.

        Raises
        ------
        InvalidParameterError
            For a count the set does not have or a case number beyond its cases.
        """
        cases = self.cases(destroyed_count)
        number = check_int(case, "case", f"the {self.name} instance set", minimum=0)
        if number >= len(cases):
            raise InvalidParameterError(parameter_message(
                "case", f"the {self.name} instance set at {destroyed_count} destroyed",
                f"a case number in [0, {len(cases) - 1}]", case))
        return cases[number]

    def remaining(self, case: InstanceCase) -> np.ndarray:
        """The remaining UAVs' positions right after the destruction of ``case``."""
        return np.delete(self.swarm(), list(case.destroyed), axis=0)

    def prepare(self, method: RestorationMethod) -> RestorationMethod:
        """``method`` as the set flies it (restricted to the plane for a planar set)."""
        if not self.planar:
            return method
        from usnet_opt.sim.mdsg_instances import planar

        return planar(method)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (no swarm)."""
        return {"name": self.name, "description": self.description, "n_uavs": self.n_uavs, "area_m": list(self.area_m),
                "horizon": self.horizon, "censor_step": self.censor_step, "speed_m_per_step": self.speed_m_per_step,
                "destroyed_counts": list(self.destroyed_counts), "planar": self.planar}


def _morphica(n_uavs: int) -> InstanceSet:
    from usnet_opt.sim import morphica_instances as benchmark

    setting = benchmark.benchmark_setting(n_uavs)
    name = f"morphica-n{n_uavs}"

    return InstanceSet(
        name=name,
        description=(f"MORPHICA's one-off damage benchmark on the ML-DAGL {n_uavs}-UAV swarm "
                     f"({benchmark.MORPHICA_REPOSITORY} at {benchmark.MORPHICA_COMMIT})"),
        n_uavs=n_uavs, area_m=setting.area_m, horizon=setting.max_steps, censor_step=setting.censor_step,
        speed_m_per_step=setting.speed_m_per_step, destroyed_counts=setting.destroyed_counts, planar=False,
        _swarm=lambda: benchmark.benchmark_swarm(n_uavs), _link_model=benchmark.benchmark_link_model,
        _cases=lambda count: benchmark.benchmark_cases(count, n_uavs=n_uavs),
    )


def _mdsg() -> InstanceSet:
    from usnet_opt.sim import mdsg_instances as mdsg

    setting = mdsg.MDSG_SETTING

    def cases(count: int) -> list[InstanceCase]:
        return [InstanceCase("mdsg", c.destroyed_count, number, c.case, c.destroyed, c.destroyed_sha256)
                for number, c in enumerate(mdsg.mdsg_cases(count))]

    return InstanceSet(
        name="mdsg",
        description=f"the MDSG repository's 200-UAV damage experiment, planar ({mdsg.MDSG_REPOSITORY} at {mdsg.MDSG_COMMIT})",
        n_uavs=setting.n_uavs, area_m=setting.area_m, horizon=setting.max_steps, censor_step=setting.logged_cap,
        speed_m_per_step=setting.speed_m_per_step, destroyed_counts=setting.destroyed_counts, planar=True,
        _swarm=mdsg.mdsg_swarm, _link_model=mdsg.mdsg_link_model, _cases=cases,
    )


#: The instance sets by name, each built on first use.
INSTANCE_SETS: dict[str, Callable[[], InstanceSet]] = {
    **{f"morphica-n{n}": (lambda n=n: _morphica(n)) for n in (20, 50, 100, 200, 500, 1000)},
    "mdsg": _mdsg,
}


def instance_set(name: str) -> InstanceSet:
    """The instance set called ``name`` (one of :data:`INSTANCE_SETS`).

    Raises
    ------
    InvalidParameterError
        For an unknown name.
    """
    if name not in INSTANCE_SETS:
        raise InvalidParameterError(parameter_message("name", "instance_set", f"one of {sorted(INSTANCE_SETS)}", name))
    return INSTANCE_SETS[name]()
