"""Tests of the trial functions' labelled records (validation/experiments/trials.py), run for
real on tiny sizes: 200 UAVs with 180-190 destroyed (10-20 RUAVs), GCNs of width 8 and a few
episodes."""

from __future__ import annotations

import pytest

from validation.experiments.specs import METHOD_VARIANTS
from validation.experiments.trials import (
    general_ued_trial,
    meta_training_trial,
    one_off_trial,
    online_curves_trial,
    optimality_gap_trial,
    single_destruction_trial,
)

#: A GCN small enough for a test; every CR-MGC setting keeps its own other options.
TINY = {"width": 8, "episodes": 3}
BASE = {"n_uavs": 200, "swarm_seed": 0}


def _tiny(label: str) -> dict:
    return {**METHOD_VARIANTS[label].options, **TINY}


def test_one_off_record_carries_label_preset_and_initialisation():
    record = one_off_trial({**BASE, "method": "crmgc", "label": "crmgc-reference-code", "options": _tiny("crmgc-reference-code"),
                            "destroyed": 190}, 0)
    assert record["method"] == "crmgc" and record["label"] == "crmgc-reference-code"
    assert record["preset"] == "reference-code" and record["initialisation"] == "random"
    # no label: the method's name
    assert one_off_trial({**BASE, "method": "cen", "options": {}, "destroyed": 190}, 0)["label"] == "cen"


def test_single_destruction_keys_traces_by_label():
    methods = {"crmgc": TINY, "crmgc-reference-code": _tiny("crmgc-reference-code"), "cen": {}}
    record = single_destruction_trial({**BASE, "destroyed": 190, "methods": methods,
                                       "method_names": {"crmgc-reference-code": "crmgc"}, "trajectory_method": "crmgc"}, 0)
    assert set(record["traces"]) == set(methods)
    assert record["traces"]["crmgc-reference-code"]["method"] == "crmgc"
    assert record["traces"]["crmgc-reference-code"]["initialisation"] == "random"
    assert record["targets"] is not None


def test_gap_rows_named_by_label():
    planners = {"cen": {}, "crmgc": TINY, "crmgc-reference-code": _tiny("crmgc-reference-code")}
    record = optimality_gap_trial({**BASE, "destroyed": 190, "planners": planners,
                                   "method_names": {"crmgc-reference-code": "crmgc"}}, 0)
    rows = {row["planner"]: row for row in record["rows"]}
    assert set(rows) == set(planners)
    assert all("error" not in row for row in rows.values()), rows


def test_general_record_carries_method_and_label():
    label = "crmgcm-published"
    record = general_ued_trial({**BASE, "method": "crmgcm", "label": label, "options": _tiny(label), "scenario": "general-01",
                                "information": "monitoring", "monitoring_options": METHOD_VARIANTS[label].monitoring_options}, 0)
    assert record["method"] == "crmgcm" and record["label"] == label
    assert record["variant"] == "published" and record["preset"] == "reference-code"
    assert 0.0 <= record["J_c"] <= 1.0


@pytest.mark.parametrize(("label", "preset", "update"), [("crmgc-paper", "paper", "gradient"),
                                                          ("crmgc-reference-code", "reference-code", "adam-delta")])
def test_meta_training_record_names_its_setting(label, preset, update):
    record = meta_training_trial({"label": label, "preset": preset, "gcn": {"meta_update": update, "width": 8}, "n": 10,
                                  "episodes": 3}, 0)
    assert (record["label"], record["preset"], record["meta_update"]) == (label, preset, update)
    assert len(record["query_loss"]) == len(record["support_loss"]) == 3


def test_online_curves_from_a_meta_store(tmp_path):
    from usnet_opt.gcn.meta import meta_train
    from usnet_opt.gcn.presets import gcn_settings
    from usnet_opt.gcn.store import MetaStore

    gcn = {"width": 8, "episodes": 4}
    parameters = {**BASE, "destroyed": 190, "label": "crmgc-paper", "preset": "paper", "gcn": gcn, "meta_episodes": 2}
    settings = gcn_settings("paper", **gcn)
    store = MetaStore.create(tmp_path / "meta", settings=settings, seed=0)
    store.save(10, meta_train(10, settings=settings, seed=0, episodes=2).state)
    record = online_curves_trial({**parameters, "meta_store": str(tmp_path / "meta")}, 0)
    assert record["label"] == "crmgc-paper" and record["meta_source"] == f"store {tmp_path / 'meta'}"
    assert {"meta", "pretrained", "random"} <= set(record) and len(record["meta"]) == 5  # M = 4 episodes + the start
    # a store without this n: no meta curve, and the record says why
    MetaStore.create(tmp_path / "other", settings=settings, seed=0).save(11, meta_train(11, settings=settings, seed=0, episodes=2).state)
    with pytest.warns(UserWarning, match="no parameters for n = 10"):
        missing = online_curves_trial({**parameters, "meta_store": str(tmp_path / "other")}, 0)
    assert "meta" not in missing and "no parameters for n = 10" in missing["meta_source"]
    # no store: meta-trained in the trial
    assert online_curves_trial(parameters, 0)["meta_source"] == "meta-trained in the trial (2 episodes)"


@pytest.mark.parametrize("label", ["crmgc-meta", "crmgc-paper"])
def test_shipped_meta_initialisation_is_used(label):
    options = {**METHOD_VARIANTS[label].options, "episodes": 2}  # the shipped store fixes the width
    record = one_off_trial({**BASE, "method": "crmgc", "label": label, "options": options, "destroyed": 190}, 0)
    assert record["label"] == label and record["initialisation"] == "meta"
