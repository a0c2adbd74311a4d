"""Figs. 11 and 17: every compared method after seeded one-off UEDs that break the CCN.

Each trial flies one method (under one label: CR-MGC under its four settings, the paper's other
five algorithms, our reference planners GCO and MST-SOCP, and the field's newer methods of
:data:`~validation.experiments.variants.FIELD_LABELS`) after one destruction of ``destroyed``
UAVs: quick 12 labels x 5 counts x 2 seeds, paper 14 x 19 x 100, of which DEMD runs the first 10
seeds only (:attr:`~validation.experiments.profiles.Sizes.oneoff_reps_by_label`: it trains a GCN
of width 512 per instance; 24,890 trials). The records give J_s in steps and metres (Fig. 11) and
the on-line time per step (Fig. 17). Of the quick profile's 42 CPU seconds (measured trial by
trial on a busy 2-core machine), ``crmgc-reference-code`` (up to 1000 on-line episodes at width
500) took 2.2 s a trial, ``crmgc`` and ``crmgc-meta`` 0.4 s, the others 0.06-0.3 s. Every label
runs every quick instance: the solver-benchmark view's profiles compare methods on the instances
all of them ran (:func:`reports.benchmark_figures.benchmark_instances`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from usnet_opt.campaign import Trial
from usnet_opt.params import DEFAULT_HORIZON_STEPS
from validation.experiments.base import Experiment, ExperimentRecord, ExperimentSpec, InstanceHashes
from validation.experiments.profiles import one_off_instance, sizes, swarm_parameters
from validation.experiments.variants import FIELD_LABELS, ONE_OFF_LABELS, REFERENCE_LABELS, labelled

__all__ = ["EXPERIMENT", "Record", "SPECS", "build_trials", "one_off_trial", "first_plan_facts"]


@dataclass(frozen=True)
class Record(ExperimentRecord):
    """One method after one one-off UED.

    Attributes
    ----------
    method : str
        The registered method.
    label : str
        The trial label (the method's name, or ``method-SETTING``).
    preset, initialisation : str or None
        A GCN planner's preset and how its network started ("meta", "random"); None for others.
    meta_store : str or None
        The meta store the label asked for (None: none asked for).
    destroyed : int
    horizon : int
        T of the run.
    healed : bool
        Whether the remaining UAVs formed one cluster within the horizon.
    steps_to_connect : int or None
        First step with one cluster; None when not healed.
    J_s_script : int
        J_s in steps in the published script's convention (steps to connect - 1; T when not healed).
    J_s_m : float or None
        J_s in metres: the largest displacement when the network reconnects (None when not healed).
    plan_connected, plan_J_s_m, fallback_used, gcn_connected, plan_time_s
        Facts of a planner's first plan (None for controllers).
    online_time_per_step_s : float
        Mean decision time over the disconnected steps (Fig. 17).
    first_decision_time_s, wall_time_s : float
    clusters_at_start : int
        Clusters right after the UED.
    lower_bound_m : float
        The best certified lower bound on the instance's optimal J_s [m]
        (:func:`solvers.bounds.best_lower_bound`), so that a report can rate each J_s against it.
    lower_bound_name : str
        Which bound gave it.
    instance : InstanceHashes
        The hashes of the instance the trial built (:class:`~validation.experiments.base.InstanceHashes`),
        which the report's manifest reads instead of rebuilding it.
    """

    schema_name = "one_off.Record"

    method: str
    label: str
    preset: str | None
    initialisation: str | None
    meta_store: str | None
    destroyed: int
    horizon: int
    healed: bool
    steps_to_connect: int | None
    J_s_script: int
    J_s_m: float | None
    plan_connected: bool | None
    plan_J_s_m: float | None
    fallback_used: bool | None
    gcn_connected: bool | None
    plan_time_s: float | None
    online_time_per_step_s: float
    first_decision_time_s: float
    wall_time_s: float
    clusters_at_start: int
    lower_bound_m: float
    lower_bound_name: str
    instance: InstanceHashes | None = None


SPECS = (
    ExperimentSpec("fig11", "Fig. 11 and Fig. 17", "J_s versus the number of destroyed UAVs; on-line time",
                   "CR-MGC's average self-healing time is below every other algorithm's at every destroyed count; "
                   "its on-line time is of the same magnitude as HERO, CEN and SIDR and far below CSDS and GCN-2017.",
                   # Version 3: labelled trials; CR-MGC also with the shipped meta initialisation,
                   # under the paper's settings and under the authors' code's. Version 4: the record
                   # names its horizon and meta store. Version 5: the instance's certified lower
                   # bound, for the performance profiles of the solver-benchmark view. Version 6:
                   # CR-MGC's on-line training of issue 30 (fused trainer, the default's shipped
                   # meta start, patience and bfloat16 hidden products) changes its plans. Version 7:
                   # MDSG-GC trains at width 128 and learning rate 1e-3 with structured propagation,
                   # DEMD diffuses its first layer once per plan (issue 30), so their plans change;
                   # the learned methods' area from the swarm leaves every other plan as it was.
                   # Version 8: the record stores the hashes of its instance, which the report's manifest reads.
                   # Version 9: issue 31's names (J_s_m, plan_J_s_m, lower_bound_m).
                   "validation.experiments.one_off:one_off_trial", Record, version="9"),
)


def build_trials(profile: str, methods: tuple[str, ...] | None = None) -> list[Trial]:
    """Every one-off label, GCO, MST-SOCP and the profile's field labels (or only ``methods``, labels of
    :func:`~validation.experiments.variants.check_method_labels`) at every destroyed count x
    repetition of the profile."""
    chosen = sizes(profile)
    trials = []
    for label in methods or (*ONE_OFF_LABELS, *REFERENCE_LABELS, *FIELD_LABELS[profile]):
        method, options = labelled(profile, label)
        for k in chosen.oneoff_counts:
            for rep in range(chosen.oneoff_reps_of(label)):
                parameters = {**swarm_parameters(), "method": method, "label": label, "options": options, "destroyed": k}
                trials.append(SPECS[0].trial(parameters, rep))
    return trials


def one_off_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Figs. 11 and 17: one method after one seeded one-off UED that breaks the CCN.

    Parameters
    ----------
    parameters : dict
        ``n_uavs``, ``swarm_seed``, ``method``, ``destroyed``, and optionally ``label`` (the
        method's name), ``options`` (constructor options) and ``horizon``
        (:data:`usnet_opt.params.DEFAULT_HORIZON_STEPS`).
    seed : int
        Draws the destruction and seeds the method.

    Returns
    -------
    dict
        A :class:`Record` as a dict.
    """
    from solvers.bounds import best_lower_bound
    from usnet_opt.methods.registry import get_method
    from usnet_opt.sim.simulator import simulate

    options = dict(parameters.get("options", {}))
    swarm, destroyed, remaining = one_off_instance(parameters, seed)
    # The bound of the gap study (same seed), so both experiments rate a plan alike.
    bound, bound_name = best_lower_bound(remaining, seed=seed)
    result = simulate(swarm, get_method(parameters["method"], **options), destroyed=destroyed, seed=seed,
                      horizon=int(parameters.get("horizon", DEFAULT_HORIZON_STEPS)))
    first_plan = first_plan_facts(result.method_info)
    return Record(
        instance=InstanceHashes.of(swarm, destroyed, remaining),
        method=str(parameters["method"]),
        label=str(parameters.get("label", parameters["method"])),
        preset=first_plan.get("preset"),
        initialisation=first_plan.get("initialisation"),
        meta_store=options.get("meta_store"),
        destroyed=int(parameters["destroyed"]),
        horizon=int(result.horizon),
        healed=bool(result.healed),
        steps_to_connect=result.steps_to_connect,
        J_s_script=int(result.script_js),
        J_s_m=result.J_s_m,
        plan_connected=first_plan.get("connected"),
        plan_J_s_m=first_plan.get("J_s_m"),
        fallback_used=first_plan.get("fallback_used"),
        gcn_connected=first_plan.get("gcn_connected"),
        plan_time_s=first_plan.get("wall_time_s"),
        online_time_per_step_s=float(result.online_time_per_step_s),
        first_decision_time_s=float(result.decision_time_s[0]) if result.decision_time_s.size else 0.0,
        wall_time_s=float(result.wall_time_s),
        clusters_at_start=int(result.clusters_per_step[0]),
        lower_bound_m=float(bound),
        lower_bound_name=str(bound_name),
    ).to_dict()


