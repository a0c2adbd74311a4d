"""Fig. 12: one destruction of 100 UAVs, seen four ways.

One trial: the RUAV clusters after the UED, the GCO's iterates gathering them, the planned
straight flights of one method (CR-MGC) and the clusters per time step of every one-off method
(CR-MGC under its four settings, the paper's other algorithms and GCO).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from usnet_opt.campaign import Trial
from usnet_opt.params import DEFAULT_HORIZON_STEPS
from validation.experiments.base import Experiment, ExperimentRecord, ExperimentSpec, InstanceHashes
from validation.experiments.one_off import first_plan_facts
from validation.experiments.profiles import one_off_instance, swarm_parameters
from validation.experiments.variants import ONE_OFF_LABELS, options_by_label

__all__ = ["EXPERIMENT", "Record", "Trace", "SPECS", "build_trials", "single_destruction_trial"]


@dataclass(frozen=True)
class Trace(ExperimentRecord):
    """One method's run after the destruction.

    Attributes
    ----------
    method : str
        The registered method of the label.
    clusters : tuple of int
        Clusters per time step, t = 0..T.
    steps_to_connect : int or None
    J_s_m : float or None
    initialisation : str or None
        How a GCN planner's network started.
    """

    schema_name = "single_destruction.Trace"

    method: str
    clusters: tuple[int, ...]
    steps_to_connect: int | None
    J_s_m: float | None
    initialisation: str | None


@dataclass(frozen=True)
class Record(ExperimentRecord):
    """The Fig. 12 trial.

    Attributes
    ----------
    remaining : tuple of (x, y, z)
        The RUAVs' positions after the UED.
    labels : tuple of int
        Each RUAV's cluster.
    clusters_at_start : int
    gco_frames : tuple of int
        The GCO iterations kept.
    gco_positions : tuple
        The RUAVs' positions at each kept iteration.
    gco_k_star : int or None
    trajectory_method : str
        The label whose planned flights are drawn.
    targets : tuple of (x, y, z) or None
        Its targets (None when it made no plan).
    traces : dict of str to Trace
        Every method's run, by label.
    instance : InstanceHashes
        The hashes of the instance the trial built (:class:`~validation.experiments.base.InstanceHashes`),
        which the report's manifest reads instead of rebuilding it.
    """

    schema_name = "single_destruction.Record"

    remaining: tuple[tuple[float, float, float], ...]
    labels: tuple[int, ...]
    clusters_at_start: int
    gco_frames: tuple[int, ...]
    gco_positions: tuple[tuple[tuple[float, float, float], ...], ...]
    gco_k_star: int | None
    trajectory_method: str
    targets: tuple[tuple[float, float, float], ...] | None
    traces: dict[str, Trace]
    instance: InstanceHashes | None = None


SPECS = (
    ExperimentSpec("fig12", "Fig. 12", "One destruction of 100 UAVs",
                   "11 clusters after the UED; the GCO gathers the RUAVs; CR-MGC's largest displacement is 170 m and "
                   "it connects first.",
                   # Version 3: methods keyed by label, with the CR-MGC variants of Fig. 11.
                   # Version 4: CR-MGC's on-line training of issue 30 changes its plans.
                   # Version 5: the record stores the hashes of its instance, which the report's manifest reads.
                   # Version 6: issue 31's names (J_s_m, plan_J_s_m, lower_bound_m).
                   "validation.experiments.single_destruction:single_destruction_trial", Record, version="6"),
)


def build_trials(profile: str, methods: tuple[str, ...] | None = None) -> list[Trial]:
    """The one trial: 100 destroyed, every one-off label and GCO (or only ``methods``), the
    flights of CR-MGC (or of the first of ``methods``) drawn."""
    labels = methods or (*ONE_OFF_LABELS, "gco")
    options, names = options_by_label(profile, labels)
    flown = "crmgc" if "crmgc" in labels else labels[0]
    parameters = {**swarm_parameters(), "destroyed": 100, "methods": options, "method_names": names, "trajectory_method": flown}
    return [SPECS[0].trial(parameters, 0)]


def single_destruction_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Fig. 12: the clusters, the GCO iterates, one method's flights and every method's clusters.

    Parameters
    ----------
    parameters : dict
        ``n_uavs``, ``swarm_seed``, ``destroyed``, ``methods`` (constructor options by label),
        and optionally ``method_names`` (the registered method of each label that is not one),
        ``trajectory_method`` ("crmgc"), ``eta`` (0.3), ``epsilon`` (1), ``max_gco_frames`` (6)
        and ``horizon``.
    seed : int
        Draws the destruction and seeds the methods.

    Returns
    -------
    dict
        A :class:`Record` as a dict.
    """
    from usnet_opt.gco import iterate_to_connected
    from usnet_opt.graph import cluster_labels
    from usnet_opt.methods.registry import get_method
    from usnet_opt.sim.simulator import simulate

    swarm, destroyed, remaining = one_off_instance(parameters, seed)
    count, labels = cluster_labels(remaining)
    gco = iterate_to_connected(remaining, eta=float(parameters.get("eta", 0.3)), epsilon=float(parameters.get("epsilon", 1.0)),
                               record_trajectory=True)
    keep = min(gco.trajectory.shape[0], int(parameters.get("max_gco_frames", 6)))
    frames = np.unique(np.linspace(0, gco.trajectory.shape[0] - 1, keep).round().astype(int))
    shown = str(parameters.get("trajectory_method", "crmgc"))
    horizon = int(parameters.get("horizon", DEFAULT_HORIZON_STEPS))
    names = parameters.get("method_names", {})
    traces: dict[str, Trace] = {}
    targets = None
    for label, options in parameters["methods"].items():
        name = names.get(label, label)
        result = simulate(swarm, get_method(name, **options), destroyed=destroyed, seed=seed, horizon=horizon)
        first_plan = first_plan_facts(result.method_info)
        traces[label] = Trace(
            method=name,
            clusters=tuple(int(c) for c in result.clusters_per_step),
            steps_to_connect=result.steps_to_connect,
            J_s_m=result.J_s_m,
            initialisation=first_plan.get("initialisation"),
        )
        if label == shown and first_plan:
            targets = get_method(name, **options).plan(remaining, seed=seed).targets
    return Record(
        instance=InstanceHashes.of(swarm, destroyed, remaining),
        remaining=_points(remaining),
        labels=tuple(int(v) for v in labels),
        clusters_at_start=int(count),
        gco_frames=tuple(int(f) for f in frames),
        gco_positions=tuple(_points(gco.trajectory[f]) for f in frames),
        gco_k_star=gco.k_star,
        trajectory_method=shown,
        targets=None if targets is None else _points(np.asarray(targets)),
        traces=traces,
    ).to_dict()


def _points(positions: np.ndarray) -> tuple[tuple[float, float, float], ...]:
    # Millimetres are plenty for a drawing, and keep the stored record small.
    return tuple((float(x), float(y), float(z)) for x, y, z in np.asarray(positions, dtype=float).round(3))


#: The experiment's declaration: what the catalogue, the report and the manifest read of it.
EXPERIMENT = Experiment(
    SPECS,
    build_trials,
    order=60,
    instance_kind="one-off",
    figures=("reports.single_destruction_figures:FIGURE_12",),
    compares_methods=True,
    items=("traces", "label"),
)
