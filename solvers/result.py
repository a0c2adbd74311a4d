"""The result of every formulation of problem P1 (eq. optimization_single), built and re-checked.

The one result type, :class:`SolverResult`, and its :class:`Status` enum live in the core
(:mod:`usnet_opt.methods.solver_result`, so that a plan can carry them without the core
importing ``solvers``); its table there names every field and its deprecated aliases. This
module re-exports them, and builds results: :func:`finalize` re-checks every plan with the core
graph code (:func:`usnet_opt.graph.is_connected` under the link model) and reports a plan that
fails the check as ``infeasible``; :func:`relative_gap` is the one definition of ``gap``.
"""

from __future__ import annotations

import math

import numpy as np

from usnet_opt.graph import is_connected
from usnet_opt.links import LinkModel
from usnet_opt.methods.solver_result import (
    DETAILS_BY_FORMULATION,
    MinlpDetails,
    MisocpDetails,
    NlpDetails,
    SolverDetails,
    SolverResult,
    Status,
    TreeSocpDetails,
)

__all__ = [
    "Status",
    "SolverResult",
    "SolverDetails",
    "TreeSocpDetails",
    "MisocpDetails",
    "NlpDetails",
    "MinlpDetails",
    "DETAILS_BY_FORMULATION",
    "relative_gap",
    "finalize",
    "OPTIMALITY_GAP",
]

#: Relative gap under which a plan is called optimal (the issue's target gap).
OPTIMALITY_GAP = 1e-4


def relative_gap(upper: float, lower: float) -> float:
    """Relative gap with SCIP's definition: ``|U - L| / min(|U|, |L|)``.

    It is 0 when ``U == L`` (also when both are 0) and infinite when one of them is 0 or they
    have opposite signs, exactly as SCIP's ``SCIPgetGap``.

    Examples
    --------
    >>> relative_gap(2.0, 1.0)
    1.0
    >>> relative_gap(0.0, 0.0)
    0.0
    >>> relative_gap(1.0, 0.0)
    inf
    """
    upper, lower = float(upper), float(lower)
    if not (math.isfinite(upper) and math.isfinite(lower)):
        return math.inf
    if abs(upper - lower) <= 1e-12 * max(1.0, abs(upper)):
        return 0.0
    if upper * lower <= 0.0:
        return math.inf
    return abs(upper - lower) / min(abs(upper), abs(lower))


def finalize(
    positions: np.ndarray,
    targets: np.ndarray | None,
    *,
    link_model: LinkModel,
    status: Status,
    lower_bound: float,
    wall_time_s: float,
    solver: str,
    formulation: str,
    log: str = "",
    gap: float | None = None,
    local_optimum: bool = False,
    lower_bound_name: str | None = None,
    details: SolverDetails | None = None,
) -> SolverResult:
    """Re-check a plan with the core graph code and build its :class:`SolverResult`.

    A plan that is not connected under ``link_model`` is reported as ``infeasible``, whatever
    ``status`` says (which the result's ``status_before_recheck`` keeps). When ``gap`` is None it
    is computed with :func:`relative_gap`; a ``feasible`` plan whose gap is <=
    :data:`OPTIMALITY_GAP` is promoted to ``optimal`` (the bound certifies it), a time-limited
    one never is.

    Parameters
    ----------
    positions : array (n, 3)
        The remaining UAVs p_i.
    targets : array (n, 3) or None
        The solver's plan; None when it gave none (the result is then an ``error``, or
        ``infeasible`` when the solver said so).
    link_model : LinkModel
        The model of the re-check.
    status : Status
        What the solver claimed.
    lower_bound : float
        The proven lower bound on the optimal J_s (metres), and ``lower_bound_name`` what proved it.
    wall_time_s, solver, formulation, log, local_optimum, details
        As the fields of :class:`SolverResult`.
    gap : float, optional
        The relative gap when the solver knows a larger one than the plan's to the bound.

    Returns
    -------
    SolverResult

    Examples
    --------
    >>> from usnet_opt.links import DistanceThreshold
    >>> result = finalize(np.zeros((2, 3)), np.array([[0, 0, 0], [200, 0, 0.0]]),
    ...                   link_model=DistanceThreshold(120.0), status=Status.OPTIMAL, lower_bound=0.0,
    ...                   wall_time_s=0.0, solver="demo", formulation="tree-socp")
    >>> result.status.value, result.status_before_recheck.value, result.connected
    ('infeasible', 'optimal', False)
    """
    common = dict(lower_bound_m=float(lower_bound), wall_time_s=wall_time_s, solver=solver, formulation=formulation,
                  log=log, local_optimum=local_optimum, lower_bound_name=lower_bound_name, details=details)
    if targets is None:
        return SolverResult(status=status if status in (Status.ERROR, Status.INFEASIBLE) else Status.ERROR,
                            J_s_m=math.nan, gap=math.inf, targets=None, connected=False, **common)
    targets = np.asarray(targets, dtype=float)
    j_s = float(np.linalg.norm(targets - positions, axis=1).max())
    connected = bool(np.all(np.isfinite(targets))) and is_connected(targets, link_model)
    if gap is None:
        gap = relative_gap(j_s, lower_bound)
    before = None
    if not connected:
        before, status = status, Status.INFEASIBLE
    elif status is Status.FEASIBLE and gap <= OPTIMALITY_GAP:
        status = Status.OPTIMAL
    return SolverResult(status=status, J_s_m=j_s, gap=float(gap), targets=targets, connected=connected,
                        status_before_recheck=before, **common)