def first_plan_facts(method_info: dict[str, Any]) -> dict[str, Any]:
    """The facts of a planner's first plan in a run's ``method_info`` ({} for a controller).

    ``connected``, ``J_s_m`` and ``wall_time_s`` are the core's (every plan has
    them); ``preset``, ``initialisation``, ``fallback_used`` and ``gcn_connected`` are a GCN
    planner's own (None for other planners).
    """
    plans = method_info.get("plans") or []
    if not plans:
        return {}
    plan = plans[0]  # usnet_opt.methods.base.Plan.to_dict
    info = plan["info"]
    return {
        "connected": plan["connected"],
        "J_s_m": plan["J_s_m"],
        "wall_time_s": plan["wall_time_s"],
        **{name: info.get(name) for name in ("preset", "initialisation", "fallback_used", "gcn_connected")},
    }


#: The experiment's declaration: what the catalogue, the report and the manifest read of it.
EXPERIMENT = Experiment(
    SPECS,
    build_trials,
    order=50,
    instance_kind="one-off",
    figures=("reports.one_off_figures:FIGURE_11",),
    tables=("reports.result_tables:JS_TABLE", "reports.result_tables:JS_CENSORED_TABLE",
            "reports.result_tables:JS_METRE_TABLE"),
    compares_methods=True,
)
