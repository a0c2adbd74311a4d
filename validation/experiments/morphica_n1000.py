"""Against MORPHICA's N = 1,000 table: the field's benchmark, its methods and the physical limit (issue 28).

Two experiments on the instance set ``morphica-n1000`` (:mod:`usnet_opt.sim.morphica_instances`:
the ML-DAGL 1,000-UAV swarm in 2,250 x 2,250 x 100 m, 3-D, range 120 m, 1 m per step, 1,800
steps, the first 50 disconnecting draws of each D = 50, 100, ..., 950):

* ``morphica``: one method (under one label) flown on one case. The record keeps the step in
  the benchmark's convention (:func:`~usnet_opt.sim.morphica_instances.benchmark_step`: the loop
  index of ``Swarm.solve()``, the toolkit's ``steps_to_connect - 1``, censored at 1,799), the
  healing flag for the censored statistics, J_s in metres, and MORPHICA's published numbers of
  the label's method at that D, so that the report compares them from the store alone;
* ``limits``: the physical limit of the case (:func:`solvers.limits.certified_limit`): the
  certified lower bound L and the certified plan U of problem P1, their gap, and the bracket they
  give on the best possible recovery step (no method is connected before ``ceil(L / v)`` moves;
  flying straight to the plan connects by ``ceil(U / v)``), then the plan flown straight in the
  simulator, whose step must fall inside the bracket.

Labels: ``morphica``, ``ml-dagl``, ``cen``, ``hero``, ``sidr``, ``crmgc`` (the toolkit's
default) and ``crmgc-paper`` (the paper's settings), ``demd`` (:data:`LABELS`); methods that
read an area get the benchmark's, and CEN and HERO the benchmark's rules (:func:`benchmark_options`). The ``paper``
profile runs every case for every label (19 x 50 x 8 method trials and 950 limits); ``quick``
runs one case at two destroyed counts for the methods whose runs take seconds.

Each record stores its instance's hashes (the swarm, the remaining positions and the destroyed
set, :mod:`usnet_opt.hashing`), so the manifest reads them from the store.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from usnet_opt.campaign import Trial
from validation.experiments.base import Experiment, ExperimentRecord, ExperimentSpec, ReportSection
from validation.experiments.profiles import check_profile
from validation.experiments.variants import labelled

__all__ = ["EXPERIMENT", 
    "INSTANCE_SET",
    "LABELS",
    "BENCHMARK_VARIANTS",
    "PUBLISHED_NAMES",
    "Record",
    "LimitRecord",
    "SPECS",
    "benchmark_options",
    "build_trials",
    "method_trial",
    "limit_trial",
]

#: The instance set both experiments run on.
INSTANCE_SET = "morphica-n1000"

#: The published table's name of each label's method (None: the table has no such row).
PUBLISHED_NAMES: dict[str, str | None] = {
    "morphica": "MORPHICA",
    "ml-dagl": "ML-DAGL",
    "demd": "DEMD",
    "cen": "CEN",
    "crmgc": "CR-MGC",
    "crmgc-paper": "CR-MGC",
    "hero": "HERO",
    "sidr": "SIDR",
}
LABELS = tuple(PUBLISHED_NAMES)

#: The quick profile's slice: methods whose runs take seconds at N = 1,000, one case at two counts.
QUICK_LABELS = ("cen", "morphica")
QUICK_COUNTS = (500, 900)
QUICK_CASES = 1
#: Seconds of the exact solve per limit: the quick profile's and the paper profile's.
LIMIT_TIME_LIMIT_S = {"quick": 5.0, "paper": 60.0}


@dataclass(frozen=True)
class Record(ExperimentRecord):
    """One method flown on one case of the benchmark.

    Attributes
    ----------
    method, label : str
        The registered method and the trial label.
    published_method : str or None
        The published table's name of the method the label is compared with.
    instance_set : str
    destroyed : int
    case : int
        The case's number (0-49) among those of its destroyed count.
    seed_index : int
        MORPHICA's seed index of the case.
    swarm_sha256, positions_sha256, destroyed_sha256 : str
        The instance's hashes: the swarm before, the remaining UAVs right after, the destroyed set.
    horizon, censor_step : int
        Steps simulated (1,800) and the step a run that never reconnected is logged at (1,799).
    healed : bool
    steps_to_connect : int or None
        The toolkit's first step with one cluster (None when not healed).
    benchmark_steps : int
        The benchmark's logged step (``steps_to_connect - 1``, ``censor_step`` when not healed).
    J_s_m : float or None
        J_s in metres when healed.
    plan_connected, plan_J_s_m, fallback_used, plan_time_s
        Facts of a planner's first plan (None for controllers).
    lower_bound_m : float
        The a-priori certified lower bound on the case's optimal J_s (:func:`solvers.bounds.best_lower_bound`).
    wall_time_s : float
    published_rmst_steps, published_rmst_ci_low, published_rmst_ci_high, published_median_steps : float or None
    published_failures, published_cases : int or None
        MORPHICA's published row of ``published_method`` at ``destroyed`` (None without one).
    """

    schema_name = "morphica_n1000.Record"

    method: str
    label: str
    published_method: str | None
    instance_set: str
    destroyed: int
    case: int
    seed_index: int
    swarm_sha256: str
    positions_sha256: str
    destroyed_sha256: str
    horizon: int
    censor_step: int
    healed: bool
    steps_to_connect: int | None
    benchmark_steps: int
    J_s_m: float | None
    plan_connected: bool | None
    plan_J_s_m: float | None
    fallback_used: bool | None
    plan_time_s: float | None
    lower_bound_m: float
    wall_time_s: float
    published_rmst_steps: float | None
    published_rmst_ci_low: float | None
    published_rmst_ci_high: float | None
    published_median_steps: float | None
    published_failures: int | None
    published_cases: int | None


@dataclass(frozen=True)
class LimitRecord(ExperimentRecord):
    """The physical limit of one case: a certified bound, a certified plan and the step bracket.

    Attributes
    ----------
    instance_set : str
    destroyed, case, seed_index : int
    swarm_sha256, positions_sha256, destroyed_sha256 : str
    n_remaining : int
    lower_bound_m : float
        Proven: no plan of P1 has a smaller J_s.
    lower_bound_name : str
    plan_J_s_m : float
        J_s of the certified (re-checked connected) plan.
    plan_name : str
    gap : float or None
        (plan - bound) / bound (None when infinite).
    status : str
        ``optimal`` (gap <= 1e-4) or ``time_limit``.
    time_limit_s, solve_time_s : float
    earliest_step, latest_step : int
        The bracket in the toolkit's convention: no method is connected before ``earliest_step``
        moves, and the plan flown straight is connected after at most ``latest_step``.
    earliest_benchmark_step, latest_benchmark_step : int
        The same bracket in the benchmark's logged convention (one less, at least 0).
    flown_steps_to_connect : int or None
        The plan flown straight in the simulator: its first step with one cluster.
    flown_benchmark_steps : int
    flown_within_bracket : bool
        Whether the flown plan reconnected inside ``[earliest_step, latest_step]`` (it must).
    """

    schema_name = "morphica_n1000.LimitRecord"

    instance_set: str
    destroyed: int
    case: int
    seed_index: int
    swarm_sha256: str
    positions_sha256: str
    destroyed_sha256: str
    n_remaining: int
    lower_bound_m: float
    lower_bound_name: str
    plan_J_s_m: float
    plan_name: str
    gap: float | None
    status: str
    time_limit_s: float
    solve_time_s: float
    earliest_step: int
    latest_step: int
    earliest_benchmark_step: int
    latest_benchmark_step: int
    flown_steps_to_connect: int | None
    flown_benchmark_steps: int
    flown_within_bracket: bool


SPECS = (
    ExperimentSpec("morphica", "(ours)", "Against MORPHICA's N = 1,000 table: recovery steps on the field's benchmark",
                   "MORPHICA's published table (lytxzt/morphica-swarm-repair, Paper/tables/main_n1000.csv): RMST over the "
                   "950 cases MORPHICA 226.9 steps (0 failed), ML-DAGL 485.1 (1), DEMD 920.4 (170), CEN 950.4 (137), "
                   "CR-MGC 1,172.8 (347), SIDR 1,661.8 (864), HERO 1,725.7 (911).",
                   # Version 2: CR-MGC's on-line training of issue 30 changes its plans. Version 3:
                   # DEMD's once-per-plan diffusion (issue 30) changes its plans, CEN and HERO fly
                   # the benchmark's rules (BENCHMARK_VARIANTS).
                   # Version 4: issue 31's names (J_s_m, plan_J_s_m, lower_bound_m).
                   "validation.experiments.morphica_n1000:method_trial", Record, version="4"),
    ExperimentSpec("limits", "(ours)", "The physical limit of the N = 1,000 benchmark: certified recovery-step brackets",
                   "Not reported by the field: how far any method is from the best possible recovery time.",
                   "validation.experiments.morphica_n1000:limit_trial", LimitRecord, version="1"),
)


#: The methods that take the benchmark's area (``area``): the learned methods map it onto their
#: networks' frame (:mod:`usnet_opt.area`), SIDR rallies at its centre, MORPHICA retracts towards it.
AREA_METHODS = frozenset({"morphica", "ml-dagl", "sidr", "crmgc", "gcn2017", "mdsg-gc", "demd"})

#: The rules the benchmark's own baselines follow where they differ from the toolkit's defaults:
#: its CEN flies to (c, c, c) and its HERO blends that CEN term in (``CEN(variant="morphica")``,
#: ``HERO(centering="morphica")``; benchmarks/RESULTS.md, "MORPHICA fidelity": CEN reproduces all 19
#: published cells exactly with them, the toolkit's centroid rule does not).
BENCHMARK_VARIANTS: dict[str, dict[str, Any]] = {"cen": {"variant": "morphica"}, "hero": {"centering": "morphica"}}


def benchmark_options(method: str, area_m: tuple[float, float, float]) -> dict[str, Any]:
    """The options that put a method in the benchmark's area and under the benchmark's rules.

    Examples
    --------
    >>> benchmark_options("sidr", (2250.0, 2250.0, 100.0))
    {'area': [2250.0, 2250.0, 100.0]}
    >>> benchmark_options("cen", (2250.0, 2250.0, 100.0))
    {'variant': 'morphica'}
    >>> benchmark_options("gco", (2250.0, 2250.0, 100.0))
    {}
    """
    options = dict(BENCHMARK_VARIANTS.get(method, {}))
    if method in AREA_METHODS:
        options["area"] = [float(side) for side in area_m]
    return options


def build_trials(profile: str, methods: tuple[str, ...] | None = None, *, counts: tuple[int, ...] | None = None,
                 max_cases: int | None = None) -> list[Trial]:
    """The trials of a profile: every label x destroyed count x case, and one limit per case.

    Parameters
    ----------
    profile : {"quick", "paper"}
    methods : tuple of str, optional
        Method labels (default: :data:`LABELS`, or :data:`QUICK_LABELS` in ``quick``; a label the
        published table lacks runs without published numbers) and ``"limit"`` for the limits.
    counts : tuple of int, optional
        Destroyed counts (default: the profile's).
    max_cases : int, optional
        Cases per count (default: the profile's).
    """
    from usnet_opt.sim.instance_sets import instance_set

    check_profile(profile, "morphica_n1000.build_trials")
    benchmark = instance_set(INSTANCE_SET)
    quick = profile == "quick"
    counts = counts or (QUICK_COUNTS if quick else benchmark.destroyed_counts)
    max_cases = max_cases or (QUICK_CASES if quick else 50)
    chosen = methods or (*(QUICK_LABELS if quick else LABELS), "limit")
    trials = []
    for label in (label for label in chosen if label != "limit"):
        method, options = labelled(profile, label)
        options = {**options, **benchmark_options(method, benchmark.area_m)}
        for count in counts:
            for case in range(min(max_cases, len(benchmark.cases(count)))):
                parameters = {"method": method, "label": label, "options": options, "destroyed": count}
                trials.append(SPECS[0].trial(parameters, case))
    if "limit" in chosen:
        for count in counts:
            for case in range(min(max_cases, len(benchmark.cases(count)))):
                parameters = {"destroyed": count, "time_limit": LIMIT_TIME_LIMIT_S[profile]}
                trials.append(SPECS[1].trial(parameters, case))
    return trials


def _instance(destroyed: int, case_number: int) -> tuple[Any, Any, Any, dict[str, Any]]:
    """(instance set, case, swarm, the record fields that name the case and hash its instance)."""
    from usnet_opt.hashing import positions_sha256
    from usnet_opt.sim.instance_sets import instance_set

    benchmark = instance_set(INSTANCE_SET)
    case = benchmark.case(destroyed, case_number)
    swarm = benchmark.swarm()
    fields = {"instance_set": benchmark.name, "destroyed": int(destroyed), "case": case.case,
              "seed_index": case.seed_index, "swarm_sha256": positions_sha256(swarm),
              "positions_sha256": positions_sha256(benchmark.remaining(case)), "destroyed_sha256": case.destroyed_sha256}
    return benchmark, case, swarm, fields


def _published(name: str | None, destroyed: int) -> dict[str, Any]:
    from usnet_opt.sim.morphica_instances import morphica_published_table

    rows = [row for row in morphica_published_table() if row.method == name and row.destroyed == destroyed]
    row = rows[0] if rows else None
    return {
        "published_rmst_steps": row.rmst_steps if row else None,
        "published_rmst_ci_low": row.rmst_ci_low if row else None,
        "published_rmst_ci_high": row.rmst_ci_high if row else None,
        "published_median_steps": row.median_steps if row else None,
        "published_failures": row.failures if row else None,
        "published_cases": row.cases if row else None,
    }


def method_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """One method on case number ``seed`` of ``parameters["destroyed"]`` destroyed UAVs.

    Parameters
    ----------
    parameters : dict
        ``method``, ``destroyed``, and optionally ``label`` and ``options``.
    seed : int
        The case number (0-49); it also seeds the method.

    Returns
    -------
    dict
        A :class:`Record` as a dict.
    """
    from solvers.bounds import best_lower_bound
    from usnet_opt.methods.registry import get_method
    from usnet_opt.sim.morphica_instances import benchmark_setting, benchmark_step
    from usnet_opt.sim.simulator import simulate
    from validation.experiments.one_off import first_plan_facts

    destroyed = int(parameters["destroyed"])
    benchmark, case, swarm, case_fields = _instance(destroyed, int(seed))
    setting = benchmark_setting(benchmark.n_uavs)
    remaining = benchmark.remaining(case)
    bound, _ = best_lower_bound(remaining, link_model=benchmark.link_model(), seed=int(seed))
    method = benchmark.prepare(get_method(parameters["method"], **dict(parameters.get("options", {}))))
    result = simulate(swarm, method, destroyed=list(case.destroyed), seed=int(seed), horizon=benchmark.horizon,
                      link_model=benchmark.link_model())
    facts = first_plan_facts(result.method_info)
    label = str(parameters.get("label", parameters["method"]))
    published_method = PUBLISHED_NAMES.get(label)
    return Record(
        method=str(parameters["method"]),
        label=label,
        published_method=published_method,
        **case_fields,
        horizon=int(result.horizon),
        censor_step=setting.censor_step,
        healed=bool(result.healed),
        steps_to_connect=result.steps_to_connect,
        benchmark_steps=benchmark_step(result.steps_to_connect, setting),
        J_s_m=result.J_s_m,
        plan_connected=facts.get("connected"),
        plan_J_s_m=facts.get("J_s_m"),
        fallback_used=facts.get("fallback_used"),
        plan_time_s=facts.get("wall_time_s"),
        lower_bound_m=float(bound),
        wall_time_s=float(result.wall_time_s),
        **_published(published_method, destroyed),
    ).to_dict()


def limit_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """The certified bracket of case number ``seed`` of ``parameters["destroyed"]``, and its plan flown.

    Parameters
    ----------
    parameters : dict
        ``destroyed`` and ``time_limit`` (seconds of the exact solve).
    seed : int
        The case number (0-49).

    Returns
    -------
    dict
        A :class:`LimitRecord` as a dict.
    """
    from solvers.limits import certified_limit
    from usnet_opt.methods.base import FixedTargetsPlanner
    from usnet_opt.sim.morphica_instances import benchmark_setting, benchmark_step
    from usnet_opt.sim.simulator import simulate

    destroyed = int(parameters["destroyed"])
    benchmark, case, swarm, case_fields = _instance(destroyed, int(seed))
    setting = benchmark_setting(benchmark.n_uavs)
    remaining = benchmark.remaining(case)
    time_limit = float(parameters["time_limit"])
    bracket = certified_limit(remaining, link_model=benchmark.link_model(), time_limit=time_limit, seed=int(seed))
    earliest, latest = bracket.steps(setting.speed_m_per_step)
    flown = simulate(swarm, FixedTargetsPlanner(bracket.targets), destroyed=list(case.destroyed), seed=int(seed),
                     horizon=max(benchmark.horizon, latest + 1), link_model=benchmark.link_model())
    within = flown.healed and earliest <= int(flown.steps_to_connect) <= latest
    return LimitRecord(
        **case_fields,
        n_remaining=int(remaining.shape[0]),
        lower_bound_m=bracket.lower_bound_m,
        lower_bound_name=bracket.lower_bound_name,
        plan_J_s_m=bracket.plan_J_s_m,
        plan_name=bracket.plan_name,
        gap=bracket.to_dict()["gap"],
        status=bracket.status,
        time_limit_s=time_limit,
        solve_time_s=bracket.wall_time_s,
        earliest_step=earliest,
        latest_step=latest,
        earliest_benchmark_step=max(earliest - 1, 0),
        latest_benchmark_step=max(latest - 1, 0),
        flown_steps_to_connect=flown.steps_to_connect,
        flown_benchmark_steps=benchmark_step(flown.steps_to_connect, setting),
        flown_within_bracket=bool(within),
    ).to_dict()


#: The experiment's declaration: what the catalogue, the report and the manifest read of it.
EXPERIMENT = Experiment(
    SPECS,
    build_trials,
    order=110,
    instance_kind="stored",
    section=ReportSection("morphica", "Against MORPHICA's N = 1,000 table",
                          "reports.morphica_tables:morphica_context", "morphica_section.html.j2"),
    compares_methods=("morphica",),
)
