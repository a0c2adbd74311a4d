"""Tests of the experiments' catalogue and trial builders (counts, labels and options of every
profile, shared trials, versions) and of the cheap trial functions."""

from __future__ import annotations

import importlib
from collections import Counter

import pytest

from usnet_opt.errors import InvalidParameterError
from validation.claims import claim_ids
from validation.experiments import (
    EXPERIMENTS,
    METHOD_VARIANTS,
    campaign_trials,
    check_experiment_names,
    experiment_names,
    record_type,
    trial_registry,
)
from validation.experiments.gco_sweep import gco_epsilon_trial, gco_eta_trial
from validation.experiments.one_off import one_off_trial
from validation.experiments.variants import CRMGC_LABELS
from validation.experiments.virtual_clusters import virtual_clusters_trial

NAMES = ["fig6", "fig7", "fig8", "fig9", "fig10", "fig11", "fig12", "fig15_16", "gaps", "scale", "mdsg", "morphica", "limits",
         "claims"]


def test_every_paper_figure_has_an_experiment():
    assert experiment_names() == NAMES
    assert set(trial_registry()) == set(NAMES)
    for spec in EXPERIMENTS:
        module, name = spec.function.split(":")
        assert callable(getattr(importlib.import_module(module), name)), spec.function
        # each experiment's trials come from its own module, which also holds its record type
        assert spec.record.__module__ == module and record_type(spec.name) is spec.record


def test_unknown_experiment_names_are_refused_with_the_known_ones():
    assert check_experiment_names(None) is None and check_experiment_names(("fig6",)) == ["fig6"]
    with pytest.raises(InvalidParameterError, match=r"experiment names from \['fig6', 'fig7', .*'claims'\]. Got \['nosuch'\]"):
        campaign_trials("quick", only=["fig11", "nosuch"])
    with pytest.raises(InvalidParameterError, match="a list of experiment names"):
        campaign_trials("quick", only="fig11")


def test_no_trial_is_keyed_by_its_profile():
    quick, paper = campaign_trials("quick"), campaign_trials("paper")
    assert not any("profile" in trial.parameters for trial in quick + paper)
    paper_keys = {trial.key for trial in paper}
    shared = Counter(trial.experiment for trial in quick if trial.key in paper_keys)
    # the seeds the profiles share at the same sizes: Figs. 6-8 at seeds 0-2, Fig. 11 and Figs. 13-16
    # (general-01) wherever the options agree (GCN-2017 runs fewer steps in the quick profile), the
    # scale sizes at seed 0, the MDSG slice, CEN's and MORPHICA's two N = 1,000 cases (the limits'
    # time limits differ), every claim of the quick profile
    assert shared == {"fig6": 12, "fig7": 12, "fig8": 12, "fig11": 110, "fig15_16": 14, "scale": 6, "mdsg": 8,
                      "morphica": 4, "claims": len(claim_ids(quick_only=True))}


def test_profiles_differ_in_size_and_keys_are_distinct():
    quick = campaign_trials("quick")
    paper = campaign_trials("paper")
    assert len(paper) > 10 * len(quick)
    assert len({trial.key for trial in quick}) == len(quick)
    fig11 = [t for t in paper if t.experiment == "fig11"]
    assert {t.parameters["destroyed"] for t in fig11} == set(range(10, 200, 10))
    assert len({t.seed for t in fig11}) == 100
    seeds = {}
    for trial in fig11:
        seeds.setdefault((trial.parameters["label"], trial.parameters["destroyed"]), []).append(trial.seed)
    # The paper's methods and MDSG-GC keep the paper's 100 repetitions; DEMD (a width-512 GCN per
    # instance) runs the first 10 seeds of each count, the instances every other label runs too.
    assert {len(found) for (label, _), found in seeds.items() if label != "demd"} == {100}
    assert {tuple(found) for (label, _), found in seeds.items() if label == "demd"} == {tuple(range(10))}
    assert {t.parameters["scenario"] for t in paper if t.experiment == "fig15_16"} == {f"general-{i:02d}" for i in range(1, 11)}


def test_unknown_profile():
    with pytest.raises(InvalidParameterError, match="'profile'"):
        campaign_trials("huge")


