"""One result type for every formulation of problem P1 (eq. optimization_single).

Every solver of this package (tree SOCP, MISOCP, NLP) returns a :class:`SolverResult` whose
status is one member of the shared :class:`Status` enum, so that Clarabel, SCIP, IPOPT and Bonmin
read the same:

* ``optimal``: the objective is certified optimal (a relative gap <= 1e-4 to a proven lower bound);
* ``feasible``: a connected plan with a (possibly large) gap to the proven lower bound;
* ``time_limit``: the time limit stopped the search; the incumbent plan is returned with its gap;
* ``infeasible``: no plan that passes the connectivity re-check (whatever the solver said);
* ``error``: the solver failed.

Every plan is re-checked with the core graph code (:func:`usnet_opt.graph.is_connected` under the
link model) by :func:`finalize`; a plan that fails the check is reported as ``infeasible``.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from usnet_opt.graph import is_connected
from usnet_opt.json_ready import to_json_ready
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import SolverOutcome

__all__ = ["Status", "SolverResult", "relative_gap", "finalize", "OPTIMALITY_GAP"]

#: Facts too large for a plan's summary (the plan holds the targets; trees are for the solvers).
_LARGE_FACTS = frozenset({"edges", "edge_duals", "scip_tree", "bonmin_tree"})

#: Relative gap under which a plan is called optimal (the issue's target gap).
OPTIMALITY_GAP = 1e-4


class Status(str, enum.Enum):
    """Outcome of a solve, shared by all formulations."""

    OPTIMAL = "optimal"
    FEASIBLE = "feasible"
    TIME_LIMIT = "time_limit"
    INFEASIBLE = "infeasible"
    ERROR = "error"

    def __str__(self) -> str:
        return self.value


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


@dataclass
class SolverResult:
    """The answer of one formulation of P1.

    Attributes
    ----------
    status : Status
    objective : float
        J_s = max_i ||x_i - p_i|| of ``positions``, recomputed from the positions (never the
        solver's own objective value); ``nan`` when there is no plan.
    lower_bound : float
        The best proven lower bound on the optimal J_s; ``info["lower_bound_name"]`` names
        what proved it (for the MISOCP the highest of SCIP's dual bound, the tree search's bound
        and the a-priori bound of :mod:`solvers.bounds`, which its ``info`` keeps apart as
        ``a_priori_bound``; the a-priori bound for the other formulations).
    gap : float
        Relative gap (:func:`relative_gap`; SCIP's own figure for the MISOCP); ``inf`` when
        unknown.
    positions : ndarray (n, 3) or None
        Target positions of the plan.
    wall_time_s : float
    solver : str
        Which backend produced the plan (e.g. ``"CLARABEL"``, ``"SCIP"``, ``"IPOPT"``).
    formulation : str
        ``"tree-socp"``, ``"misocp"``, ``"nlp"`` or ``"minlp"``.
    log : str
        The solver's log (or a short note when the solver wrote none).
    connected : bool
        Result of the core re-check of ``positions``.
    local_optimum : bool
        True when the plan is only a local optimum (IPOPT).
    info : dict
        Formulation-specific, JSON-ready facts (tree edges, rounds, SCIP status, ...).
    """

    status: Status
    objective: float
    lower_bound: float
    gap: float
    positions: np.ndarray | None
    wall_time_s: float
    solver: str
    formulation: str
    log: str = ""
    connected: bool = False
    local_optimum: bool = False
    info: dict[str, Any] = field(default_factory=dict)

    def to_dict(self, *, include_positions: bool = False, include_log: bool = False) -> dict[str, Any]:
        """JSON-ready summary (non-finite numbers become ``None``); the formulation's facts come
        first, so none of them can overwrite the result's own fields."""
        out: dict[str, Any] = {
            **self.info,
            "status": self.status.value,
            "objective": to_json_ready(self.objective),
            "lower_bound": to_json_ready(self.lower_bound),
            "gap": to_json_ready(self.gap),
            "wall_time_s": float(self.wall_time_s),
            "solver": self.solver,
            "formulation": self.formulation,
            "connected": bool(self.connected),
            "local_optimum": bool(self.local_optimum),
        }
        if include_positions and self.positions is not None:
            out["positions"] = np.asarray(self.positions).tolist()
        if include_log:
            out["log"] = self.log
        return out

    def outcome(self) -> SolverOutcome:
        """The typed account a plan carries (:class:`usnet_opt.methods.base.SolverOutcome`):
        the same numbers, with the formulation's facts (less the tree and its duals, which are
        large) as ``details``."""
        details = {key: value for key, value in self.info.items() if key not in _LARGE_FACTS and key != "lower_bound_name"}
        return SolverOutcome(
            status=self.status.value,
            objective_m=float(self.objective),
            lower_bound_m=float(self.lower_bound),
            lower_bound_name=self.info.get("lower_bound_name"),
            gap=float(self.gap),
            solver=self.solver,
            formulation=self.formulation,
            wall_time_s=float(self.wall_time_s),
            local_optimum=bool(self.local_optimum),
            details=to_json_ready(details),
        )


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
    info: dict[str, Any] | None = None,
) -> SolverResult:
    """Re-check a plan with the core graph code and build its :class:`SolverResult`.

    A plan that is not connected under ``link_model`` is reported as ``infeasible``, whatever
    ``status`` says (which ``info["status_before_recheck"]`` keeps). When ``gap`` is None it is computed with :func:`relative_gap`; a
    ``feasible`` plan whose gap is <= :data:`OPTIMALITY_GAP` is promoted to ``optimal`` (the
    bound certifies it), a time-limited one never is.
    """
    info = dict(info or {})
    if targets is None:
        return SolverResult(
            status=status if status in (Status.ERROR, Status.INFEASIBLE) else Status.ERROR,
            objective=math.nan,
            lower_bound=float(lower_bound),
            gap=math.inf,
            positions=None,
            wall_time_s=wall_time_s,
            solver=solver,
            formulation=formulation,
            log=log,
            connected=False,
            local_optimum=local_optimum,
            info=info,
        )
    targets = np.asarray(targets, dtype=float)
    objective = float(np.linalg.norm(targets - positions, axis=1).max())
    connected = bool(np.all(np.isfinite(targets))) and is_connected(targets, link_model)
    if gap is None:
        gap = relative_gap(objective, lower_bound)
    if not connected:
        # Not "solver_status": that key is the backend's own status word (tree SOCP).
        info["status_before_recheck"] = status.value
        status = Status.INFEASIBLE
    elif status is Status.FEASIBLE and gap <= OPTIMALITY_GAP:
        status = Status.OPTIMAL
    return SolverResult(
        status=status,
        objective=objective,
        lower_bound=float(lower_bound),
        gap=float(gap),
        positions=targets,
        wall_time_s=wall_time_s,
        solver=solver,
        formulation=formulation,
        log=log,
        connected=connected,
        local_optimum=local_optimum,
        info=info,
    )
