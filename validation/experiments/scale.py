"""Ours (issue 13): the one-off repair path at 200 to 10,000 UAVs, its cost growth measured.

Each trial draws a seeded connected swarm of ``n_uavs`` UAVs at the paper's density (200 per
1000 x 1000 x 100 m, :func:`usnet_opt.swarm.paper_density_box`), destroys ``destroyed_fraction`` of
them uniformly at random (one-off UED), and times four stages of the path a user runs:

* **generate**: :func:`scale_instance` (:func:`usnet_opt.swarm.generate_connected_swarm` and the
  destruction's draw);
* **bound**: :func:`solvers.bounds.lower_bounds` (the MST bottleneck, projection, relay
  and star bounds);
* **plan**: the ``mst-socp`` planner through the method interface (its own bound, the tree SOCP on
  Clarabel and the core's re-check of the plan, as ``usnet-opt plan --method mst-socp``);
* **verify**: :func:`validation.check.check_plan` on the plan (connectivity re-checked, J_s, the
  certified bound and the gap, as ``usnet-opt check``);

and then runs the improvement heuristic (:func:`solvers.tree_socp.improved_tree_socp`) within its
time budget, recording the gap it reached and why it stopped. Times are wall seconds inside a
campaign worker, so they include whatever else the machine runs; ``benchmarks/bench_scale.py``
measures the same stages one by one in fresh processes, with their peak memory.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from usnet_opt.campaign import Trial
from usnet_opt.errors import InvalidParameterError, parameter_message
from validation.experiments.base import Experiment, ExperimentRecord, ExperimentSpec, InstanceHashes, ReportSection
from validation.experiments.profiles import check_profile

__all__ = ["EXPERIMENT", "Record", "SPECS", "SCALE_SIZES", "SCALE_FRACTIONS", "build_trials", "scale_trial", "scale_instance",
           "measure_one_off_at_scale"]

#: Swarm sizes of each profile (the paper stops at 200; the largest public peer reports 2,000).
SCALE_SIZES: dict[str, tuple[int, ...]] = {"quick": (200, 1000, 2000), "paper": (200, 1000, 2000, 5000, 10000)}

#: Destroyed shares of the swarm: half, and a sparse remnant of a tenth.
SCALE_FRACTIONS: tuple[float, ...] = (0.5, 0.9)

#: Seeds per (size, share) of each profile.
SCALE_REPETITIONS: dict[str, int] = {"quick": 1, "paper": 3}

#: The heuristic's budget in the trials: its default (:data:`solvers.tree_socp.DEFAULT_TIME_BUDGET_S`).
HEURISTIC_TIME_LIMIT_S = 10.0


@dataclass(frozen=True)
class Record(ExperimentRecord):
    """One swarm size and destroyed share: the one-off path's times and the plans' quality.

    Attributes
    ----------
    n_uavs, destroyed, remaining : int
        Swarm size, destroyed UAVs and the remnant the planners face.
    destroyed_fraction : float
    box_m : tuple of float
        The swarm's box (x, y, z) in metres.
    generate_s, bound_s, plan_s, verify_s : float
        Wall seconds of each stage (module doc).
    lower_bound_m : float
        The best certified lower bound on the optimal J_s.
    lower_bound_name : str
    plan_J_s_m : float
        J_s of the ``mst-socp`` plan.
    plan_connected : bool
        The core's re-check of that plan.
    plan_gap : float or None
        Its relative gap to the bound ((J_s - bound) / bound; None when not connected).
    verified_connected : bool
        What the plan check found.
    heuristic_s : float
        Wall seconds of the improvement heuristic.
    heuristic_time_limit_s : float
        Its budget.
    heuristic_J_s_m : float
    heuristic_gap : float
        The gap it reached and reports.
    heuristic_stopped_by : str
        "optimal", "no improvement", "max_rounds", "time_limit" or "already connected".
    heuristic_connected : bool
    instance : InstanceHashes
        The hashes of the instance the trial built (:class:`~validation.experiments.base.InstanceHashes`),
        which the report's manifest reads instead of rebuilding it.
    """

    schema_name = "scale.Record"

    n_uavs: int
    destroyed_fraction: float
    destroyed: int
    remaining: int
    box_m: tuple[float, ...]
    generate_s: float
    bound_s: float
    plan_s: float
    verify_s: float
    lower_bound_m: float
    lower_bound_name: str
    plan_J_s_m: float
    plan_connected: bool
    plan_gap: float | None
    verified_connected: bool
    heuristic_s: float
    heuristic_time_limit_s: float
    heuristic_J_s_m: float
    heuristic_gap: float
    heuristic_stopped_by: str
    heuristic_connected: bool
    instance: InstanceHashes | None = None


SPECS = (
    ExperimentSpec("scale", "Scale (ours)", "The one-off path from 200 UAVs to 2,000 (quick) or 10,000 (paper)",
                   "The paper stops at 200 UAVs; it makes no claim at larger sizes.",
                   # Version 2: the record stores the hashes of its instance, which the report's manifest reads.
                   "validation.experiments.scale:scale_trial", Record, version="2"),
)


def build_trials(profile: str) -> list[Trial]:
    """Every size of the profile (:data:`SCALE_SIZES`) x share (:data:`SCALE_FRACTIONS`) x seed."""
    check_profile(profile)
    return [
        SPECS[0].trial({"n_uavs": n, "destroyed_fraction": fraction, "heuristic_time_limit_s": HEURISTIC_TIME_LIMIT_S}, rep)
        for n in SCALE_SIZES[profile]
        for fraction in SCALE_FRACTIONS
        for rep in range(SCALE_REPETITIONS[profile])
    ]


def scale_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """The trial function: :func:`measure_one_off_at_scale` of ``parameters`` as a record dict."""
    return measure_one_off_at_scale(
        int(parameters["n_uavs"]),
        float(parameters["destroyed_fraction"]),
        seed=seed,
        heuristic_time_limit_s=float(parameters.get("heuristic_time_limit_s", HEURISTIC_TIME_LIMIT_S)),
    ).to_dict()


def scale_instance(n_uavs: int, destroyed_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The seeded instance of a trial: (swarm, destroyed indices, remaining positions).

    The swarm is :func:`usnet_opt.swarm.generate_connected_swarm` of ``n_uavs`` UAVs in
    :func:`usnet_opt.swarm.paper_density_box`, seeded by ``seed``; ``round(destroyed_fraction * n)``
    UAVs are destroyed uniformly (:func:`usnet_opt.sim.ued.destroy_random`, same seed).

    Raises
    ------
    InvalidParameterError
        If ``destroyed_fraction`` is not in (0, 1) or fewer than 2 UAVs would remain.
    """
    from usnet_opt.sim.ued import destroy_random
    from usnet_opt.swarm import generate_connected_swarm, paper_density_box

    owner = "scale_instance"
    if not 0.0 < destroyed_fraction < 1.0:
        raise InvalidParameterError(parameter_message("destroyed_fraction", owner, "a share in (0, 1)", destroyed_fraction))
    destroyed = int(round(destroyed_fraction * n_uavs))
    if n_uavs - destroyed < 2:
        raise InvalidParameterError(
            parameter_message("n_uavs", owner, f"a swarm that keeps at least 2 UAVs after destroying {destroyed_fraction:g} of it",
                              n_uavs)
        )
    swarm = generate_connected_swarm(n_uavs, seed=seed, box=paper_density_box(n_uavs))
    lost = destroy_random(n_uavs, destroyed, seed=seed)
    return swarm, lost, np.delete(swarm, lost, axis=0)