def test_hyper_parameter_trials_shapes():
    from usnet_opt.graph import number_of_clusters
    from validation.experiments.profiles import one_off_instance

    base = {"n_uavs": 200, "swarm_seed": 0, "destroyed": 100}
    fig6 = virtual_clusters_trial({**base, "c_values": [0.0, 1.0]}, 0)
    # c = 0 is the link graph itself (d_v = 120 m): exactly the clusters the UED left
    _, _, remaining = one_off_instance(base, 0)
    assert fig6["clusters"] == [number_of_clusters(remaining), 1] and fig6["clusters"][0] > 1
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
    for key in ("steps_to_connect", "J_s_m", "healed", "clusters_at_start"):
        assert first[key] == second[key]
    assert first["healed"] and first["clusters_at_start"] > 1


# -- method variants -------------------------------------------------------------------------
_ONE_OFF = {"crmgc", "crmgc-meta", "crmgc-paper", "crmgc-reference-code", "gcn2017", "hero", "sidr", "csds", "cen", "gco", "mst-socp",
            "mdsg-apf"}


def test_quick_profile_counts():
    counts = Counter(trial.experiment for trial in campaign_trials("quick"))
    claims = len(claim_ids())
    quick_claims = len(claim_ids(quick_only=True))
    # The checks that take more than a few CPU seconds run in the paper profile only: the N = 1,000
    # benchmark's three, and the six with a campaign or meta-training of their own.
    assert claims - quick_claims == 9
    assert set(claim_ids()) - set(claim_ids(quick_only=True)) >= {
        "fig11-crmgc-fastest", "fig17-online-time", "jc-ratio-98", "crmgc-minimises-js", "one-network-for-every-n",
        "fig10-meta-initialisation"}
    # Quick: 16 general-UED labels on the paper's Fig. 13-14 scenario alone.
    assert counts == {"fig6": 12, "fig7": 12, "fig8": 12, "fig9": 4, "fig10": 2, "fig11": 12 * 5 * 2, "fig12": 1, "fig15_16": 16, "gaps": 3,
                      "scale": 3 * 2, "mdsg": 4 * 2, "morphica": 2 * 2, "limits": 2, "claims": quick_claims}
    paper = Counter(trial.experiment for trial in campaign_trials("paper"))
    assert paper == {"fig6": 400, "fig7": 400, "fig8": 400, "fig9": 12, "fig10": 20, "fig11": 13 * 19 * 100 + 19 * 10,
                     "fig12": 1, "fig15_16": 10 * 2 * 8, "gaps": 50, "scale": 5 * 2 * 3,
                     "mdsg": 8 * (17 + 43 + 17 * 50) + 19 * 10, "morphica": 8 * 19 * 50, "limits": 19 * 50,
                     "claims": claims}
    assert Counter(t.experiment for t in campaign_trials("quick", only=["fig12", "claims"])) == {"fig12": 1, "claims": quick_claims}


def test_changed_records_are_versioned():
    versions = {spec.name: spec.version for spec in EXPERIMENTS}
    # bumped with each record that changed shape (fig6-8: destroyed count; fig10: a missing
    # start is None; fig11: horizon, meta store, bound; fig15_16: events, horizon; gaps: typed rows, trace,
    # controllers flown with the destruction known, the MISOCP's merges and proof round, SCIP's
    # reports and settings; mdsg: the logs' numbers of each case; claims: as gaps' MISOCP; fig10,
    # fig11, fig12, fig15_16, gaps, mdsg, morphica, claims: CR-MGC's on-line training of issue 30;
    # fig11, gaps, mdsg, morphica again: MDSG-GC's and DEMD's plans of issue 30; every experiment
    # with a swarm but morphica and limits, which had them: the instance's hashes of issue 31)
    assert versions == {"fig6": "4", "fig7": "5", "fig8": "5", "fig9": "3", "fig10": "6", "fig11": "9", "fig12": "6",
                        "fig15_16": "7", "gaps": "13", "scale": "2", "mdsg": "6", "morphica": "4", "limits": "1",
                        "claims": "6"}
    for trial in campaign_trials("quick"):
        assert trial.version == versions[trial.experiment]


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
    # 5 counts x 2 seeds for every label: the benchmark view compares methods on the instances all ran
    assert set(by_label) == _ONE_OFF and set(by_label.values()) == {10}
    for trial in fig11:
        label = trial.parameters["label"]
        variant = METHOD_VARIANTS.get(label)
        assert trial.parameters["method"] == (variant.method if variant else label)
        if variant:
            assert trial.parameters["options"] == variant.options


