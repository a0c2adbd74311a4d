"""Figs. 13-16: the compared methods under general UEDs, with global information or monitoring.

Each trial runs one method (CR-MGCM / CR-MGCM_glob under three settings, the paper's other
algorithms) through one shipped general-UED scenario, with global information or the monitoring
mechanism: quick 1 scenario (general-01, the paper's Figs. 13-14) x 2 x 8, paper 10 x 2 x 8. On
general-01 (CPU seconds on one core of a loaded 2-core machine) CR-MGCM under the toolkit's
default takes 8 s with monitoring and 6 s with global information, under the paper's settings
2 s and 1 s, and the published variant, planning with the ``reference-code`` preset, 9 s and
10 s: CR-MGCM replans at each destruction (11 plans with monitoring). The records hold the cluster trace
(Figs. 13-14), J_c (Figs. 15-16), the on-line time (Fig. 17) and the destruction events as
applied, so a figure marks them from the record alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from usnet_opt.campaign import Trial
from validation.experiments.base import Experiment, ExperimentRecord, ExperimentSpec, InstanceHashes
from validation.experiments.profiles import destroyed_sha256, initial_swarm, sizes, swarm_parameters
from validation.experiments.variants import CRMGCM_SETTINGS, GENERAL_METHODS, METHOD_VARIANTS, labelled

__all__ = ["EXPERIMENT", "JC_RATIO_TOLERANCE", "PAPER_JC_RATIO", "Record", "SPECS", "build_trials", "close_to_paper_ratio",
           "general_ued_trial", "jc_ratio"]


@dataclass(frozen=True)
class Record(ExperimentRecord):
    """One method through one general UED.

    Attributes
    ----------
    method : str
        The registered method.
    label : str
        The trial label.
    variant : str
        CR-MGCM's variant ("paper", "published"; "paper" for other methods).
    preset : str or None
        CR-MGCM's planner preset; None for methods without one.
    scenario : str
    information : {"global", "monitoring"}
    horizon : int
        T of the run.
    events : tuple of (step, destroyed)
        The destructions as applied: each step with the number of UAVs it destroyed.
    destroyed_sha256 : str
        The sha256 of every UAV the events destroyed
        (:func:`validation.experiments.profiles.destroyed_sha256`), for the report's manifest.
    J_c : float
        Connected time-step ratio (J_c^G with global information).
    steps_connected, longest_disconnected_stretch : int
    clusters : tuple of int
        Clusters per time step, t = 0..T.
    online_time_per_step_s, wall_time_s : float
    method_info : dict
        Method-specific facts of the run (replans, planner runs, ...), without the plans.
    instance : InstanceHashes
        The hashes of the instance the trial built (:class:`~validation.experiments.base.InstanceHashes`),
        which the report's manifest reads instead of rebuilding it.
    """

    schema_name = "general_ued.Record"

    method: str
    label: str
    variant: str
    preset: str | None
    scenario: str
    information: str
    horizon: int
    events: tuple[tuple[int, int], ...]
    destroyed_sha256: str
    J_c: float
    steps_connected: int
    longest_disconnected_stretch: int
    clusters: tuple[int, ...]
    online_time_per_step_s: float
    wall_time_s: float
    method_info: dict[str, Any]
    instance: InstanceHashes | None = None


SPECS = (
    ExperimentSpec("fig15_16", "Figs. 13-16", "General UEDs: clusters versus time and J_c",
                   "CR-MGCM_glob and CR-MGCM reconnect fastest; their average J_c^G and J_c are the largest and "
                   "J_c / J_c^G = 0.311 / 0.317 = 98.11%.",
                   # Version 3: CR-MGCM under the paper's settings; the published variant plans
                   # with the authors' code's GCN settings. Version 4: the record holds the
                   # destruction events as applied and the horizon. Version 5: the sha256 of the
                   # destroyed UAVs. Version 6: CR-MGCM's planner is issue 30's CR-MGC (fused
                   # trainer, the default's shipped meta start, patience, bfloat16); the plan reuse
                   # of unchanged views leaves the N = 200 runs as they are (checked run by run).
                   # Version 7: the record stores the hashes of its instance, which the report's manifest reads.
                   "validation.experiments.general_ued:general_ued_trial", Record, version="7"),
)


#: The labels of the paper's comparison: every CR-MGCM setting, CR-MGCM_glob's, then the others.
_DEFAULT_LABELS = tuple(
    label
    for method in GENERAL_METHODS
    for label in (
        [name if s == "default" else f"{name}-{s}" for name in ("crmgcm", "crmgcm-glob") for s in CRMGCM_SETTINGS]
        if method == "crmgcm"
        else [method]
    )
)


def build_trials(profile: str, methods: tuple[str, ...] | None = None) -> list[Trial]:
    """Every scenario of the profile x information x label: CR-MGCM under each setting with
    monitoring, CR-MGCM_glob under each with global information, every other method of the
    paper's comparison (or of ``methods``) under both."""
    trials = []
    for scenario in sizes(profile).scenarios:
        for information in ("global", "monitoring"):
            for label in methods or _DEFAULT_LABELS:
                method, options = labelled(profile, label)
                if (method == "crmgcm" and information == "global") or (method == "crmgcm-glob" and information == "monitoring"):
                    continue  # each is defined for its own information model
                parameters = {**swarm_parameters(), "method": method, "label": label, "options": options,
                              "scenario": scenario, "information": information}
                variant = METHOD_VARIANTS.get(label)
                if variant is not None and variant.monitoring_options and information == "monitoring":
                    parameters["monitoring_options"] = dict(variant.monitoring_options)
                trials.append(SPECS[0].trial(parameters, 0))
    return trials


