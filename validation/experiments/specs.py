"""Declarative specs of the paper's experiments (Sec. V) and of the optimality-gap study.

Each :class:`ExperimentSpec` names its figure, what the paper reports, its trial function and
the trials of a profile:

* ``quick``: small sizes and a few seeds, finishing in minutes on a 2-core machine;
* ``paper``: the paper's sizes (200 UAVs, 100 repetitions per destruction count, all ten
  general UEDs, M = 50 on-line episodes, GCN-2017 with its 1000 steps).

Profiles differ only in sizes; every record says which parameters produced it.

Method variants. CR-MGC and CR-MGCM run under several settings (:data:`METHOD_VARIANTS`), each
under its own trial *label*: the registered method's name, then a setting suffix.

=========================  ========================================================================
label                      what runs
=========================  ========================================================================
``crmgc``                  the toolkit's default (GCN preset ``fair``), random initialisation
``crmgc-meta``             ``fair`` from the shipped meta initialisation (``meta_store="shipped"``)
``crmgc-paper``            the paper's settings: preset ``paper`` (M = 50) + the shipped meta init.
``crmgc-reference-code``   the authors' code's settings: preset ``reference-code``, random init.
``crmgcm``, ``-glob``      Algorithm 3 as printed, planner ``fair``
``crmgcm-paper``, ...      Algorithm 3, planner as ``crmgc-paper``
``crmgcm-published``, ...  the authors' comparison code in full: ``variant="published"``, planner
                           preset ``reference-code``, ghost relays in the monitoring mechanism
=========================  ========================================================================

What each profile runs (trial counts; in parentheses the quick profile's extra cost of the
variants, measured trial by trial in one process on a busy 2-core machine, about 3.5 minutes in
all):

* Fig. 9: the meta-learning loss under the paper's update (preset ``paper``, ``gradient``) and
  the code's (preset ``reference-code``, ``adam-delta``), per n of ``meta_ns``: quick 2 x 2
  (30 episodes each; +6 s), paper 2 x 6 (400 and 500 episodes, the paper's and the code's U0).
* Fig. 10: on-line curves from meta, pre-trained and random parameters under the paper's
  settings (meta parameters from the shipped store, M = 50) and the code's (meta-trained in the
  trial, up to 1000 episodes with the code's early stop): quick 2 x 2 (the code's +16 s; the
  paper's 9 s), paper 2 x 10.
* Fig. 11 / Fig. 17: every compared method, the four CR-MGC labels, GCO and MST-SOCP, at
  every count x repetition: quick 11 x 5 x 2 (``crmgc-reference-code`` +40 s, ``crmgc-meta``
  +14 s, ``crmgc-paper`` +6 s), paper 11 x 19 x 100.
* Fig. 12: one destruction of 100 UAVs, every method and the four CR-MGC labels (+11 s).
* Figs. 13-16: every general method, CR-MGCM / CR-MGCM_glob under the three settings, with
  global information and the monitoring mechanism: quick 3 scenarios x 2 x 8 (the
  paper-settings labels are new, +34 s; the published labels now plan with the
  ``reference-code`` preset, 105 s instead of 45 s), paper 10 x 2 x 8.
* Gap study: CEN, GCO, the four CR-MGC labels, GCN-2017, MST-SOCP and the MISOCP per
  instance: quick 3 counts x 2 (the CR-MGC labels at 10-20 RUAVs: about +25 s), paper 5 x 10.

The quick profile holds 209 trials (169 before the variants), the paper profile 22,343.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

from usnet_opt.campaign import Trial
from usnet_opt.errors import InvalidParameterError, parameter_message

__all__ = [
    "ExperimentSpec",
    "MethodVariant",
    "METHOD_VARIANTS",
    "PROFILES",
    "experiment_specs",
    "campaign_trials",
    "trial_registry",
    "COMPARED_METHODS",
    "CRMGC_LABELS",
    "CRMGCM_SETTINGS",
    "SHIPPED_META_STORE",
]

PROFILES = ("quick", "paper")
_TRIALS = "validation.experiments.trials"

#: The six algorithms of the paper's comparisons, for one-off UEDs (Fig. 11) ...
COMPARED_METHODS = ("crmgc", "gcn2017", "hero", "sidr", "csds", "cen")
#: ... and for general UEDs (Figs. 13-16), where CR-MGC runs as CR-MGCM (monitoring) and
#: CR-MGCM_glob (global information).
GENERAL_METHODS = ("crmgcm", "gcn2017", "hero", "sidr", "csds", "cen")

#: ``meta_store`` value of CR-MGC that loads the meta initialisation shipped with the package
#: (``usnet_opt.gcn.store.SHIPPED``, spelled out so that building specs does not import torch).
SHIPPED_META_STORE = "shipped"


@dataclass(frozen=True)
class MethodVariant:
    """One setting of a registered method, run under its own trial label.

    Attributes
    ----------
    label : str
        The trial label: ``method`` itself for the toolkit's default, else ``method-SETTING``
        (``reports.figures.VARIANT_LABELS`` names each setting).
    method : str
        The registered method (``usnet_opt.methods.registry``).
    options : dict
        Constructor options on top of the profile's sizes.
    monitoring_options : dict, optional
        Options of the monitoring mechanism (used only with ``information="monitoring"``).
    setting : {"default", "meta", "paper", "reference-code", "published"}
        The label's setting suffix ("default" for the bare method name).
    """

    label: str
    method: str
    options: dict[str, Any] = field(default_factory=dict)
    monitoring_options: dict[str, Any] | None = None
    setting: str = "default"


def _variant(method: str, setting: str, options: dict[str, Any], monitoring: dict[str, Any] | None = None) -> MethodVariant:
    label = method if setting == "default" else f"{method}-{setting}"
    return MethodVariant(label, method, options, monitoring, setting)


_PAPER = {"preset": "paper", "meta_store": SHIPPED_META_STORE}
# The authors' comparison code in full: its CR-MGCM behaviour, its GCN settings and its
# monitoring mechanism, in which destroyed UAVs still relay broadcasts.
_PUBLISHED = {"variant": "published", "preset": "reference-code"}

#: Every variant by label. A planner's label doubles as the key of its trials' records.
METHOD_VARIANTS: dict[str, MethodVariant] = {
    variant.label: variant
    for variant in (
        _variant("crmgc", "default", {}),
        _variant("crmgc", "meta", {"meta_store": SHIPPED_META_STORE}),
        _variant("crmgc", "paper", dict(_PAPER)),
        _variant("crmgc", "reference-code", {"preset": "reference-code"}),
        *(
            variant
            for method in ("crmgcm", "crmgcm-glob")
            for variant in (
                _variant(method, "default", {}),
                _variant(method, "paper", dict(_PAPER)),
                _variant(method, "published", dict(_PUBLISHED), {"ghost_relays": True}),
            )
        ),
    )
}
#: The CR-MGC labels of the one-off comparisons (Figs. 11, 12, 17 and the gap study).
CRMGC_LABELS = ("crmgc", "crmgc-meta", "crmgc-paper", "crmgc-reference-code")
#: The settings under which CR-MGCM and CR-MGCM_glob run in Figs. 13-16.
CRMGCM_SETTINGS = ("default", "paper", "published")
#: The two GCN settings of Figs. 9 and 10: the paper's and the authors' code's.
_GCN_SETTING_LABELS = ("crmgc-paper", "crmgc-reference-code")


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
            "meta_episodes": {"paper": 30, "reference-code": 30},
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
        # U0 of Table II; the authors' code meta-trains 500 episodes per n.
        "meta_episodes": {"paper": 400, "reference-code": 500},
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


def _setting_of(label: str) -> tuple[str, dict[str, Any]]:
    """(preset, options) of a CR-MGC label of Figs. 9-10."""
    options = dict(METHOD_VARIANTS[label].options)
    return options.pop("preset", "fair"), options


def _fig9(profile: str) -> list[Trial]:
    sizes = _sizes(profile)
    trials = []
    for label in _GCN_SETTING_LABELS:
        preset, _ = _setting_of(label)
        # The paper's update, eqs. (support_set_update) and (query_set_update), and the code's
        # Adam-delta update; named although each preset implies it, so a record says which ran.
        update = "gradient" if preset == "paper" else "adam-delta"
        for n in sizes["meta_ns"]:
            parameters = {"label": label, "preset": preset, "gcn": {"meta_update": update}, "n": n,
                          "episodes": sizes["meta_episodes"][preset], "profile": profile}
            trials.append(Trial("fig9", parameters, seed=0))
    return trials


def _fig10(profile: str) -> list[Trial]:
    sizes = _sizes(profile)
    trials = []
    for label in _GCN_SETTING_LABELS:
        preset, options = _setting_of(label)
        parameters = {**_base(profile), "label": label, "destroyed": 100, "preset": preset,
                      "meta_episodes": sizes["meta_episodes"][preset]}
        if "meta_store" in options:
            # The paper's meta parameters: the shipped store (the pre-trained start is still
            # trained in the trial for meta_episodes).
            parameters["meta_store"] = options["meta_store"]
        if preset == "paper":
            parameters["online_episodes"] = 50  # M of Sec. V-C; the code's preset runs its own M and early stop
        trials.extend(Trial("fig10", parameters, seed=rep) for rep in range(sizes["online_reps"]))
    return trials


def _method_options(profile: str, method: str) -> dict[str, Any]:
    sizes = _sizes(profile)
    if method == "gcn2017":
        return dict(sizes["gcn2017"])
    if method in ("crmgc", "crmgcm", "crmgcm-glob"):
        return dict(sizes["gcn_online"])
    return {}


def _labelled(profile: str, label: str) -> tuple[str, dict[str, Any]]:
    """(registered method, options) of a label: a variant of :data:`METHOD_VARIANTS` or a bare method."""
    variant = METHOD_VARIANTS.get(label)
    if variant is None:
        return label, _method_options(profile, label)
    return variant.method, {**_method_options(profile, variant.method), **variant.options}


#: The labels of the one-off comparisons: the paper's six with CR-MGC under every setting.
_ONE_OFF_LABELS = (*CRMGC_LABELS, *COMPARED_METHODS[1:])


def _fig11(profile: str) -> list[Trial]:
    sizes = _sizes(profile)
    trials = []
    for label in (*_ONE_OFF_LABELS, "gco", "mst-socp"):
        method, options = _labelled(profile, label)
        for k in sizes["oneoff_counts"]:
            for rep in range(sizes["oneoff_reps"]):
                parameters = {**_base(profile), "method": method, "label": label, "options": options, "destroyed": k}
                trials.append(Trial("fig11", parameters, seed=rep))
    return trials


def _several(profile: str, labels: tuple[str, ...]) -> tuple[dict[str, Any], dict[str, str]]:
    """Options by label, and the registered method of each label that is not a method's name."""
    options, names = {}, {}
    for label in labels:
        method, options[label] = _labelled(profile, label)
        if method != label:
            names[label] = method
    return options, names


