"""Optimality-gap analysis: every planner on every instance against the certified lower bound
and the best known plan (problem P1).

For one instance (the positions of the remaining UAVs) each planner's plan is re-checked for
connectivity; the best certified lower bound is the largest of ``solvers.bounds`` and of any
bound a solver proved (SCIP's dual bound); the best known plan is the smallest J_s among the
connected plans. Each row then carries ``ratio_to_bound = J_s / bound`` and
``gap_to_best = (J_s - best) / best``.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Mapping

import numpy as np

from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

__all__ = ["gap_rows", "gap_table", "summarise_gaps"]


def _finite(value: Any) -> float | None:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def gap_rows(
    positions: np.ndarray,
    planners: Mapping[str, Mapping[str, Any]],
    *,
    seed: int = 0,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    method_names: Mapping[str, str] | None = None,
    destroyed_positions: np.ndarray | None = None,
) -> list[dict[str, Any]]:
    """One row per planner for one instance.

    Parameters
    ----------
    positions : array (n, 3)
        Remaining UAVs.
    planners : mapping name -> options
        Registered method names (or labels, see ``method_names``) and their constructor options.
    seed : int
    link_model : LinkModel
    method_names : mapping label -> name, optional
        The registered method of each key of ``planners`` that is a label rather than a name
        (e.g. ``{"crmgc-paper": "crmgc"}``), so one method can run under several settings.
    destroyed_positions : array (m, 3), optional
        The UAVs the one-off UED destroyed: a controller is flown with them destroyed at t = 0
        (:func:`usnet_opt.sim.planning.plan_with`), as in the one-off sweep, so that methods
        steering by the destroyed UAVs see them. Planners see only ``positions`` (problem P1).

    Returns
    -------
    list of dict
        ``planner, J_s_m, connected, wall_time_s, status, solver_lower_bound_m, lower_bound_m,
        lower_bound_name, best_known_m, best_known_by, ratio_to_bound, gap_to_best, time_limit_s``
        (the planner's ``time_limit`` option, or None) and ``trace`` (the solver's anytime
        record, ``details["trace"]``, or None); a planner that raised gets ``error`` and
        ``connected = False``.
    """
    from solvers.bounds import best_lower_bound
    from usnet_opt.methods.registry import get_method
    from usnet_opt.sim.planning import plan_with

    bound, bound_name = best_lower_bound(positions, link_model=link_model, seed=seed)
    rows: list[dict[str, Any]] = []
    names = dict(method_names or {})
    for name, options in planners.items():
        row: dict[str, Any] = {"planner": name, "time_limit_s": _finite(dict(options).get("time_limit"))}
        try:
            plan = plan_with(get_method(names.get(name, name), **dict(options)), positions, link_model=link_model, seed=seed,
                             destroyed_positions=destroyed_positions)
            solver = plan.solver
            row.update(
                J_s_m=float(plan.J_s_m),
                connected=bool(plan.connected),
                wall_time_s=float(plan.wall_time_s),
                status=solver.status.value if solver is not None else None,
                solver_lower_bound_m=_finite(solver.lower_bound_m) if solver is not None and solver.certifies else None,
                solver_bound_source=solver.lower_bound_name if solver is not None else None,
                fallback_used=plan.info.get("fallback_used"),
                # An anytime solver's record of its incumbent and bound (the MISOCP's).
                trace=getattr(solver.details, "trace", None) if solver is not None else None,
            )
        except Exception as exc:  # a failing planner is a result of the study, not a crash
            row.update(J_s_m=None, connected=False, wall_time_s=None, status="error", solver_lower_bound_m=None, error=f"{type(exc).__name__}: {exc}")
        rows.append(row)
    for row in rows:
        proven = row.get("solver_lower_bound_m")
        # Only a solver's proven bound is certified; a heuristic's "lower bound" field is the same
        # certified bound from solvers.bounds, so taking the max never overstates.
        if proven is not None and proven > bound:
            # Which part of the solver proved it (SCIP's dual bound, the tree search, ...).
            bound, bound_name = proven, f"{row['planner']} (proven bound: {row.get('solver_bound_source') or 'solver'})"
    connected = [row for row in rows if row["connected"] and row["J_s_m"] is not None]
    best = min(connected, key=lambda row: row["J_s_m"]) if connected else None
    for row in rows:
        row["lower_bound_m"] = bound
        row["lower_bound_name"] = bound_name
        row["best_known_m"] = best["J_s_m"] if best else None
        row["best_known_by"] = best["planner"] if best else None
        js = row["J_s_m"]
        row["ratio_to_bound"] = (js / bound) if (js is not None and bound > 0 and row["connected"]) else None
        row["gap_to_best"] = (
            (js - best["J_s_m"]) / best["J_s_m"]
            if (js is not None and best and best["J_s_m"] > 0 and row["connected"])
            else None
        )
    return rows


def gap_table(
    instances: Iterable[tuple[str, np.ndarray]],
    planners: Mapping[str, Mapping[str, Any]],
    *,
    seed: int = 0,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    method_names: Mapping[str, str] | None = None,
):
    """Rows of :func:`gap_rows` for each ``(instance_id, positions)``, as a pandas DataFrame."""
    import pandas as pd

    records = []
    for instance_id, positions in instances:
        for row in gap_rows(positions, planners, seed=seed, link_model=link_model, method_names=method_names):
            records.append({"instance": instance_id, "n": int(np.asarray(positions).shape[0]), **row})
    return pd.DataFrame.from_records(records)


def summarise_gaps(frame) -> "Any":
    """Per planner: instances, share connected, median and worst ratio to the bound and gap to
    the best known plan (a pandas DataFrame)."""
    import pandas as pd

    if frame.empty:
        return pd.DataFrame()
    grouped = frame.groupby("planner")
    return pd.DataFrame(
        {
            "instances": grouped.size(),
            "connected_share": grouped["connected"].mean(),
            "median_J_s_m": grouped["J_s_m"].median(),
            "median_ratio_to_bound": grouped["ratio_to_bound"].median(),
            "worst_ratio_to_bound": grouped["ratio_to_bound"].max(),
            "median_gap_to_best": grouped["gap_to_best"].median(),
            "worst_gap_to_best": grouped["gap_to_best"].max(),
            "median_wall_time_s": grouped["wall_time_s"].median(),
        }
    ).reset_index()
