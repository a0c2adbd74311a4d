"""Fig. 6: clusters of the virtual RUAV graph (VRG) versus c.

After a seeded one-off UED, the VRG links two RUAVs within d_v = 120 + c (d_min - 120), d_min
from Algorithm 1; the paper's claim is that it has more than one cluster for c < 1 and forms a
CCN exactly at c = 1. Each trial counts the clusters on a grid of c for one destroyed count and
seed: quick 4 counts x 3 seeds, paper 4 x 100.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from usnet_opt.campaign import Trial
from validation.experiments.base import Experiment, ExperimentRecord, ExperimentSpec, InstanceHashes
from validation.experiments.profiles import one_off_instance, sizes, swarm_parameters

__all__ = ["EXPERIMENT", "Record", "SPECS", "build_trials", "virtual_clusters_trial"]


@dataclass(frozen=True)
class Record(ExperimentRecord):
    """One Fig. 6 trial.

    Attributes
    ----------
    destroyed : int
        UAVs destroyed by the one-off UED.
    n_remaining : int
    c_values : tuple of float
        The grid of c.
    clusters : tuple of int
        Clusters of the VRG at each c.
    d_min_m : float
        d_min of Algorithm 1 [m].
    instance : InstanceHashes
        The hashes of the instance the trial built (:class:`~validation.experiments.base.InstanceHashes`),
        which the report's manifest reads instead of rebuilding it.
    """

    schema_name = "virtual_clusters.Record"

    destroyed: int
    n_remaining: int
    c_values: tuple[float, ...]
    clusters: tuple[int, ...]
    d_min_m: float
    instance: InstanceHashes | None = None


SPECS = (
    ExperimentSpec("fig6", "Fig. 6", "Clusters of the virtual graph versus c",
                   "The VRG has more than one cluster for c < 1 and forms a CCN exactly at c = 1 (d_v = d_min).",
                   # Version 3: the record names its destroyed count.
                   # Version 4: the record stores the hashes of its instance, which the report's manifest reads.
                   "validation.experiments.virtual_clusters:virtual_clusters_trial", Record, version="4"),
)


def build_trials(profile: str) -> list[Trial]:
    """Every destroyed count x repetition of the profile, on the grid c = 0, 0.1, ..., 1.5."""
    chosen = sizes(profile)
    grid = [round(0.1 * i, 2) for i in range(0, 16)]
    return [
        SPECS[0].trial({**swarm_parameters(), "destroyed": k, "c_values": grid}, rep)
        for k in chosen.hyper_counts
        for rep in range(chosen.hyper_reps)
    ]


def virtual_clusters_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Fig. 6: clusters of the VRG with d_v = 120 + c (d_min - 120), for each c of the grid.

    Parameters
    ----------
    parameters : dict
        ``n_uavs``, ``swarm_seed``, ``destroyed``, ``c_values`` and optionally ``link_range``
        (120 m).
    seed : int
        Draws the destruction.

    Returns
    -------
    dict
        A :class:`Record` as a dict.
    """
    from usnet_opt.graph import min_virtual_distance, number_of_clusters
    from usnet_opt.links import DistanceThreshold
    from usnet_opt.params import PAPER_LINK_RANGE_M

    swarm, lost, remaining = one_off_instance(parameters, seed)
    d_min = min_virtual_distance(remaining)
    link_range = float(parameters.get("link_range", PAPER_LINK_RANGE_M))
    clusters = []
    for c in parameters["c_values"]:
        d_v = link_range + float(c) * (d_min - link_range)
        clusters.append(int(number_of_clusters(remaining, DistanceThreshold(max(d_v, 1e-9)))))
    return Record(
        instance=InstanceHashes.of(swarm, lost, remaining),
        destroyed=int(parameters["destroyed"]),
        n_remaining=int(len(remaining)),
        c_values=tuple(float(c) for c in parameters["c_values"]),
        clusters=tuple(clusters),
        d_min_m=float(d_min),
    ).to_dict()


#: The experiment's declaration: what the catalogue, the report and the manifest read of it.
EXPERIMENT = Experiment(
    SPECS,
    build_trials,
    order=10,
    instance_kind="one-off",
    figures=("reports.gco_figures:FIGURE_6",),
)