def _fig12(profile: str) -> list[Trial]:
    methods, names = _several(profile, (*_ONE_OFF_LABELS, "gco"))
    parameters = {**_base(profile), "destroyed": 100, "methods": methods, "method_names": names, "trajectory_method": "crmgc"}
    return [Trial("fig12", parameters, seed=0)]


def _general(profile: str) -> list[Trial]:
    sizes = _sizes(profile)
    trials = []
    for scenario in sizes["scenarios"]:
        for information in ("global", "monitoring"):
            for method in GENERAL_METHODS:
                name = "crmgcm-glob" if (method == "crmgcm" and information == "global") else method
                if method == "crmgcm":
                    variants = [METHOD_VARIANTS[name if s == "default" else f"{name}-{s}"] for s in CRMGCM_SETTINGS]
                else:
                    variants = [MethodVariant(name, name)]
                for variant in variants:
                    parameters = {
                        **_base(profile),
                        "method": name,
                        "label": variant.label,
                        "options": {**_method_options(profile, name), **variant.options},
                        "scenario": scenario,
                        "information": information,
                    }
                    if variant.monitoring_options and information == "monitoring":
                        parameters["monitoring_options"] = dict(variant.monitoring_options)
                    trials.append(Trial("fig15_16", parameters, seed=0))
    return trials


