"""Tests of the experiment specs and the cheap trial functions."""

from __future__ import annotations

import pytest

from usnet_opt.errors import InvalidParameterError
from validation.experiments import campaign_trials, experiment_specs, trial_registry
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
    fig8 = gco_epsilon_trial({**base, "epsilon_values": [1.0, 3.0], "eta": 0.3}, 0)
    assert fig8["reason"][1] == "diverged" and fig8["L_max_m"][1] is None


def test_one_off_trial_is_deterministic():
    parameters = {"n_uavs": 200, "swarm_seed": 0, "method": "cen", "options": {}, "destroyed": 100}
    first, second = one_off_trial(parameters, 3), one_off_trial(parameters, 3)
    for key in ("steps_to_connect", "max_displacement_m", "healed", "clusters_at_start"):
        assert first[key] == second[key]
    assert first["healed"] and first["clusters_at_start"] > 1