def test_fig12_and_gaps_run_every_crmgc_setting():
    (fig12,) = campaign_trials("quick", only=["fig12"])
    # Fig. 12 is the paper's: its methods, not the field's newer ones.
    assert set(fig12.parameters["methods"]) == _ONE_OFF - {"mst-socp", "mdsg-apf"}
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
    assert set(labels.values()) == {1}  # the quick profile's one scenario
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


def test_a_method_restricted_campaign_runs_the_comparisons_for_those_methods_only():
    from collections import Counter

    from validation.experiments import campaign_trials

    trials = campaign_trials("quick", methods=["hero", "crmgc-paper"])
    counts = Counter(trial.experiment for trial in trials)
    # fig11: 5 destroyed counts x 2 repetitions per label; fig15_16: 1 scenario x 2 information
    # models per label (CR-MGC, a planner, is flown as a controller); the gap study keeps the MISOCP;
    # the N = 1,000 benchmark: one case at 2 destroyed counts per label (its limits are not a method).
    assert counts == {"fig11": 20, "fig15_16": 4, "gaps": 3, "fig12": 1, "morphica": 4}
    assert {t.parameters["label"] for t in trials if t.experiment == "fig11"} == {"hero", "crmgc-paper"}
    (fig12,) = [t for t in trials if t.experiment == "fig12"]
    assert set(fig12.parameters["methods"]) == {"hero", "crmgc-paper"} and fig12.parameters["trajectory_method"] == "hero"
    assert all(set(t.parameters["planners"]) == {"hero", "crmgc-paper", "misocp"} for t in trials if t.experiment == "gaps")
    # --only still decides which experiments run.
    assert Counter(t.experiment for t in campaign_trials("quick", methods=["cen"], only=["fig6", "fig11"])) == {
        "fig6": 12, "fig11": 10}


def test_unknown_or_malformed_method_lists_are_refused():
    from validation.experiments import campaign_trials

    with pytest.raises(InvalidParameterError, match="'methods' parameter of campaign_trials.*Got \\['nosuch'\\]"):
        campaign_trials("quick", methods=["cen", "nosuch"])
    with pytest.raises(InvalidParameterError, match="non-empty list"):
        campaign_trials("quick", methods="cen")


def test_the_quick_notes_give_both_profiles_sizes_and_a_tag_names_its_profile():
    from validation.experiments.claims import claims_left_out
    from validation.experiments.profiles import profile_of_tag, quick_size_notes

    notes = quick_size_notes()
    # one line per group of experiments; each sized one gives the paper profile's size beside the quick one
    assert len(notes) == 7 and all("(paper profile: " in line for line in notes[:-1])
    (one_off,) = [line for line in notes if line.startswith("Figs. 11 and 17")]
    assert "x 2 seeds (paper profile: 19 counts x 100 seeds (demd 10))" in one_off
    assert notes[2] == "Fig. 10: 1 instance per setting (paper profile: 10)."
    assert "x 1 seed, the MISOCP within 5 s" in notes[5] and "5 counts x 10 seeds, 60 s" in notes[5]
    assert claims_left_out("paper") == [] and set(claims_left_out("quick")) == set(claim_ids()) - set(claim_ids(quick_only=True))
    with pytest.raises(InvalidParameterError, match="'profile' parameter of claims_left_out"):
        claims_left_out("smoke")
    assert [profile_of_tag(tag) for tag in ("quick", "quick [methods: hero] [slice 0.5]", "paper [slice 0.25]")] == [
        "quick", "quick", "paper"]
    assert [profile_of_tag(tag) for tag in ("quickly", "mine [methods: hero]", "", None, 3)] == [None] * 5
