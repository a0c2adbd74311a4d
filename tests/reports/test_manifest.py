"""manifest.json next to index.html (issue 19): its fields, instance hashes that an independent
recomputation reproduces, and its sha256 printed in the report."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from reports.html import build_report
from reports.manifest import INSTANCE_KINDS, MANIFEST_NAME, destroyed_sha256, instance_hashes, positions_sha256
from tests.reports.conftest import PROFILE
from validation.experiments import experiment_names
from validation.experiments.profiles import initial_swarm, one_off_instance


@pytest.fixture(scope="module")
def report(fixture_store, tmp_path_factory):
    # Two experiments keep the page quick; the manifest lists their trials only.
    out = tmp_path_factory.mktemp("manifest-report")
    paths = build_report(fixture_store, out, profile=PROFILE, only=["fig11", "fig15_16"])
    return out, paths, json.loads((out / MANIFEST_NAME).read_text(encoding="utf-8"))


def test_fields(report, fixture_store, fixture_records):
    _, _, manifest = report
    assert manifest["profile"] == PROFILE and manifest["only"] == ["fig11", "fig15_16"]
    assert manifest["store"]["path"] == str(fixture_store.resolve())
    chosen = [r for r in fixture_records if r["experiment"] in ("fig11", "fig15_16")]
    assert manifest["store"]["trials"] == len(chosen) and manifest["store"]["failed"] == 1
    assert manifest["git_commit"]["trials"] == {str(r["git_commit"]): len(chosen) for r in chosen[:1]}
    versions = manifest["package_versions"]["report"]
    assert {"usnet-opt", "numpy", "scipy", "torch", "cvxpy", "pyscipopt", "clarabel", "casadi"} <= set(versions)
    machine = manifest["machine"]["report"]
    assert machine["cpu_count"] >= 1 and machine["memory_bytes"] > 0 and machine["system"]
    assert {(i["key"], i["seed"], i["status"]) for i in manifest["instances"]} == {
        (r["key"], r["seed"], r["status"]) for r in chosen
    }


def test_one_off_hashes_are_reproduced_from_the_stated_encoding(report, fixture_records):
    _, _, manifest = report
    by_key = {r["key"]: r for r in fixture_records}
    entry = next(i for i in manifest["instances"] if i["experiment"] == "fig11" and i["status"] == "ok")
    record = by_key[entry["key"]]
    swarm, destroyed, remaining = one_off_instance(record["parameters"], record["seed"])
    assert entry["destroyed_sha256"] == hashlib.sha256(np.sort(destroyed).astype("<i8").tobytes()).hexdigest()
    assert entry["positions_sha256"] == hashlib.sha256(np.ascontiguousarray(remaining, dtype="<f8").tobytes()).hexdigest()
    assert entry["swarm_sha256"] == positions_sha256(swarm)
    assert entry["n_destroyed"] == len(destroyed) == record["metrics"]["destroyed"]
    # Another seed is another instance.
    other = one_off_instance(record["parameters"], record["seed"] + 1)[1]
    assert destroyed_sha256(other) != entry["destroyed_sha256"]


def test_general_ued_hashes_the_swarm_and_the_uavs_its_events_destroyed(report, fixture_records):
    from usnet_opt.sim import scenario_by_name, simulate

    _, _, manifest = report
    by_key = {r["key"]: r for r in fixture_records}
    entry = next(i for i in manifest["instances"]
                 if i["experiment"] == "fig15_16" and by_key[i["key"]]["parameters"]["label"] == "cen")
    stored = by_key[entry["key"]]
    parameters = stored["parameters"]
    assert entry["positions_sha256"] == entry["swarm_sha256"] == positions_sha256(initial_swarm(parameters))
    assert entry["kind"] == "general" and entry["destroyed_sha256"] == stored["metrics"]["destroyed_sha256"]
    # Independently: fly the same run and hash what its events destroyed.
    result = simulate(initial_swarm(parameters), "cen", scenario=scenario_by_name(parameters["scenario"]),
                      seed=stored["seed"], horizon=parameters["horizon"], information=parameters["information"])
    destroyed = [i for _, indices in result.events for i in indices]
    assert entry["destroyed_sha256"] == destroyed_sha256(destroyed) and entry["n_destroyed"] == len(destroyed)


def test_report_prints_the_manifests_hash_and_links_the_data(report):
    out, paths, manifest = report
    digest = hashlib.sha256((out / MANIFEST_NAME).read_bytes()).hexdigest()
    text = paths.html.read_text(encoding="utf-8")
    assert f'<code class="manifest-sha256">{digest}</code>' in text
    assert 'href="instances/fig11.csv"' in text and 'href="instances/fig15_16.parquet"' in text
    assert set(manifest["data_files"]) == {"instances/fig11.csv", "instances/fig11.parquet",
                                           "instances/fig15_16.csv", "instances/fig15_16.parquet"}
    for name, sha in manifest["data_files"].items():
        assert hashlib.sha256((out / name).read_bytes()).hexdigest() == sha


def test_rendering_again_writes_the_same_manifest(report, fixture_store, tmp_path):
    out, _, _ = report
    from reports.manifest import write_report_data

    again = write_report_data(fixture_store, tmp_path, profile=PROFILE, only=["fig11", "fig15_16"])
    data = json.loads((tmp_path / MANIFEST_NAME).read_text(encoding="utf-8"))
    data["store"], first = None, json.loads((out / MANIFEST_NAME).read_text(encoding="utf-8"))
    first["store"] = None
    assert data == first
    assert again["manifest_sha256"] == hashlib.sha256((out / MANIFEST_NAME).read_bytes()).hexdigest()


def test_every_experiment_has_an_instance_kind():
    assert set(INSTANCE_KINDS) == set(experiment_names())
    assert set(INSTANCE_KINDS.values()) <= {"one-off", "general", "scale", "mdsg", "stored", "none"}


def test_the_manifest_reads_the_hashes_its_trials_stored_and_rebuilds_no_instance(fixture_records):
    """Every ok trial of an experiment with a swarm stored its instance's hashes; the manifest gives
    those, and a record without them (a failed trial) is listed with the reason, not rebuilt."""
    import reports.manifest as manifest

    kinds = manifest.instance_kinds()
    for record in (r for r in fixture_records if r["status"] == "ok"):
        entry = instance_hashes(record["experiment"], record["parameters"], record["seed"], record["metrics"])
        if kinds[record["experiment"]] == "none":
            assert entry["swarm_sha256"] is None
            continue
        stored = record["metrics"].get("instance") or record["metrics"]
        assert [entry[name] for name in ("swarm_sha256", "positions_sha256", "destroyed_sha256")] == [
            stored["swarm_sha256"], stored["positions_sha256"], stored["destroyed_sha256"]], record["experiment"]
    failed = instance_hashes("fig11", {"destroyed": 10}, 0, None)
    assert failed["swarm_sha256"] is None and "stored no hashes" in failed["error"]
    source = open(manifest.__file__, encoding="utf-8").read()
    for builder in ("one_off_instance", "initial_swarm", "scale_instance", "mdsg_instance"):
        assert builder not in source


def test_scale_and_mdsg_trials_hash_the_instances_they_flew():
    from usnet_opt.sim.mdsg_instances import mdsg_cases
    from validation.experiments.base import InstanceHashes
    from validation.experiments.mdsg_logs import mdsg_instance
    from validation.experiments.scale import scale_instance

    swarm, lost, remaining = scale_instance(300, 0.9, 4)
    hashes = InstanceHashes.of(swarm, lost, remaining)
    assert (hashes.swarm_sha256, hashes.positions_sha256, hashes.destroyed_sha256, hashes.n_destroyed) == (
        positions_sha256(swarm), positions_sha256(remaining), destroyed_sha256(lost), 270)
    case = mdsg_cases(10)[0]
    found, swarm, remaining = mdsg_instance(10, case.case)
    hashes = InstanceHashes.of(swarm, found.destroyed, remaining)
    assert hashes.n_destroyed == 10 and hashes.destroyed_sha256 == case.destroyed_sha256 == destroyed_sha256(case.destroyed)


def test_encodings():
    assert destroyed_sha256([5, 2, 9]) == hashlib.sha256(np.array([2, 5, 9], dtype="<i8").tobytes()).hexdigest()
    positions = np.arange(6.0).reshape(2, 3)
    assert positions_sha256(positions) == hashlib.sha256(positions.astype("<f8").tobytes()).hexdigest()
    assert positions_sha256(positions) != positions_sha256(positions[::-1])