def _gaps(profile: str) -> list[Trial]:
    sizes = _sizes(profile)
    planners, names = _several(profile, ("cen", "gco", *CRMGC_LABELS, "gcn2017", "mst-socp"))
    planners["misocp"] = {"time_limit": sizes["misocp_time_limit"]}
    return [
        Trial("gaps", {**_base(profile), "destroyed": k, "planners": planners, "method_names": names}, seed=rep)
        for k in sizes["gap_counts"]
        for rep in range(sizes["gap_reps"])
    ]


_SPECS = (
    ExperimentSpec("fig6", "Fig. 6", "Clusters of the virtual graph versus c",
                   "The VRG has more than one cluster for c < 1 and forms a CCN exactly at c = 1 (d_v = d_min).",
                   f"{_TRIALS}:virtual_clusters_trial", _fig6),
    ExperimentSpec("fig7", "Fig. 7", "GCO: k* and L_max versus eta (epsilon = 1)",
                   "k* drops as eta grows; L_max decreases slightly up to eta = 0.3 and grows beyond: eta* = 0.3.",
                   # Version 3: eq. (d_range) in the settled (swapped) reading.
                   f"{_TRIALS}:gco_eta_trial", _fig7, version="3"),
    ExperimentSpec("fig8", "Fig. 8", "GCO: k* and L_max versus epsilon (eta = 0.3)",
                   "For epsilon in [0, 1.5] k* drops and L_max grows; beyond 1.5 the GCO diverges: epsilon* = 1.",
                   f"{_TRIALS}:gco_epsilon_trial", _fig8, version="3"),
    ExperimentSpec("fig9", "Fig. 9", "Meta-learning loss of the mGCNs",
                   "The average meta-learning loss starts near 1000 and drops steadily to about 500.",
                   # Version 3: under the paper's and the authors' code's settings, each labelled.
                   f"{_TRIALS}:meta_training_trial", _fig9, version="3"),
    ExperimentSpec("fig10", "Fig. 10", "On-line loss from meta, pre-trained and random parameters (M = 50)",
                   "Meta parameters start near 570 (pre-trained 700, random 900) and end lowest.",
                   # Version 3: the paper's settings start from the shipped meta parameters; the
                   # authors' code's settings beside them.
                   f"{_TRIALS}:online_curves_trial", _fig10, version="3"),
    ExperimentSpec("fig11", "Fig. 11 and Fig. 17", "J_s versus the number of destroyed UAVs; on-line time",
                   "CR-MGC's average self-healing time is below every other algorithm's at every destroyed count; "
                   "its on-line time is of the same magnitude as HERO, CEN and SIDR and far below CSDS and GCN-2017.",
                   # Version 3: labelled trials; CR-MGC also with the shipped meta initialisation,
                   # under the paper's settings and under the authors' code's.
                   f"{_TRIALS}:one_off_trial", _fig11, version="3"),
    ExperimentSpec("fig12", "Fig. 12", "One destruction of 100 UAVs",
                   "11 clusters after the UED; the GCO gathers the RUAVs; CR-MGC's largest displacement is 170 m and "
                   "it connects first.",
                   # Version 3: methods keyed by label, with the CR-MGC variants of Fig. 11.
                   f"{_TRIALS}:single_destruction_trial", _fig12, version="3"),
    ExperimentSpec("fig15_16", "Figs. 13-16", "General UEDs: clusters versus time and J_c",
                   "CR-MGCM_glob and CR-MGCM reconnect fastest; their average J_c^G and J_c are the largest and "
                   "J_c / J_c^G = 0.311 / 0.317 = 98.11%.",
                   # Version 3: CR-MGCM under the paper's settings; the published variant plans
                   # with the authors' code's GCN settings.
                   f"{_TRIALS}:general_ued_trial", _general, version="3"),
    ExperimentSpec("gaps", "(ours)", "Optimality gaps against certified bounds and the best known plan",
                   "The paper claims CR-MGC minimises J_s (problem P1); it reports no optimality gap.",
                   # Version 3: the MISOCP planner runs the tree search too, and rows name the
                   # part of the solver that proved the bound. Version 4: CR-MGC under every
                   # setting of Fig. 11.
                   f"{_TRIALS}:optimality_gap_trial", _gaps, version="4"),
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
