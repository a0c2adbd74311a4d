"""Tests of the experiment specs (counts, labels and options of every profile) and the cheap trial functions."""

from __future__ import annotations

from collections import Counter

import pytest

from usnet_opt.errors import InvalidParameterError
from validation.experiments import campaign_trials, experiment_specs, trial_registry
from validation.experiments.specs import CRMGC_LABELS, METHOD_VARIANTS
from validation.experiments.trials import gco_epsilon_trial, gco_eta_trial, one_off_trial, virtual_clusters_trial


def test_every_paper_figure_has_an_experiment():
    names = {spec.name for spec in experiment_specs("quick")}
    assert {"fig6", "fig7", "fig8", "fig9", "fig10", "fig11", "fig12", "fig15_16", "gaps"} <= names
    assert set(trial_registry()) == names


def test_profiles_differ_in_size_and_keys_are_distinct():
    quick = campaign_trials("quick")
    paper = campaign_trials("paper")
    assert len(paper) > 10 * len(quick)
    assert len({trial.key for trial in quick}) == len(quick)
    fig11 = [t for t in paper if t.experiment == "fig11"]
    assert {t.parameters["destroyed"] for t in fig11} == set(range(10, 200, 10))
    assert len({t.seed for t in fig11}) == 100
    assert {t.parameters["scenario"] for t in paper if t.experiment == "fig15_16"} == {f"general-{i:02d}" for i in range(1, 11)}


def test_unknown_profile():
    with pytest.raises(InvalidParameterError, match="'profile'"):
        campaign_trials("huge")


def test_hyper_parameter_trials_shapes():
    base = {"n_uavs": 200, "swarm_seed": 0, "destroyed": 100}
    fig6 = virtual_clusters_trial({**base, "c_values": [0.0, 1.0]}, 0)
    assert fig6["clusters"][1] == 1 and fig6["clusters"][0] >= 1
    fig7 = gco_eta_trial({**base, "eta_values": [0.3, 1.0], "epsilon": 1.0}, 0)
    assert len(fig7["k_star"]) == 2 and all(k is not None for k in fig7["k_star"])
    assert fig7["eta_reading"] == "swapped" and fig7["k_star"][0] >= fig7["k_star"][1]
    # The printed reading mirrors the sweep: its eta = 0.7 is the swapped eta = 0.3.
    printed = gco_eta_trial({**base, "eta_values": [0.7], "epsilon": 1.0, "eta_reading": "printed"}, 0)
    assert printed["eta_reading"] == "printed" and printed["k_star"][0] == fig7["k_star"][0]
    fig8 = gco_epsilon_trial({**base, "epsilon_values": [1.0, 3.0], "eta": 0.3}, 0)
    assert fig8["reason"][1] == "diverged" and fig8["L_max_m"][1] is None


def test_one_off_trial_is_deterministic():
    parameters = {"n_uavs": 200, "swarm_seed": 0, "method": "cen", "options": {}, "destroyed": 100}
    first, second = one_off_trial(parameters, 3), one_off_trial(parameters, 3)
    for key in ("steps_to_connect", "max_displacement_m", "healed", "clusters_at_start"):
        assert first[key] == second[key]
    assert first["healed"] and first["clusters_at_start"] > 1


# -- method variants -------------------------------------------------------------------------
_ONE_OFF = {"crmgc", "crmgc-meta", "crmgc-paper", "crmgc-reference-code", "gcn2017", "hero", "sidr", "csds", "cen", "gco", "mst-socp"}


def test_quick_profile_counts():
    counts = Counter(trial.experiment for trial in campaign_trials("quick"))
    assert counts == {"fig6": 12, "fig7": 12, "fig8": 12, "fig9": 4, "fig10": 4, "fig11": 110, "fig12": 1, "fig15_16": 48, "gaps": 6}
    paper = Counter(trial.experiment for trial in campaign_trials("paper"))
    assert paper["fig11"] == 11 * 19 * 100 and paper["fig15_16"] == 10 * 2 * 8 and paper["fig9"] == 12 and paper["fig10"] == 20


def test_changed_specs_are_versioned():
    versions = {spec.name: spec.version for spec in experiment_specs("quick")}
    assert {name: versions[name] for name in ("fig9", "fig10", "fig11", "fig12", "fig15_16")} == dict.fromkeys(
        ("fig9", "fig10", "fig11", "fig12", "fig15_16"), "3")
    assert versions["gaps"] == "4"