def general_ued_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Figs. 13-16: one method under one general-UED scenario; J_c and the cluster trace.

    Parameters
    ----------
    parameters : dict
        ``n_uavs``, ``swarm_seed``, ``method``, ``scenario`` (a shipped scenario's name), and
        optionally ``label``, ``options``, ``information`` ("global"), ``monitoring_options``
        and ``horizon`` (the scenario's).
    seed : int
        Seeds the events' random choices and the method.

    Returns
    -------
    dict
        A :class:`Record` as a dict.
    """
    from usnet_opt.methods.registry import get_method
    from usnet_opt.sim.simulator import simulate
    from usnet_opt.sim.ued import scenario_by_name

    options = dict(parameters.get("options", {}))
    scenario = scenario_by_name(parameters["scenario"])
    horizon = parameters.get("horizon")
    swarm = initial_swarm(parameters)
    result = simulate(
        swarm,
        get_method(parameters["method"], **options),
        scenario=scenario,
        seed=seed,
        horizon=None if horizon is None else int(horizon),
        information=parameters.get("information", "global"),
        monitoring_options=parameters.get("monitoring_options"),
    )
    method = str(parameters["method"])
    lost = [int(i) for _, indices in result.events for i in indices]
    return Record(
        instance=InstanceHashes.of(swarm, lost, swarm),
        method=method,
        label=str(parameters.get("label", method)),
        variant=str(options.get("variant", "paper")),
        # CR-MGCM's planner preset (the method's own default when it names none).
        preset=str(options.get("preset", "fair")) if method.startswith("crmgcm") else None,
        scenario=scenario.name,
        information=str(result.information),
        horizon=int(result.horizon),
        events=tuple((int(step), len(indices)) for step, indices in result.events),
        destroyed_sha256=destroyed_sha256(lost),
        J_c=float(result.J_c),
        steps_connected=int(result.steps_connected),
        longest_disconnected_stretch=int(result.longest_disconnected_stretch),
        clusters=tuple(int(c) for c in result.clusters_per_step),
        online_time_per_step_s=float(result.online_time_per_step_s),
        wall_time_s=float(result.wall_time_s),
        method_info={k: v for k, v in result.method_info.items() if k != "plans"},
    ).to_dict()


#: The experiment's declaration: what the catalogue, the report and the manifest read of it.
EXPERIMENT = Experiment(
    SPECS,
    build_trials,
    order=70,
    instance_kind="general",
    figures=("reports.general_figures:FIGURE_13_14", "reports.general_figures:FIGURE_15_16",
             "reports.timing_figures:FIGURE_17"),
    tables=("reports.result_tables:JC_TABLE", "reports.result_tables:RECONNECT_TABLE"),
    compares_methods=True,
)


#: The paper's J_c(CR-MGCM) / J_c^G(CR-MGCM_glob), Sec. V-E: 0.311 / 0.317.
PAPER_JC_RATIO = 0.311 / 0.317
#: How far a measured ratio may be from :data:`PAPER_JC_RATIO` and still reproduce it.
JC_RATIO_TOLERANCE = 0.05


def jc_ratio(monitored: Sequence[float], global_: Sequence[float]) -> float | None:
    """J_c of CR-MGCM over J_c^G of CR-MGCM_glob: the ratio of their means over the same scenarios.

    The ledger's jc-ratio-98 passes its one scenario; Figs. 15-16 pass every stored scenario.
    The paper's 98.11% is a ratio of means (0.311 / 0.317), hence not a mean of ratios here.

    Parameters
    ----------
    monitored : sequence of float
        J_c of CR-MGCM (monitoring mechanism), one per scenario.
    global_ : sequence of float
        J_c^G of CR-MGCM_glob (global information), one per scenario.

    Returns
    -------
    float or None
        None when either is empty or the mean J_c^G is 0 (the ratio is undefined).

    Examples
    --------
    >>> jc_ratio([0.311], [0.317]) == PAPER_JC_RATIO
    True
    >>> jc_ratio([0.1, 0.3], [0.0, 0.0]) is None
    True
    """
    if not len(monitored) or not len(global_):
        return None
    denominator = float(np.mean(global_))
    return float(np.mean(monitored)) / denominator if denominator > 0 else None


def close_to_paper_ratio(ratio: float | None) -> bool:
    """Whether a ratio of :func:`jc_ratio` is within :data:`JC_RATIO_TOLERANCE` of the paper's."""
    return ratio is not None and abs(ratio - PAPER_JC_RATIO) <= JC_RATIO_TOLERANCE
