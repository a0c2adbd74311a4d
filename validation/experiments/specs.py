"""Declarative specs of the paper's experiments (Sec. V) and of the optimality-gap study.

Each :class:`ExperimentSpec` names its figure, what the paper reports, its trial function and
the trials of a profile:

* ``quick``: small sizes and a few seeds, finishing in minutes on a 2-core machine;
* ``paper``: the paper's sizes (200 UAVs, 100 repetitions per destruction count, all ten
  general UEDs, M = 50 on-line episodes, GCN-2017 with its 1000 steps).

Profiles differ only in sizes; every record says which parameters produced it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

from usnet_opt.campaign import Trial
from usnet_opt.errors import InvalidParameterError, parameter_message

__all__ = ["ExperimentSpec", "PROFILES", "experiment_specs", "campaign_trials", "trial_registry", "COMPARED_METHODS"]

PROFILES = ("quick", "paper")
_TRIALS = "validation.experiments.trials"

#: The six algorithms of the paper's comparisons, for one-off UEDs (Fig. 11) ...
COMPARED_METHODS = ("crmgc", "gcn2017", "hero", "sidr", "csds", "cen")
#: ... and for general UEDs (Figs. 13-16), where CR-MGC runs as CR-MGCM (monitoring) and
#: CR-MGCM_glob (global information).
GENERAL_METHODS = ("crmgcm", "gcn2017", "hero", "sidr", "csds", "cen")


@dataclass(frozen=True)
class ExperimentSpec:
    """One experiment: a figure of the paper (or a study of ours) and how to produce it."""

    name: str
    figure: str
    title: str
    paper_says: str
    function: str
    build: Callable[[str], list[Trial]] = field(repr=False)
    version: str = "2"

    def trials(self, profile: str) -> list[Trial]:
        return self.build(profile)


def _check_profile(profile: str) -> str:
    if profile not in PROFILES:
        raise InvalidParameterError(parameter_message("profile", "experiment_specs", f"one of {PROFILES}", profile))
    return profile


def _sizes(profile: str) -> dict[str, Any]:
    if profile == "quick":
        return {
            "hyper_counts": [10, 50, 100, 150],
            "hyper_reps": 3,
            "oneoff_counts": [10, 50, 100, 150, 190],
            "oneoff_reps": 2,
            "scenarios": ["general-01", "general-02", "general-03"],
            "gcn_online": {},
            "gcn2017": {"episodes": 100},
            "meta_ns": [20, 100],
            "meta_episodes": 30,
            "online_reps": 2,
            "gap_counts": [180, 185, 190],
            "gap_reps": 2,
            "misocp_time_limit": 20.0,
        }
    return {
        "hyper_counts": [10, 50, 100, 150],
        "hyper_reps": 100,
        "oneoff_counts": list(range(10, 200, 10)),
        "oneoff_reps": 100,
        "scenarios": [f"general-{i:02d}" for i in range(1, 11)],
        "gcn_online": {},
        "gcn2017": {},
        "meta_ns": [2, 20, 50, 100, 150, 200],
        "meta_episodes": 400,
        "online_reps": 10,
        "gap_counts": [150, 170, 180, 185, 190],
        "gap_reps": 10,
        "misocp_time_limit": 60.0,
    }


def _base(profile: str) -> dict[str, Any]:
    return {"n_uavs": 200, "swarm_seed": 0, "profile": profile}


def _hyper_trials(profile: str, experiment: str, sweep: dict[str, Any]) -> list[Trial]:
    """Trials of a hyper-parameter figure: every destroyed count x repetition with one sweep."""
    sizes = _sizes(profile)
    return [
        Trial(experiment, {**_base(profile), "destroyed": k, **sweep}, seed=rep)
        for k in sizes["hyper_counts"]
        for rep in range(sizes["hyper_reps"])
    ]


def _fig6(profile: str) -> list[Trial]:
    return _hyper_trials(profile, "fig6", {"c_values": [round(0.1 * i, 2) for i in range(0, 16)]})


def _fig7(profile: str) -> list[Trial]:
    return _hyper_trials(profile, "fig7", {"eta_values": [round(0.1 * i, 2) for i in range(0, 11)], "epsilon": 1.0})


def _fig8(profile: str) -> list[Trial]:
    epsilons = [0.1, 0.25, 0.5, 0.75, 0.9, 1.0, 1.1, 1.25, 1.5, 1.75, 2.0, 2.5]
    return _hyper_trials(profile, "fig8", {"epsilon_values": epsilons, "eta": 0.3})


def _fig9(profile: str) -> list[Trial]:
    sizes = _sizes(profile)
    return [
        Trial("fig9", {"preset": "paper", "n": n, "episodes": sizes["meta_episodes"], "profile": profile}, seed=0)
        for n in sizes["meta_ns"]
    ]


def _fig10(profile: str) -> list[Trial]:
    sizes = _sizes(profile)
    return [
        Trial(
            "fig10",
            {**_base(profile), "destroyed": 100, "preset": "paper", "meta_episodes": sizes["meta_episodes"], "online_episodes": 50},
            seed=rep,
        )
        for rep in range(sizes["online_reps"])
    ]


def _method_options(profile: str, method: str) -> dict[str, Any]:
    sizes = _sizes(profile)
    if method == "gcn2017":
        return dict(sizes["gcn2017"])
    if method in ("crmgc", "crmgcm", "crmgcm-glob"):
        return dict(sizes["gcn_online"])
    return {}


def _fig11(profile: str) -> list[Trial]:
    sizes = _sizes(profile)
    methods = (*COMPARED_METHODS, "gco", "mst-socp")
    return [
        Trial(
            "fig11",
            {**_base(profile), "method": method, "options": _method_options(profile, method), "destroyed": k},
            seed=rep,
        )
        for method in methods
        for k in sizes["oneoff_counts"]
        for rep in range(sizes["oneoff_reps"])
    ]


def _fig12(profile: str) -> list[Trial]:
    methods = {name: _method_options(profile, name) for name in (*COMPARED_METHODS, "gco")}
    return [Trial("fig12", {**_base(profile), "destroyed": 100, "methods": methods, "trajectory_method": "crmgc"}, seed=0)]


def _general(profile: str) -> list[Trial]:
    sizes = _sizes(profile)
    trials = []
    for scenario in sizes["scenarios"]:
        for information in ("global", "monitoring"):
            for method in GENERAL_METHODS:
                name = "crmgcm-glob" if (method == "crmgcm" and information == "global") else method
                variants = [("", {}, None)]
                if method == "crmgcm":
                    # The published comparison's CR-MGCM (oracle stop, replan at destructions, ghost
                    # relays in the monitoring mechanism) beside Algorithm 3 as printed.
                    variants.append(("-published", {"variant": "published"}, {"ghost_relays": True} if information == "monitoring" else None))
                for suffix, extra, monitoring in variants:
                    parameters = {
                        **_base(profile),
                        "method": name,
                        "label": name + suffix,
                        "options": {**_method_options(profile, name), **extra},
                        "scenario": scenario,
                        "information": information,
                    }
                    if monitoring:
                        parameters["monitoring_options"] = monitoring
                    trials.append(Trial("fig15_16", parameters, seed=0))
    return trials


def _gaps(profile: str) -> list[Trial]:
    sizes = _sizes(profile)
    planners = {
        "cen": {},
        "gco": {},
        "crmgc": _method_options(profile, "crmgc"),
        "gcn2017": _method_options(profile, "gcn2017"),
        "mst-socp": {},
        "misocp": {"time_limit": sizes["misocp_time_limit"]},
    }
    return [
        Trial("gaps", {**_base(profile), "destroyed": k, "planners": planners}, seed=rep)
        for k in sizes["gap_counts"]
        for rep in range(sizes["gap_reps"])
    ]


_SPECS = (
    ExperimentSpec("fig6", "Fig. 6", "Clusters of the virtual graph versus c",
                   "The VRG has more than one cluster for c < 1 and forms a CCN exactly at c = 1 (d_v = d_min).",
                   f"{_TRIALS}:virtual_clusters_trial", _fig6),
    ExperimentSpec("fig7", "Fig. 7", "GCO: k* and L_max versus eta (epsilon = 1)",
                   "k* drops as eta grows; L_max decreases slightly up to eta = 0.3 and grows beyond: eta* = 0.3.",
                   f"{_TRIALS}:gco_eta_trial", _fig7),
    ExperimentSpec("fig8", "Fig. 8", "GCO: k* and L_max versus epsilon (eta = 0.3)",
                   "For epsilon in [0, 1.5] k* drops and L_max grows; beyond 1.5 the GCO diverges: epsilon* = 1.",
                   f"{_TRIALS}:gco_epsilon_trial", _fig8),
    ExperimentSpec("fig9", "Fig. 9", "Meta-learning loss of the mGCNs",
                   "The average meta-learning loss starts near 1000 and drops steadily to about 500.",
                   f"{_TRIALS}:meta_training_trial", _fig9),
    ExperimentSpec("fig10", "Fig. 10", "On-line loss from meta, pre-trained and random parameters (M = 50)",
                   "Meta parameters start near 570 (pre-trained 700, random 900) and end lowest.",
                   f"{_TRIALS}:online_curves_trial", _fig10),
    ExperimentSpec("fig11", "Fig. 11 and Fig. 17", "J_s versus the number of destroyed UAVs; on-line time",
                   "CR-MGC's average self-healing time is below every other algorithm's at every destroyed count; "
                   "its on-line time is of the same magnitude as HERO, CEN and SIDR and far below CSDS and GCN-2017.",
                   f"{_TRIALS}:one_off_trial", _fig11),
    ExperimentSpec("fig12", "Fig. 12", "One destruction of 100 UAVs",
                   "11 clusters after the UED; the GCO gathers the RUAVs; CR-MGC's largest displacement is 170 m and "
                   "it connects first.",
                   f"{_TRIALS}:single_destruction_trial", _fig12),
    ExperimentSpec("fig15_16", "Figs. 13-16", "General UEDs: clusters versus time and J_c",
                   "CR-MGCM_glob and CR-MGCM reconnect fastest; their average J_c^G and J_c are the largest and "
                   "J_c / J_c^G = 0.311 / 0.317 = 98.11%.",
                   f"{_TRIALS}:general_ued_trial", _general),
    ExperimentSpec("gaps", "(ours)", "Optimality gaps against certified bounds and the best known plan",
                   "The paper claims CR-MGC minimises J_s (problem P1); it reports no optimality gap.",
                   # Version 3: the MISOCP planner runs the tree search too, and rows name the
                   # part of the solver that proved the bound.
                   f"{_TRIALS}:optimality_gap_trial", _gaps, version="3"),
)


def experiment_specs(profile: str = "quick") -> list[ExperimentSpec]:
    """All experiment specs (the profile is checked)."""
    _check_profile(profile)
    return list(_SPECS)


def campaign_trials(profile: str = "quick", *, only: list[str] | None = None) -> list[Trial]:
    """Every trial of the profile (optionally of some experiments only)."""
    specs = [spec for spec in experiment_specs(profile) if only is None or spec.name in only]
    return [
        Trial(trial.experiment, trial.parameters, seed=trial.seed, version=spec.version)
        for spec in specs
        for trial in spec.trials(profile)
    ]


def trial_registry() -> dict[str, str]:
    """Experiment name -> trial function path, for :func:`usnet_opt.campaign.run_campaign`."""
    return {spec.name: spec.function for spec in _SPECS}
