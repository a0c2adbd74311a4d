"""The physical limit of recovery: a certified bracket on the best possible recovery time.

With speed v per step, a UAV has moved at most v t by step t, so a configuration that is
connected at step t is a plan of problem P1 with J_s <= v t: no method can reconnect before
step ``ceil(J_s* / v)``, and a certified lower bound L <= J_s* gives the earliest step
``ceil(L / v)``. Flying every UAV straight to a certified connected plan of J_s = U, each at
speed v, puts every UAV on its target by step ``ceil(U / v)``, so the best method reconnects no
later than that. The two give :class:`LimitBracket`: steps in the toolkit's convention (the
first step t >= 1 after the moves at which the swarm is one cluster, as
``SimulationResult.steps_to_connect``; 0 when the destruction did not disconnect it).

Both sides are certified: the lower bound by :mod:`solvers.bounds` or by the exact solve's
proof, the plan by the core graph code's connectivity re-check (:func:`usnet_opt.methods.base.checked_plan`).

Examples
--------
>>> import numpy as np
>>> bracket = certified_limit(np.array([[0.0, 0, 0], [200, 0, 0], [400, 0, 0]]), time_limit=5, workers=1)
>>> round(bracket.lower_bound_m, 6), round(bracket.plan_J_s_m, 3), bracket.steps(1.0)
(80.0, 80.0, (80, 81))
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from usnet_opt._validation import as_positions, check_positive
from usnet_opt.errors import InvalidParameterError, SolverError, TooFewUAVsError, parameter_message
from usnet_opt.graph import is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

from solvers.result import relative_gap

__all__ = ["LimitBracket", "recovery_steps", "certified_limit"]


def recovery_steps(lower_bound_m: float, plan_J_s_m: float, speed_m_per_step: float) -> tuple[int, int]:
    """The bracket [earliest, latest] on the best possible recovery step at ``speed_m_per_step``.

    ``earliest = ceil(L / v)`` (0 when L = 0) and ``latest = ceil(U / v)``; a tolerance of 1e-9
    steps keeps a plan that lands exactly on a whole step from being pushed to the next.

    Raises
    ------
    InvalidParameterError
        For a speed that is not positive or a bound above the plan.

    Examples
    --------
    >>> recovery_steps(27.99, 28.5, 1.0)
    (28, 29)
    >>> recovery_steps(0.0, 0.0, 2.0)
    (0, 0)
    """
    speed = check_positive(speed_m_per_step, "speed_m_per_step", "recovery_steps")
    if not (math.isfinite(lower_bound_m) and math.isfinite(plan_J_s_m)) or lower_bound_m > plan_J_s_m + 1e-9:
        raise InvalidParameterError(parameter_message(
            "lower_bound_m", "recovery_steps", f"a finite bound at most the plan's J_s ({plan_J_s_m})", lower_bound_m))
    return (max(0, math.ceil(lower_bound_m / speed - 1e-9)), max(0, math.ceil(plan_J_s_m / speed - 1e-9)))


@dataclass(frozen=True)
class LimitBracket:
    """A certified lower bound and a certified plan of P1 for one instance.

    Attributes
    ----------
    lower_bound_m : float
        Proven: no plan has a smaller J_s.
    lower_bound_name : str
        Which argument proved it.
    plan_J_s_m : float
        J_s of ``targets``, recomputed from them.
    plan_name : str
        Which method found the plan.
    targets : ndarray (n, 3)
        The plan, re-checked connected.
    gap : float
        ``(plan - bound) / bound`` with SCIP's definition (:func:`solvers.result.relative_gap`).
    status : str
        ``optimal`` when the gap is at most 1e-4, else ``time_limit``.
    wall_time_s : float
    """

    lower_bound_m: float
    lower_bound_name: str
    plan_J_s_m: float
    plan_name: str
    targets: np.ndarray
    gap: float
    status: str
    wall_time_s: float

    def steps(self, speed_m_per_step: float) -> tuple[int, int]:
        """The bracket on the best possible recovery step at this speed (:func:`recovery_steps`)."""
        return recovery_steps(self.lower_bound_m, self.plan_J_s_m, speed_m_per_step)

    def to_dict(self, *, speed_m_per_step: float | None = None) -> dict[str, Any]:
        """JSON-ready copy without the targets; with a speed, the step bracket too."""
        out: dict[str, Any] = {
            "lower_bound_m": self.lower_bound_m, "lower_bound_name": self.lower_bound_name,
            "plan_J_s_m": self.plan_J_s_m, "plan_name": self.plan_name,
            "gap": self.gap if math.isfinite(self.gap) else None, "status": self.status,
            "wall_time_s": self.wall_time_s,
        }
        if speed_m_per_step is not None:
            earliest, latest = self.steps(speed_m_per_step)
            out.update(speed_m_per_step=float(speed_m_per_step), earliest_step=earliest, latest_step=latest)
        return out


def certified_limit(
    positions: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    time_limit: float = 60.0,
    seed: int = 0,
    workers: int | None = None,
) -> LimitBracket:
    """The certified bracket on J_s* for the remaining UAVs at ``positions``.

    The a-priori bounds of :mod:`solvers.bounds`, then the exact MISOCP (:func:`solvers.misocp.solve_misocp`,
    its tree search and SCIP) for at most ``time_limit`` seconds; the best proven bound and the
    best re-checked plan are kept.

    Parameters
    ----------
    positions : ndarray (n, 3)
        The remaining UAVs right after the destruction, n >= 2.
    link_model : LinkModel
    time_limit : float
        Seconds for the exact solve (> 0).
    seed : int
    workers : int, optional
        Processes of the exact solve (its default: 2).

    Returns
    -------
    LimitBracket

    Raises
    ------
    TooFewUAVsError
        With fewer than 2 UAVs.
    InvalidParameterError
        For bad positions or a time limit that is not positive.
    """
    from solvers.bounds import best_lower_bound
    from solvers.misocp import solve_misocp
    from solvers.misocp.solve import resolve_options
    from usnet_opt.methods.base import checked_plan

    start = time.perf_counter()
    positions = as_positions(positions, "certified_limit")
    if positions.shape[0] < 2:
        raise TooFewUAVsError(parameter_message("positions", "certified_limit", "at least 2 UAVs", f"{positions.shape[0]} UAVs"))
    time_limit = check_positive(time_limit, "time_limit", "certified_limit")
    if is_connected(positions, link_model):
        return LimitBracket(0.0, "connected", 0.0, "connected", positions.copy(), 0.0, "optimal",
                            time.perf_counter() - start)
    bound, bound_name = best_lower_bound(positions, link_model=link_model, seed=seed)
    fields: dict[str, Any] = {"time_limit": time_limit}
    if workers is not None:
        fields["workers"] = workers
    result = solve_misocp(positions, link_model=link_model, options=resolve_options(None, fields))
    if result.positions is None:
        raise SolverError(f"certified_limit: the exact solve returned no plan (status {result.status}).")
    plan = checked_plan(positions, np.asarray(result.positions, dtype=float), method="misocp", link_model=link_model,
                        wall_time_s=0.0)
    if not plan.connected:
        raise SolverError("certified_limit: the exact solve's plan fails the connectivity re-check.")
    if str(result.status) in ("optimal", "time_limit", "feasible") and math.isfinite(result.lower_bound) \
            and result.lower_bound > bound:
        bound, bound_name = float(result.lower_bound), str(result.info.get("lower_bound_name") or "misocp")
    bound = min(bound, plan.max_displacement)  # rounding: a proof never exceeds the plan it brackets
    gap = relative_gap(plan.max_displacement, bound)
    return LimitBracket(float(bound), bound_name, float(plan.max_displacement), "misocp", plan.targets, gap,
                        "optimal" if gap <= 1e-4 else "time_limit", time.perf_counter() - start)
