"""Hyper-parameter studies of Sec. V-A and V-B: the data of Figs. 6, 7 and 8.

* Fig. 6 (:func:`virtual_distance_study`): number of clusters of the virtual graph versus c,
  where d_v = 120 + c (d_min - 120): below c = 1 the VRG may still be split, at c = 1 it is
  connected (d_v = d_min, Algorithm 1).
* Fig. 7 (:func:`eta_study`): average k* and L_max of the GCO (``usnet_opt.gco.iterate_to_connected``)
  versus eta at epsilon = 1, under either reading of eq. (d_range) (``eta_reading``; the
  claims ledger's ``eta-reading`` entry runs both).
* Fig. 8 (:func:`epsilon_study`): the same versus epsilon at eta = 0.3.

Instances are one-off UEDs of seeded connected swarms whose remaining UAVs are disconnected
(:func:`one_off_instances`, using ``usnet_opt.sim.ued.destroy_breaking``). Results are
dataclasses of plain lists (``to_dict()`` is JSON-ready).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Sequence

import numpy as np

from usnet_opt._validation import check_int
from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.gco import GCOResult, iterate_to_connected
from usnet_opt.graph import DEFAULT_ETA_READING, check_eta_reading, min_virtual_distance, number_of_clusters
from usnet_opt.links import DEFAULT_LINK_MODEL, DistanceThreshold, LinkModel
from usnet_opt.swarm import generate_connected_swarm

__all__ = [
    "OneOffInstance",
    "one_off_instances",
    "VirtualDistanceStudy",
    "virtual_distance_study",
    "GCOStudy",
    "gco_sweep",
    "eta_study",
    "epsilon_study",
]


@dataclass(frozen=True)
class OneOffInstance:
    """Remaining positions after a one-off UED that disconnects the swarm."""

    destroyed: int
    repetition: int
    seed: int
    positions: np.ndarray


def one_off_instances(
    destroyed: Sequence[int],
    repetitions: int,
    *,
    n_uavs: int = 200,
    seed: int = 0,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
) -> list[OneOffInstance]:
    """Seeded one-off UEDs: for each count and repetition, a fresh connected swarm of ``n_uavs``
    (seed ``seed + 1000 * repetition + count``) minus a destruction that disconnects it.

    Raises
    ------
    DestructionNotFoundError
        When no disconnecting destruction of some count exists within the draw budget.
    """
    from usnet_opt.sim.ued import destroy_breaking

    repetitions = check_int(repetitions, "repetitions", "one_off_instances", minimum=1)
    out = []
    for count in destroyed:
        count = check_int(count, "destroyed", "one_off_instances", minimum=1)
        for rep in range(repetitions):
            instance_seed = int(seed) + 1000 * rep + count
            swarm = generate_connected_swarm(n_uavs, link_model=link_model, seed=instance_seed)
            gone = destroy_breaking(swarm, count, link_model=link_model, seed=instance_seed)
            keep = np.ones(n_uavs, dtype=bool)
            keep[gone] = False
            out.append(OneOffInstance(count, rep, instance_seed, swarm[keep]))
    return out


@dataclass
class VirtualDistanceStudy:
    """Fig. 6: clusters of the VRG with d_v = R + c (d_min - R).

    ``clusters_mean[i][j]`` is the mean over repetitions for ``destroyed[i]`` and ``c[j]``;
    ``clusters[i][j]`` lists the individual counts.
    """

    c: list[float]
    destroyed: list[int]
    repetitions: int
    link_range: float
    seed: int
    clusters_mean: list[list[float]] = field(default_factory=list)
    clusters: list[list[list[int]]] = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)


def virtual_distance_study(
    c_values: Sequence[float] = tuple(np.round(np.linspace(0.0, 1.0, 11), 2)),
    *,
    destroyed: Sequence[int] = (50, 100, 150),
    repetitions: int = 10,
    n_uavs: int = 200,
    link_range: float = 120.0,
    seed: int = 0,
) -> VirtualDistanceStudy:
    """Number of clusters of the virtual graph versus c, d_v = link_range + c (d_min - link_range) (Fig. 6)."""
    link_model = DistanceThreshold(link_range)
    instances = one_off_instances(destroyed, repetitions, n_uavs=n_uavs, seed=seed, link_model=link_model)
    study = VirtualDistanceStudy([float(c) for c in c_values], [int(k) for k in destroyed], repetitions, link_range, seed)
    for count in study.destroyed:
        rows = []
        for inst in (i for i in instances if i.destroyed == count):
            d_min = min_virtual_distance(inst.positions)
            rows.append([number_of_clusters(inst.positions, DistanceThreshold(link_range + c * (d_min - link_range)))
                         for c in study.c])
        per_c = [list(map(int, col)) for col in zip(*rows)]
        study.clusters.append(per_c)
        study.clusters_mean.append([float(np.mean(col)) for col in per_c])
    return study


@dataclass
class GCOStudy:
    """Figs. 7 / 8: GCO performance versus one hyper-parameter.

    ``k_star_mean[i][j]`` and ``L_max_mean[i][j]`` average the converged runs of ``destroyed[i]``
    at ``values[j]`` (None when none converged); ``converged_share`` is the fraction that did.
    """

    parameter: str
    values: list[float]
    fixed: dict
    destroyed: list[int]
    repetitions: int
    seed: int
    eta_reading: str = DEFAULT_ETA_READING
    k_star_mean: list[list[float | None]] = field(default_factory=list)
    L_max_mean: list[list[float | None]] = field(default_factory=list)
    converged_share: list[list[float]] = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)


def gco_sweep(
    positions: np.ndarray,
    etas: Sequence[float],
    epsilons: Sequence[float],
    *,
    max_iterations: int = 10_000,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    eta_reading: str = DEFAULT_ETA_READING,
) -> list[GCOResult]:
    """The GCO (Algorithm 2's iteration, eq. GCO) on one instance for each (eta, epsilon) pair.

    The loop behind Figs. 7 and 8: ``etas[j]`` goes with ``epsilons[j]``; each result carries
    k*, L_max and why the iteration stopped. ``eta_reading`` is the reading of eq. (d_range).
    """
    check_eta_reading(eta_reading, "gco_sweep")
    if len(etas) != len(epsilons):
        raise InvalidParameterError(
            parameter_message("epsilons", "gco_sweep", f"as many values as etas ({len(etas)})", f"{len(epsilons)} values")
        )
    return [
        iterate_to_connected(
            positions, eta=float(eta), epsilon=float(epsilon), max_iterations=max_iterations, link_model=link_model,
            eta_reading=eta_reading,  # type: ignore[arg-type]
        )
        for eta, epsilon in zip(etas, epsilons)
    ]


def _gco_study(parameter, values, fixed, destroyed, repetitions, n_uavs, seed, max_iterations, link_model, eta_reading) -> GCOStudy:
    check_eta_reading(eta_reading, f"{parameter}_study")
    instances = one_off_instances(destroyed, repetitions, n_uavs=n_uavs, seed=seed, link_model=link_model)
    study = GCOStudy(parameter, [float(v) for v in values], dict(fixed), [int(k) for k in destroyed], repetitions, seed, eta_reading)
    other = "epsilon" if parameter == "eta" else "eta"
    for count in study.destroyed:
        group = [i for i in instances if i.destroyed == count]
        swept = study.values
        held = [float(fixed[other])] * len(swept)
        etas, epsilons = (swept, held) if parameter == "eta" else (held, swept)
        sweeps = [
            gco_sweep(i.positions, etas, epsilons, max_iterations=max_iterations, link_model=link_model, eta_reading=eta_reading)
            for i in group
        ]
        k_row, l_row, share_row = [], [], []
        for j in range(len(swept)):
            runs = [sweep[j] for sweep in sweeps]
            ok = [r for r in runs if r.converged]
            k_row.append(float(np.mean([r.k_star for r in ok])) if ok else None)
            l_row.append(float(np.mean([r.L_max for r in ok])) if ok else None)
            share_row.append(len(ok) / len(runs))
        study.k_star_mean.append(k_row)
        study.L_max_mean.append(l_row)
        study.converged_share.append(share_row)
    return study


def eta_study(
    eta_values: Sequence[float] = tuple(np.round(np.linspace(0.0, 1.0, 11), 2)),
    *,
    epsilon: float = 1.0,
    destroyed: Sequence[int] = (50, 100, 150),
    repetitions: int = 10,
    n_uavs: int = 200,
    seed: int = 0,
    max_iterations: int = 10_000,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    eta_reading: str = DEFAULT_ETA_READING,
) -> GCOStudy:
    """Average k* and L_max versus eta at fixed epsilon (Fig. 7, epsilon = 1), under ``eta_reading``."""
    return _gco_study(
        "eta", eta_values, {"epsilon": epsilon}, destroyed, repetitions, n_uavs, seed, max_iterations, link_model, eta_reading
    )


def epsilon_study(
    epsilon_values: Sequence[float] = tuple(np.round(np.linspace(0.1, 1.0, 10), 2)),
    *,
    eta: float = 0.3,
    destroyed: Sequence[int] = (50, 100, 150),
    repetitions: int = 10,
    n_uavs: int = 200,
    seed: int = 0,
    max_iterations: int = 10_000,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    eta_reading: str = DEFAULT_ETA_READING,
) -> GCOStudy:
    """Average k* and L_max versus epsilon at fixed eta (Fig. 8, eta = 0.3), under ``eta_reading``."""
    return _gco_study(
        "epsilon", epsilon_values, {"eta": eta}, destroyed, repetitions, n_uavs, seed, max_iterations, link_model, eta_reading
    )
