"""Against the MDSG logs: the toolkit's methods on the MDSG repository's instances (issue 15).

Each trial flies one method (under one label) on one case of the MDSG damage experiment
(:mod:`usnet_opt.sim.mdsg_instances`): their 200-UAV swarm in the plane (x, y; z fixed), their
destruction draw of the case, range 120 m, 1 m per step, 500 steps. Every toolkit method is
restricted to the plane (:func:`usnet_opt.sim.mdsg_instances.planar`). The record keeps the
steps in the logs' convention (the toolkit's steps to connect, capped at 499; 499 when it never
reconnected; CEN, the same deterministic rule in both codes, gives the logged step exactly on
every case tried) so that ``reports.mdsg_tables`` can set its capped mean beside the logged
one, and the healing time with its censoring flag for the restricted mean and Kaplan-Meier
median.

Labels: ``crmgc-paper`` and ``crmgc-reference-code`` (CR-MGC under the paper's and under the
authors' code's settings, :mod:`validation.experiments.variants`), ``hero``, ``sidr``, ``cen``,
``gcn2017`` (the paper profile's options) and the three MDSG methods ``mdsg-gc``, ``mdsg-apf``,
``demd``. The paper profile runs every case of every destroyed count (9 labels x 19 counts,
17-50 cases each), except DEMD, which trains a GCN of width 512 on each case (4-6 s per trial on
one core) and runs the first 10 cases of each count
(:attr:`~validation.experiments.profiles.Sizes.mdsg_cases_by_label`): 7,470 trials. The
report compares every label with the logs' steps of the same cases. The quick profile plans
none of the GCN methods: one trial of one alone takes longer than the 20 s such a slice may add.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from usnet_opt.campaign import Trial
from validation.experiments.base import Experiment, ExperimentRecord, ExperimentSpec, InstanceHashes, ReportSection
from validation.experiments.profiles import check_profile, sizes
from validation.experiments.variants import labelled

__all__ = ["EXPERIMENT", "Record", "SPECS", "MDSG_LABELS", "LOG_NAMES", "build_trials", "mdsg_trial", "logged_step"]

#: The labels compared with the logs, and the logs' method name of each.
LOG_NAMES: dict[str, str] = {
    "crmgc-paper": "CR-MGC",
    "crmgc-reference-code": "CR-MGC",
    "hero": "HERO",
    "sidr": "SIDR",
    "cen": "CEN",
    "gcn2017": "GCN_2017",
    "mdsg-gc": "MDSG-GC",
    "mdsg-apf": "MDSG-APF",
    "demd": "DEMD",
}
MDSG_LABELS = tuple(LOG_NAMES)
#: The quick profile's slice: the methods whose plans take a second or two, one count, two cases.
QUICK_LABELS = ("cen", "hero", "sidr", "mdsg-apf")
QUICK_COUNTS = (100,)
QUICK_CASES = 2


@dataclass(frozen=True)
class Record(ExperimentRecord):
    """One method on one case of the MDSG damage experiment.

    Attributes
    ----------
    method, label : str
        The registered method and the trial label.
    log_method : str
        The logs' name of the method the label is compared with.
    destroyed : int
    case : int
        The case index of their logs (into ``usnet_opt.sim.mdsg_instances.MDSG_SEEDS``).
    destroyed_sha256 : str
        The sha256 of the destroyed set (the toolkit's one encoding).
    horizon : int
        Steps simulated (500).
    healed : bool
    steps_to_connect : int or None
        The toolkit's J_s in steps (first step with one cluster); None when not healed.
    logged_steps : int
        The logs' convention: steps_to_connect (at most 499), and 499 when not healed within 500 steps.
    J_s_m : float or None
        J_s in metres when healed.
    plan_connected, plan_J_s_m, fallback_used, plan_time_s
        Facts of the first plan (None for a controller that keeps none).
    lower_bound_m : float
        The certified lower bound on the instance's optimal J_s (:func:`solvers.bounds.best_lower_bound`).
    wall_time_s : float
    log_steps_same_case : int or None
        The logs' step of ``log_method`` on this very case (None when the logs have none).
    log_mean_all_cases : float or None
        The mean of the logs' steps of ``log_method`` over all their cases of this destroyed count.
        Both come from the shipped logs, so that the report reads the comparison from the store.
    instance : InstanceHashes
        The hashes of the instance the trial built (:class:`~validation.experiments.base.InstanceHashes`),
        which the report's manifest reads instead of rebuilding it.
    """

    schema_name = "mdsg_logs.Record"

    method: str
    label: str
    log_method: str
    destroyed: int
    case: int
    destroyed_sha256: str
    horizon: int
    healed: bool
    steps_to_connect: int | None
    logged_steps: int
    J_s_m: float | None
    plan_connected: bool | None
    plan_J_s_m: float | None
    fallback_used: bool | None
    plan_time_s: float | None
    lower_bound_m: float
    wall_time_s: float
    log_steps_same_case: int | None
    log_mean_all_cases: float | None
    instance: InstanceHashes | None = None


SPECS = (
    ExperimentSpec("mdsg", "(ours)", "Against the MDSG logs: steps to reconnect on the MDSG instances",
                   "The MDSG repository's logs (commit 4e66ff9): MDSG-GC reconnects fastest at every destroyed count, "
                   "ahead of MDSG-APF, DEMD and CR-MGC; HERO and SIDR often never reconnect at 500 steps.",
                   # Version 2: the logs' numbers of the case stored with it (the report reads only the store).
                   # Version 3: CR-MGC's and GCN-2017's on-line training runs the fused trainer (issue 30).
                   # Version 4: MDSG-GC trains at width 128 and learning rate 1e-3 with structured
                   # propagation, DEMD diffuses its first layer once per plan (issue 30): their plans change.
                   # Version 5: the record stores the hashes of its instance, which the report's manifest reads.
                   # Version 6: issue 31's names (J_s_m, plan_J_s_m, lower_bound_m).
                   "validation.experiments.mdsg_logs:mdsg_trial", Record, version="6"),
)


def logs_provenance() -> str:
    """Where the instances and logs come from: the MDSG repository and commit."""
    from usnet_opt.sim.mdsg_instances import MDSG_COMMIT, MDSG_REPOSITORY

    return f"{MDSG_REPOSITORY} at commit {MDSG_COMMIT}"


def inconsistent_log_rows() -> int:
    """How many rows of the shipped logs give an ``avg_connect_step`` that is not the mean of their steps."""
    from usnet_opt.sim.mdsg_instances import mdsg_damage_logs

    return sum(not row.mean_consistent for row in mdsg_damage_logs())


def logged_step(steps_to_connect: int | None, horizon: int) -> int:
    """The logs' step for a run: ``steps_to_connect`` (at most ``horizon - 1``), and ``horizon - 1``
    when not healed.

    The convention is measured, not assumed: CEN, the same deterministic rule in both codes, gives
    the logged step exactly on every case tried (12 of 12 at 10, 50 and 150 destroyed; a
    ``steps_to_connect - 1`` reading is one step short on each).

    Examples
    --------
    >>> logged_step(23, 500), logged_step(None, 500), logged_step(500, 500)
    (23, 499, 499)
    """
    if steps_to_connect is None:
        return horizon - 1
    return min(max(int(steps_to_connect), 0), horizon - 1)


def build_trials(profile: str, methods: tuple[str, ...] | None = None, *, counts: tuple[int, ...] | None = None,
                 max_cases: int | None = None) -> list[Trial]:
    """The trials of a profile: every label x destroyed count x case.

    The ``paper`` profile runs every label of :data:`MDSG_LABELS` on every count and case of the
    logs; ``quick`` runs the labels of :data:`QUICK_LABELS` (a plan takes a second or two; the GCN
    methods take 15-30 s) on :data:`QUICK_CASES` cases at :data:`QUICK_COUNTS` destroyed.

    Parameters
    ----------
    profile : {"quick", "paper"}
    methods : tuple of str, optional
        Labels of :data:`MDSG_LABELS` (others are ignored: the logs have no numbers for them).
    counts : tuple of int, optional
        Destroyed counts (default: all 19 of the logs; a reduced run for a measurement).
    max_cases : int, optional
        Cases per count (default: all of the logs'; the profile's ``mdsg_cases_by_label`` may
        take fewer for some labels).
    """
    from usnet_opt.sim.mdsg_instances import MDSG_SETTING, mdsg_cases

    check_profile(profile, "mdsg_logs.build_trials")
    fewer = sizes(profile).mdsg_cases_by_label
    if profile == "quick":
        counts = counts or QUICK_COUNTS
        max_cases = max_cases or QUICK_CASES
    labels = [label for label in (methods or (QUICK_LABELS if profile == "quick" else MDSG_LABELS)) if label in LOG_NAMES]
    trials = []
    for label in labels:
        method, options = labelled("paper", label)
        for count in counts or MDSG_SETTING.destroyed_counts:
            cases = mdsg_cases(count)[:max_cases]
            for case in cases[:fewer.get(label, len(cases))]:
                parameters = {"method": method, "label": label, "options": options, "destroyed": count}
                trials.append(SPECS[0].trial(parameters, case.case))
    return trials


def mdsg_instance(count: int, case_index: int) -> tuple[Any, Any, Any]:
    """The MDSG case ``case_index`` of ``count`` destroyed UAVs: (case, swarm, remaining positions).

    Raises
    ------
    InvalidParameterError
        When ``case_index`` is not a case of the destroyed count.
    """
    import numpy as np

    from usnet_opt.errors import InvalidParameterError, parameter_message
    from usnet_opt.sim.mdsg_instances import mdsg_cases, mdsg_swarm

    found = [case for case in mdsg_cases(count) if case.case == int(case_index)]
    if not found:
        raise InvalidParameterError(parameter_message("seed", "mdsg_trial", f"a case index of the {count}-destroyed cases",
                                                      case_index))
    swarm = mdsg_swarm()
    return found[0], swarm, np.delete(swarm, list(found[0].destroyed), axis=0)


def mdsg_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """One method on the MDSG case ``seed`` (the case index of their logs).

    Parameters
    ----------
    parameters : dict
        ``method``, ``destroyed``, and optionally ``label`` and ``options``.
    seed : int
        The case index; it also seeds the method.

    Returns
    -------
    dict
        A :class:`Record` as a dict.

    Raises
    ------
    InvalidParameterError
        When ``seed`` is not a case of the destroyed count.
    """
    from solvers.bounds import best_lower_bound
    from usnet_opt.methods.registry import get_method
    from usnet_opt.sim.mdsg_instances import MDSG_SETTING, mdsg_cases, mdsg_damage_logs, mdsg_link_model, planar
    from usnet_opt.sim.simulator import simulate
    from validation.experiments.one_off import first_plan_facts

    count = int(parameters["destroyed"])
    case, swarm, remaining = mdsg_instance(count, int(seed))
    link_model = mdsg_link_model()
    bound, _ = best_lower_bound(remaining, seed=int(seed))
    method = planar(get_method(parameters["method"], **dict(parameters.get("options", {}))))
    result = simulate(swarm, method, destroyed=list(case.destroyed), seed=int(seed), horizon=MDSG_SETTING.max_steps,
                      link_model=link_model)
    facts = first_plan_facts(result.method_info)
    label = str(parameters.get("label", parameters["method"]))
    log_method = LOG_NAMES.get(label, label)
    logged = [row for row in mdsg_damage_logs() if row.destroyed == count and row.method == log_method]
    # The logs list their steps in the order of their cases (usnet_opt.sim.mdsg_instances.mdsg_cases).
    by_case = dict(zip((c.case for c in mdsg_cases(count)), logged[0].steps)) if logged else {}
    return Record(
        instance=InstanceHashes.of(swarm, case.destroyed, remaining),
        method=str(parameters["method"]),
        label=label,
        log_method=log_method,
        destroyed=count,
        case=case.case,
        destroyed_sha256=case.destroyed_sha256,
        horizon=int(result.horizon),
        healed=bool(result.healed),
        steps_to_connect=result.steps_to_connect,
        logged_steps=logged_step(result.steps_to_connect, int(result.horizon)),
        J_s_m=result.J_s_m,
        plan_connected=facts.get("connected"),
        plan_J_s_m=facts.get("J_s_m"),
        fallback_used=facts.get("fallback_used"),
        plan_time_s=facts.get("wall_time_s"),
        lower_bound_m=float(bound),
        wall_time_s=float(result.wall_time_s),
        log_steps_same_case=by_case.get(case.case),
        log_mean_all_cases=float(logged[0].steps_mean) if logged else None,
    ).to_dict()


#: The experiment's declaration: what the catalogue, the report and the manifest read of it.
EXPERIMENT = Experiment(
    SPECS,
    build_trials,
    order=100,
    instance_kind="mdsg",
    section=ReportSection("mdsg", "Against the MDSG logs", "reports.mdsg_tables:mdsg_context",
                          "mdsg_section.html.j2"),
)
