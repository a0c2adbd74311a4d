"""The optimality-gap study (ours): every planner against certified bounds and the best known plan.

The paper claims CR-MGC minimises J_s (problem P1) but reports no optimality gap. Each trial
plans one seeded one-off UED with CEN, GCO, CR-MGC under its four settings, GCN-2017, MST-SOCP
and the MISOCP, and rates each plan against the best certified lower bound
(:func:`validation.gaps.gap_rows`): quick 3 counts x 1 seed (10-20 RUAVs), paper 5 x 10.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from usnet_opt.campaign import Trial
from validation.experiments.base import Experiment, ExperimentRecord, ExperimentSpec, InstanceHashes
from validation.experiments.profiles import one_off_instance, sizes, swarm_parameters
from validation.experiments.variants import CRMGC_LABELS, FIELD_LABELS, options_by_label

__all__ = ["EXPERIMENT", "GapRow", "Record", "SPECS", "build_trials", "optimality_gap_trial"]


@dataclass(frozen=True)
class GapRow(ExperimentRecord):
    """One planner on one instance.

    Attributes
    ----------
    planner : str
        The planner's label.
    J_s_m : float or None
        The plan's largest displacement [m] (None when the planner raised).
    connected : bool
    wall_time_s : float or None
    status : str or None
        A solver's status ("optimal", "time_limit", ...; "error" when the planner raised).
    solver_lower_bound_m : float or None
        A solver's own proven bound.
    lower_bound_m : float
        The best certified lower bound on the instance's optimal J_s.
    lower_bound_name : str
        Which bound (or which part of which solver) gave it.
    best_known_m : float or None
        The best connected plan's J_s over the planners.
    best_known_by : str or None
    ratio_to_bound : float or None
        J_s / lower bound, for connected plans.
    gap_to_best : float or None
        (J_s - best known) / best known, for connected plans.
    fallback_used : bool or None
        Whether a GCN planner fell back to its repair.
    error : str or None
        The error of a planner that raised.
    time_limit_s : float or None
        The planner's time limit [s] (None: it has none), at which a benchmark scores a run
        that timed out.
    trace : tuple of (elapsed_s, incumbent_m, bound_m), or None
        An anytime solver's record of its best plan's J_s and proven bound over time (the
        MISOCP's ``info["trace"]``, see :mod:`solvers.misocp.solve`); None for other planners.
    """

    schema_name = "gap_study.GapRow"

    planner: str
    J_s_m: float | None
    connected: bool
    wall_time_s: float | None
    status: str | None
    solver_lower_bound_m: float | None
    lower_bound_m: float
    lower_bound_name: str
    best_known_m: float | None
    best_known_by: str | None
    ratio_to_bound: float | None
    gap_to_best: float | None
    fallback_used: bool | None
    error: str | None
    time_limit_s: float | None
    trace: tuple[tuple[float, float, float], ...] | None


@dataclass(frozen=True)
class Record(ExperimentRecord):
    """One instance of the gap study.

    Attributes
    ----------
    destroyed, n_remaining : int
    rows : tuple of GapRow
        One row per planner, in the order planned.
    time_s : float
    instance : InstanceHashes
        The hashes of the instance the trial built (:class:`~validation.experiments.base.InstanceHashes`),
        which the report's manifest reads instead of rebuilding it.
    """

    schema_name = "gap_study.Record"

    destroyed: int
    n_remaining: int
    rows: tuple[GapRow, ...]
    time_s: float
    instance: InstanceHashes | None = None


SPECS = (
    ExperimentSpec("gaps", "(ours)", "Optimality gaps against certified bounds and the best known plan",
                   "The paper claims CR-MGC minimises J_s (problem P1); it reports no optimality gap.",
                   # Version 3: the MISOCP planner runs the tree search too, and rows name the
                   # part of the solver that proved the bound. Version 4: CR-MGC under every
                   # setting of Fig. 11. Version 5: rows of one schema (GapRow). Version 6: rows
                   # carry the time limit and the MISOCP's anytime trace. Version 7: controllers fly
                   # with the destruction known (the field's methods steer by the destroyed UAVs).
                   # Version 8: the MISOCP runs randomized merges and a proof round when its tree
                   # search stalls (issue 12), so its plans and bounds change. Version 9: SCIP's
                   # MPEC heuristic is off and SCIP's process reports its bounds to the search.
                   # Version 10: CR-MGC's on-line training of issue 30 changes its plans.
                   # Version 11: MDSG-GC trains at width 128 and learning rate 1e-3, DEMD diffuses
                   # its first layer once per plan (issue 30): the paper profile's rows of the two change.
                   # Version 12: the record stores the hashes of its instance, which the report's manifest reads.
                   # Version 13: issue 31's names (J_s_m, plan_J_s_m, lower_bound_m).
                   "validation.experiments.gap_study:optimality_gap_trial", Record, version="13"),
)


def build_trials(profile: str, methods: tuple[str, ...] | None = None) -> list[Trial]:
    """Every destroyed count x repetition of the profile's gap study; with ``methods``, those
    labels only, beside the MISOCP, whose proven bound certifies every gap."""
    chosen = sizes(profile)
    default = ("cen", "gco", *CRMGC_LABELS, "gcn2017", "mst-socp", *FIELD_LABELS[profile])
    planners, names = options_by_label(profile, methods or default)
    planners["misocp"] = {**planners.get("misocp", {}), "time_limit": chosen.misocp_time_limit}
    return [
        SPECS[0].trial({**swarm_parameters(), "destroyed": k, "planners": planners, "method_names": names}, rep)
        for k in chosen.gap_counts
        for rep in range(chosen.gap_reps)
    ]


def optimality_gap_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Every planner on one instance against the certified bound and the best known plan.

    Parameters
    ----------
    parameters : dict
        ``n_uavs``, ``swarm_seed``, ``destroyed``, ``planners`` (options by label) and
        optionally ``method_names`` (the registered method of each label that is not one).
    seed : int
        Draws the destruction and seeds the planners.

    Returns
    -------
    dict
        A :class:`Record` as a dict; each row's ``planner`` is the label.
    """
    from validation.gaps import gap_rows

    swarm, destroyed, remaining = one_off_instance(parameters, seed)
    start = time.perf_counter()
    rows = gap_rows(remaining, parameters["planners"], seed=seed, method_names=parameters.get("method_names"),
                    destroyed_positions=swarm[destroyed])
    return Record(
        instance=InstanceHashes.of(swarm, destroyed, remaining),
        destroyed=int(parameters["destroyed"]),
        n_remaining=int(remaining.shape[0]),
        rows=tuple(_row(row) for row in rows),
        time_s=time.perf_counter() - start,
    ).to_dict()


def _row(row: dict[str, Any]) -> GapRow:
    # Indexing (not .get) for what every row has, so a renamed field of gap_rows fails here.
    return GapRow(
        planner=str(row["planner"]),
        J_s_m=row["J_s_m"],
        connected=bool(row["connected"]),
        wall_time_s=row["wall_time_s"],
        status=row["status"],
        solver_lower_bound_m=row["solver_lower_bound_m"],
        lower_bound_m=float(row["lower_bound_m"]),
        lower_bound_name=str(row["lower_bound_name"]),
        best_known_m=row["best_known_m"],
        best_known_by=row["best_known_by"],
        ratio_to_bound=row["ratio_to_bound"],
        gap_to_best=row["gap_to_best"],
        fallback_used=row.get("fallback_used"),
        error=row.get("error"),
        time_limit_s=row.get("time_limit_s"),
        trace=None if row.get("trace") is None else tuple(tuple(float(v) for v in event) for event in row["trace"]),
    )


#: The experiment's declaration: what the catalogue, the report and the manifest read of it.
EXPERIMENT = Experiment(
    SPECS,
    build_trials,
    order=80,
    instance_kind="one-off",
    figures=("reports.gap_figures:FIGURE_GAPS",),
    compares_methods=True,
    items=("rows", "planner"),
)