def test_variant_labels_and_options():
    assert METHOD_VARIANTS["crmgc"].options == {}
    assert METHOD_VARIANTS["crmgc-meta"].options == {"meta_store": "shipped"}
    assert METHOD_VARIANTS["crmgc-paper"].options == {"preset": "paper", "meta_store": "shipped"}
    assert METHOD_VARIANTS["crmgc-reference-code"].options == {"preset": "reference-code"}
    for method in ("crmgcm", "crmgcm-glob"):
        assert METHOD_VARIANTS[f"{method}-paper"].options == {"preset": "paper", "meta_store": "shipped"}
        published = METHOD_VARIANTS[f"{method}-published"]
        assert published.options == {"variant": "published", "preset": "reference-code"}
        assert published.monitoring_options == {"ghost_relays": True}
    for label, variant in METHOD_VARIANTS.items():
        assert label == variant.method or label == f"{variant.method}-{variant.setting}"


def test_every_variant_builds(tmp_path):
    from usnet_opt.methods.registry import get_method

    for variant in METHOD_VARIANTS.values():
        options = dict(variant.options)
        if options.get("meta_store") == "shipped":
            options["meta_store"] = str(tmp_path)  # the shipped store may not have landed; the options still fit
        assert get_method(variant.method, **options).name == variant.method


def test_one_off_trials_per_label():
    fig11 = campaign_trials("quick", only=["fig11"])
    by_label = Counter(trial.parameters["label"] for trial in fig11)
    assert set(by_label) == _ONE_OFF and set(by_label.values()) == {10}
    for trial in fig11:
        label = trial.parameters["label"]
        variant = METHOD_VARIANTS.get(label)
        assert trial.parameters["method"] == (variant.method if variant else label)
        if variant:
            assert trial.parameters["options"] == variant.options


def test_fig12_and_gaps_run_every_crmgc_setting():
    (fig12,) = campaign_trials("quick", only=["fig12"])
    assert set(fig12.parameters["methods"]) == _ONE_OFF - {"mst-socp"}
    assert fig12.parameters["method_names"] == {label: "crmgc" for label in CRMGC_LABELS if label != "crmgc"}
    assert fig12.parameters["methods"]["crmgc-paper"] == {"preset": "paper", "meta_store": "shipped"}
    for trial in campaign_trials("quick", only=["gaps"]):
        assert set(CRMGC_LABELS) <= set(trial.parameters["planners"])
        assert trial.parameters["method_names"] == {label: "crmgc" for label in CRMGC_LABELS if label != "crmgc"}


def test_general_trials_run_crmgcm_under_three_settings():
    general = campaign_trials("quick", only=["fig15_16"])
    labels = Counter((trial.parameters["information"], trial.parameters["label"]) for trial in general)
    assert {label for (information, label) in labels if information == "monitoring" and "crmgcm" in label} == {
        "crmgcm", "crmgcm-paper", "crmgcm-published"}
    assert {label for (information, label) in labels if information == "global" and "crmgcm" in label} == {
        "crmgcm-glob", "crmgcm-glob-paper", "crmgcm-glob-published"}
    assert set(labels.values()) == {3}  # every scenario
    for trial in general:
        p = trial.parameters
        ghost = p.get("monitoring_options") == {"ghost_relays": True}
        assert ghost == (p["label"] == "crmgcm-published")  # ghost relays: the published variant, monitoring only
        if p["label"].endswith("-published"):
            assert p["options"] == {"variant": "published", "preset": "reference-code"}


def test_figs_9_10_under_both_settings():
    fig9 = campaign_trials("quick", only=["fig9"])
    assert {(t.parameters["label"], t.parameters["preset"], t.parameters["gcn"]["meta_update"]) for t in fig9} == {
        ("crmgc-paper", "paper", "gradient"), ("crmgc-reference-code", "reference-code", "adam-delta")}
    assert {t.parameters["n"] for t in fig9} == {20, 100}
    paper9 = campaign_trials("paper", only=["fig9"])
    assert {(t.parameters["preset"], t.parameters["episodes"]) for t in paper9} == {("paper", 400), ("reference-code", 500)}
    fig10 = {t.parameters["label"]: t.parameters for t in campaign_trials("quick", only=["fig10"])}
    assert fig10["crmgc-paper"]["meta_store"] == "shipped" and fig10["crmgc-paper"]["online_episodes"] == 50
    # the authors' code: meta-trained in the trial, its own M and early stop
    assert "meta_store" not in fig10["crmgc-reference-code"] and "online_episodes" not in fig10["crmgc-reference-code"]
    assert fig10["crmgc-reference-code"]["preset"] == "reference-code"
