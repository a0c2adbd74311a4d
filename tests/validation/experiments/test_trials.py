"""Tests of the trial functions' labelled records (one module per experiment under
validation/experiments), run for real on tiny sizes: 200 UAVs with 180-190 destroyed (10-20
RUAVs), GCNs of width 8 and a few episodes. Every record must read back as its experiment's
``Record``."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from validation.experiments import METHOD_VARIANTS, ExperimentRecord, RecordSchemaError
from validation.experiments import gap_study, general_ued, meta_learning, one_off, online_curves, single_destruction
from validation.experiments.gap_study import optimality_gap_trial
from validation.experiments.general_ued import general_ued_trial
from validation.experiments.meta_learning import meta_training_trial
from validation.experiments.one_off import one_off_trial
from validation.experiments.online_curves import online_curves_trial
from validation.experiments.single_destruction import single_destruction_trial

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
    assert record["plan_connected"] is True and record["plan_time_s"] > 0 and record["horizon"] == 450
    assert one_off.Record.from_dict(record).to_dict() == record
    # no label: the method's name; a controller has no plan
    controller = one_off_trial({**BASE, "method": "cen", "options": {}, "destroyed": 190}, 0)
    assert controller["label"] == "cen" and controller["plan_connected"] is None and controller["preset"] is None


def test_single_destruction_keys_traces_by_label():
    methods = {"crmgc": TINY, "crmgc-reference-code": _tiny("crmgc-reference-code"), "cen": {}}
    record = single_destruction_trial({**BASE, "destroyed": 190, "methods": methods,
                                       "method_names": {"crmgc-reference-code": "crmgc"}, "trajectory_method": "crmgc"}, 0)
    assert set(record["traces"]) == set(methods)
    assert record["traces"]["crmgc-reference-code"]["method"] == "crmgc"
    assert record["traces"]["crmgc-reference-code"]["initialisation"] == "random"
    assert record["targets"] is not None and len(record["targets"]) == len(record["remaining"]) == 10
    typed = single_destruction.Record.from_dict(record)
    assert isinstance(typed.traces["cen"], single_destruction.Trace) and typed.to_dict() == record


def test_gap_rows_named_by_label():
    planners = {"cen": {}, "crmgc": TINY, "crmgc-reference-code": _tiny("crmgc-reference-code")}
    record = optimality_gap_trial({**BASE, "destroyed": 190, "planners": planners,
                                   "method_names": {"crmgc-reference-code": "crmgc"}}, 0)
    rows = {row["planner"]: row for row in record["rows"]}
    assert set(rows) == set(planners)
    assert all(row["error"] is None for row in rows.values()), rows
    typed = gap_study.Record.from_dict(record)
    assert all(isinstance(row, gap_study.GapRow) for row in typed.rows) and typed.to_dict() == record


def test_general_record_carries_method_and_label():
    label = "crmgcm-published"
    record = general_ued_trial({**BASE, "method": "crmgcm", "label": label, "options": _tiny(label), "scenario": "general-01",
                                "information": "monitoring", "monitoring_options": METHOD_VARIANTS[label].monitoring_options}, 0)
    assert record["method"] == "crmgcm" and record["label"] == label
    assert record["variant"] == "published" and record["preset"] == "reference-code"
    assert 0.0 <= record["J_c"] <= 1.0
    # the destructions as applied are in the record: general-01's six events over 450 steps
    assert record["horizon"] == 450 and record["events"] == [[10, 50], [90, 8], [100, 9], [131, 7], [230, 20], [310, 1]]
    assert general_ued.Record.from_dict(record).events[0] == (10, 50)


@pytest.mark.parametrize(("label", "preset", "update"), [("crmgc-paper", "paper", "gradient"),
                                                          ("crmgc-reference-code", "reference-code", "adam-delta")])
def test_meta_training_record_names_its_setting(label, preset, update):
    record = meta_training_trial({"label": label, "preset": preset, "gcn": {"meta_update": update, "width": 8}, "n": 10,
                                  "episodes": 3}, 0)
    assert (record["label"], record["preset"], record["meta_update"]) == (label, preset, update)
    assert len(record["query_loss"]) == len(record["support_loss"]) == 3
    assert meta_learning.Record.from_dict(record).n == 10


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
    assert missing["meta"] is None and "no parameters for n = 10" in missing["meta_source"]
    assert online_curves.Record.from_dict(missing).meta is None
    # no store: meta-trained in the trial
    assert online_curves_trial(parameters, 0)["meta_source"] == "meta-trained in the trial (2 episodes)"


@pytest.mark.parametrize("label", ["crmgc-meta", "crmgc-paper"])
def test_shipped_meta_initialisation_is_used(label):
    options = {**METHOD_VARIANTS[label].options, "episodes": 2}  # the shipped store fixes the width
    record = one_off_trial({**BASE, "method": "crmgc", "label": label, "options": options, "destroyed": 190}, 0)
    assert record["label"] == label and record["initialisation"] == "meta"


@dataclass(frozen=True)
class _Nested(ExperimentRecord):
    """A record with every kind of field the experiments' records use."""

    name: str
    values: tuple[float, ...]
    pairs: tuple[tuple[int, int], ...]
    optional: tuple[int, ...] | None
    by_key: dict[str, gap_study.GapRow]
    info: dict


def test_record_round_trip_and_strictness():
    row = gap_study.GapRow("cen", 1.0, True, 0.1, None, None, 0.5, "mst", 1.0, "cen", 2.0, 0.0, None, None, None, None)
    record = _Nested("x", (1.0, 2.5), ((1, 2),), None, {"a": row}, {"k": [1]})
    data = record.to_dict()
    assert data == {"name": "x", "values": [1.0, 2.5], "pairs": [[1, 2]], "optional": None, "by_key": {"a": row.to_dict()},
                    "info": {"k": [1]}}
    assert _Nested.from_dict(data) == record
    with pytest.raises(RecordSchemaError, match=r"missing: \['info'\]; unknown: \['extra'\]"):
        _Nested.from_dict({**{k: v for k, v in data.items() if k != "info"}, "extra": 1})
    with pytest.raises(RecordSchemaError, match="gap_study.GapRow record must have the fields .*missing: \\['planner'\\]"):
        _Nested.from_dict({**data, "by_key": {"a": {k: v for k, v in row.to_dict().items() if k != "planner"}}})
    with pytest.raises(RecordSchemaError, match="must hold 2 values"):
        _Nested.from_dict({**data, "pairs": [[1, 2, 3]]})
    with pytest.raises(RecordSchemaError, match="must be a mapping"):
        _Nested.from_dict([1, 2])
