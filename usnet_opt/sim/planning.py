"""Plan with any method: the one answer to "what targets does this method give these UAVs?".

A planner answers directly (:meth:`usnet_opt.methods.base.Planner.plan`). A controller has no
targets of its own, so it is flown by the simulator until the remaining UAVs connect (or the
horizon ends) and the positions it reached are its plan (:class:`ControllerPlanner`). Both are
re-checked for connectivity by :func:`usnet_opt.methods.base.checked_plan`.

Examples
--------
>>> import numpy as np
>>> from usnet_opt.methods.cen import CEN
>>> positions = np.array([[0.0, 0, 0], [300, 0, 0]])
>>> plan = plan_with(CEN(), positions)
>>> plan.connected, plan.info["steps_to_connect"]
(True, 90)
"""

from __future__ import annotations

from typing import Any, Callable, ClassVar

import numpy as np

from usnet_opt._validation import as_positions
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel
from usnet_opt.methods.base import Controller, Plan, Planner, Proposal, RestorationMethod
from usnet_opt.params import MotionParameters
from usnet_opt.sim.simulator import simulate

__all__ = ["ControllerPlanner", "as_planner", "plan_with"]


class ControllerPlanner(Planner):
    """A controller seen as a planner: fly it until the remaining UAVs connect.

    Parameters
    ----------
    controller : Controller
    motion : MotionParameters
        v_0, the arrival tolerance and the horizon T of the flight.
    progress : callable, optional
        Called with 1 after each simulated step (a progress bar's ``update``).
    destroyed_positions : array (m, 3), optional
        Last positions of UAVs destroyed just before the plan (a one-off UED): the controller is
        flown from the whole swarm with these destroyed at t = 0, so that a method that steers
        by the destroyed UAVs (MDSG-APF, MDSG-GC, DEMD) sees them; the plan is still the
        remaining UAVs' positions.

    Notes
    -----
    The plan's ``info`` holds ``steps_to_connect`` (``None`` when the horizon ended first) and
    ``healed``.
    """

    information_used: ClassVar[str] = "what the flown controller uses"

    def __init__(
        self,
        controller: Controller,
        *,
        motion: MotionParameters = MotionParameters(),
        progress: Callable[[int], None] | None = None,
        destroyed_positions: np.ndarray | None = None,
    ) -> None:
        if not isinstance(controller, Controller):
            raise TypeError(f"ControllerPlanner flies a Controller. Got {type(controller).__name__} instead.")
        self.controller = controller
        self.motion = motion
        self.progress = progress
        self.destroyed_positions = (
            None if destroyed_positions is None
            else as_positions(destroyed_positions, "ControllerPlanner", name="destroyed_positions", min_count=0)
        )
        self.name = controller.name  # type: ignore[misc]

    def describe(self) -> dict[str, Any]:
        return {**self.controller.describe(), "flown_as": "planner", "horizon_steps": self.motion.horizon_steps}

    def _targets(self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> Proposal:
        n = positions.shape[0]
        lost = self.destroyed_positions if self.destroyed_positions is not None else np.zeros((0, 3))
        result = simulate(
            np.vstack([positions, lost]),
            self.controller,
            destroyed=np.arange(n, n + lost.shape[0]) if lost.shape[0] else None,
            motion=self.motion,
            link_model=link_model,
            seed=seed,
            record_trajectory=True,
            progress=self.progress,
        )
        step = result.steps_to_connect if result.steps_to_connect is not None else result.horizon
        return Proposal(result.trajectory[step][:n], {"steps_to_connect": result.steps_to_connect, "healed": result.healed})


def as_planner(
    method: RestorationMethod,
    *,
    motion: MotionParameters = MotionParameters(),
    progress: Callable[[int], None] | None = None,
    destroyed_positions: np.ndarray | None = None,
) -> Planner:
    """``method`` itself when it plans, a :class:`ControllerPlanner` flying it when it controls
    (with ``destroyed_positions``, see :class:`ControllerPlanner`).

    Raises
    ------
    TypeError
        When ``method`` is neither a planner nor a controller.
    """
    if isinstance(method, Planner):
        return method
    if isinstance(method, Controller):
        return ControllerPlanner(method, motion=motion, progress=progress, destroyed_positions=destroyed_positions)
    raise TypeError(
        f"The 'method' parameter of plan_with must be a Planner or a Controller. Got {type(method).__name__} instead."
    )


def plan_with(
    method: RestorationMethod,
    positions: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    seed: int | None = 0,
    motion: MotionParameters = MotionParameters(),
    progress: Callable[[int], None] | None = None,
    destroyed_positions: np.ndarray | None = None,
) -> Plan:
    """Plan targets for the remaining UAVs ``positions`` (n, 3) with a planner or a controller.

    Parameters
    ----------
    method : Planner or Controller
    positions : array (n, 3)
    link_model : LinkModel
    seed : int or None
    motion : MotionParameters
        For a controller: v_0, the arrival tolerance and the horizon of its flight.
    progress : callable, optional
        For a controller: called with 1 after each simulated step.
    destroyed_positions : array (m, 3), optional
        For a controller: the UAVs destroyed at t = 0, which it may steer by (a planner sees
        only ``positions``, as problem P1 states).

    Returns
    -------
    Plan
        Re-checked for connectivity under ``link_model``.
    """
    planner = as_planner(method, motion=motion, progress=progress, destroyed_positions=destroyed_positions)
    return planner.plan(positions, link_model=link_model, seed=seed)