def measure_one_off_at_scale(
    n_uavs: int,
    destroyed_fraction: float,
    *,
    seed: int = 0,
    heuristic_time_limit_s: float = HEURISTIC_TIME_LIMIT_S,
) -> Record:
    """Time the one-off path on one seeded instance (module doc).

    Parameters
    ----------
    n_uavs : int
        Swarm size (>= 3).
    destroyed_fraction : float
        Share destroyed, in (0, 1); at least 2 UAVs must remain.
    seed : int
        Seeds the swarm, the destruction and the projection bound's directions.
    heuristic_time_limit_s : float
        The improvement heuristic's budget (> 0).

    Returns
    -------
    Record

    Examples
    --------
    >>> record = measure_one_off_at_scale(200, 0.5, seed=1, heuristic_time_limit_s=5)
    >>> record.remaining, record.plan_connected, record.verified_connected
    (100, True, True)
    >>> record.lower_bound_m <= record.heuristic_J_s_m <= record.plan_J_s_m + 1e-9
    True
    """
    from solvers.bounds import lower_bounds
    from solvers.tree_socp import improved_tree_socp
    from usnet_opt.methods.registry import get_method
    from usnet_opt.swarm import paper_density_box
    from validation.check import check_plan

    start = time.perf_counter()
    swarm, lost, remaining = scale_instance(n_uavs, destroyed_fraction, seed)
    generate_s = time.perf_counter() - start
    box = paper_density_box(n_uavs)

    start = time.perf_counter()
    bound = lower_bounds(remaining, seed=seed)
    bound_s = time.perf_counter() - start
    start = time.perf_counter()
    plan = get_method("mst-socp").plan(remaining, seed=seed)
    plan_s = time.perf_counter() - start
    start = time.perf_counter()
    check = check_plan(remaining, plan.targets, seed=seed)
    verify_s = time.perf_counter() - start
    heuristic = improved_tree_socp(remaining, lower_bound=bound.value, time_limit=heuristic_time_limit_s)
    return Record(
        instance=InstanceHashes.of(swarm, lost, remaining),
        n_uavs=n_uavs,
        destroyed_fraction=destroyed_fraction,
        destroyed=int(lost.size),
        remaining=int(remaining.shape[0]),
        box_m=tuple(float(side) for side in box),
        generate_s=generate_s,
        bound_s=bound_s,
        plan_s=plan_s,
        verify_s=verify_s,
        lower_bound_m=float(bound.value),
        lower_bound_name=str(bound.name),
        plan_J_s_m=float(plan.J_s_m),
        plan_connected=bool(plan.connected),
        plan_gap=check.gap,
        verified_connected=bool(check.connected),
        heuristic_s=float(heuristic.wall_time_s),
        heuristic_time_limit_s=float(heuristic_time_limit_s),
        heuristic_J_s_m=float(heuristic.J_s_m),
        heuristic_gap=float(heuristic.gap),
        # An already connected remnant is answered before any search: nothing stopped it.
        heuristic_stopped_by=str((heuristic.details.stopped_by or "already connected")),
        heuristic_connected=bool(heuristic.connected),
    )


#: The experiment's declaration: what the catalogue, the report and the manifest read of it.
EXPERIMENT = Experiment(
    SPECS,
    build_trials,
    order=90,
    instance_kind="scale",
    section=ReportSection("scale", "Scale: beyond the paper's 200 UAVs", "reports.scale_figures:scale_context",
                          "scale_section.html.j2", after="timings"),
)
