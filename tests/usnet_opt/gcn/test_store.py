import json

import numpy as np
import pytest
import torch

from usnet_opt.errors import DataFileError, InvalidParameterError
from usnet_opt.gcn.model import build_model
from usnet_opt.gcn.presets import gcn_settings
from usnet_opt.gcn.store import MetaStore, expected_shapes

S = gcn_settings(width=6, layers=3)


@pytest.fixture
def store(tmp_path):
    s = MetaStore.create(tmp_path / "meta", settings=S, seed=0)
    s.save(7, build_model(S, seed=1).state_dict())
    return s


def test_roundtrip(store):
    loaded = MetaStore.open(store.directory).load(7, settings=S)
    original = build_model(S, seed=1).state_dict()
    assert set(loaded) == set(original)
    for name in original:
        torch.testing.assert_close(loaded[name], original[name])
    assert store.has(7) and not store.has(8)
    assert store.load(8, settings=S) is None
    manifest = json.loads((store.directory / "manifest.json").read_text())
    assert manifest["width"] == 6 and manifest["layers"] == 3 and manifest["preset"] == "fair"
    assert manifest["seed"] == 0 and manifest["version"] == 1
    assert len(manifest["entries"]["n007"]["sha256"]) == 64
    # No pickles: the tensor file is safetensors (8-byte header length, then JSON).
    raw = (store.directory / "n007.safetensors").read_bytes()
    header = int.from_bytes(raw[:8], "little")
    assert json.loads(raw[8 : 8 + header])["__metadata__"]["format"] == "usnet-opt-gcn-meta"


def test_tampering_is_detected(store):
    path = store.directory / "n007.safetensors"
    data = bytearray(path.read_bytes())
    data[-1] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(DataFileError, match="sha256"):
        MetaStore.open(store.directory).load(7, settings=S)


def test_settings_mismatch_is_refused(store):
    with pytest.raises(DataFileError, match="width"):
        store.load(7, settings=S.with_changes(width=8))
    with pytest.raises(DataFileError, match="output"):
        store.load(7, settings=S.with_changes(output="displacement"))


def test_shapes_mismatch_is_refused(store):
    # A file with the right hash but the wrong tensors (e.g. written by another tool).
    store.save(7, build_model(S.with_changes(width=4), seed=0).state_dict())
    with pytest.raises(DataFileError, match="needs"):
        store.load(7, settings=S)


def test_bad_manifests(tmp_path, store):
    with pytest.raises(DataFileError, match="missing"):
        MetaStore.open(tmp_path / "nothing")
    manifest = json.loads((store.directory / "manifest.json").read_text())
    manifest["version"] = 99
    (store.directory / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(DataFileError, match="version"):
        MetaStore.open(store.directory)
    (store.directory / "manifest.json").write_text("{not json")
    with pytest.raises(DataFileError, match="JSON"):
        MetaStore.open(store.directory)


def test_create_refuses_other_settings_and_resumes_same(store):
    again = MetaStore.create(store.directory, settings=S, seed=0)
    assert again.has(7)
    with pytest.raises(DataFileError, match="seed"):
        MetaStore.create(store.directory, settings=S, seed=1)
    with pytest.raises(DataFileError, match="width"):
        MetaStore.create(store.directory, settings=S.with_changes(width=9), seed=0)


def test_missing_file_is_reported(store):
    (store.directory / "n007.safetensors").unlink()
    with pytest.raises(DataFileError, match="missing"):
        store.load(7, settings=S)


def test_shared_and_bucket_keys(tmp_path):
    shared = MetaStore.create(tmp_path / "s", settings=S, seed=0, mode="shared")
    assert shared.key_for(3) == shared.key_for(150) == "shared"
    buckets = MetaStore.create(tmp_path / "b", settings=S, seed=0, mode="buckets", buckets=[(2, 50), (51, 200)])
    assert buckets.key_for(50) == "b002-050" and buckets.key_for(51) == "b051-200" and buckets.key_for(201) is None


def test_expected_shapes():
    assert expected_shapes(width=5, layers=2, bias=False) == {"layers.0.weight": [3, 5], "layers.1.weight": [5, 3]}


def test_deterministic_bytes(tmp_path):
    # Identical tensors give identical files (and sha256), run after run.
    state = build_model(S, seed=1).state_dict()
    digests = []
    for name in ("a", "b"):
        s = MetaStore.create(tmp_path / name, settings=S, seed=0)
        s.save(7, state)
        digests.append(s.manifest["entries"]["n007"]["sha256"])
    assert digests[0] == digests[1]
    assert (tmp_path / "a" / "n007.safetensors").stat().st_mode & 0o044 == 0o044  # readable by others


def test_coverage_of_each_mode(tmp_path):
    per_n = MetaStore.create(tmp_path / "p", settings=S, seed=0)
    assert per_n.coverage() == [] and per_n.describe_coverage() == "no n (the store is empty)"
    for n in (3, 4, 5, 9):
        per_n.save(n, build_model(S, seed=n).state_dict(), n_range=[n, n])
    assert per_n.coverage() == [[3, 5], [9, 9]] and per_n.describe_coverage() == "n = 3..5, 9"
    shared = MetaStore.create(tmp_path / "s", settings=S, seed=0, mode="shared")
    shared.save(2, build_model(S).state_dict(), key="shared", n_range=[2, 50])
    # A shared initialisation serves the n range it was trained for, not every n.
    assert shared.has(2) and shared.has(50) and not shared.has(51)
    assert shared.load(51, settings=S) is None and shared.load(50, settings=S) is not None
    assert shared.describe_coverage() == "n = 2..50"


def test_annotate_records_provenance_but_not_over_the_store_fields(store):
    store.annotate(command="usnet-opt meta-train ...", wall_time_s=1.5)
    manifest = MetaStore.open(store.directory).manifest
    assert manifest["command"] == "usnet-opt meta-train ..." and manifest["wall_time_s"] == 1.5
    with pytest.raises(InvalidParameterError, match="'field'"):
        store.annotate(entries={})


# -- the shipped store (package data) ------------------------------------------------------------

def test_shipped_store_loads_and_its_sha256_verifies():
    import hashlib

    from usnet_opt.gcn.store import shipped_store_path

    path = shipped_store_path()
    assert path.parts[-3:] == ("gcn", "data", "meta")
    store = MetaStore.open(path)
    fair = gcn_settings("fair")
    assert {k: store.manifest[k] for k in ("width", "layers", "bias", "output")} == {
        "width": fair.width, "layers": fair.layers, "bias": fair.bias, "output": fair.output}
    assert store.manifest["mode"] == "shared" and store.coverage() == [[2, 200]]
    assert store.manifest["command"].startswith("usnet-opt meta-train ")
    total = 0
    for entry in store.manifest["entries"].values():
        raw = (path / entry["file"]).read_bytes()
        total += len(raw)
        assert hashlib.sha256(raw).hexdigest() == entry["sha256"]
    assert total <= 5_000_000
    state = store.load(100, settings=fair)
    assert set(state) == set(expected_shapes(width=128, layers=8, bias=True))
    assert all(torch.isfinite(t).all() for t in state.values())


def test_a_tampered_copy_of_the_shipped_store_is_refused(tmp_path):
    import shutil

    from usnet_opt.gcn.store import shipped_store_path

    copy = tmp_path / "meta"
    shutil.copytree(shipped_store_path(), copy)
    fair = gcn_settings("fair")
    assert MetaStore.open(copy).load(50, settings=fair) is not None  # an intact copy loads
    target = copy / "shared.safetensors"
    data = bytearray(target.read_bytes())
    data[len(data) // 2] ^= 0x01  # one bit of one weight
    target.write_bytes(bytes(data))
    with pytest.raises(DataFileError, match="sha256"):
        MetaStore.open(copy).load(50, settings=fair)
    with pytest.raises(DataFileError, match="width"):
        MetaStore.open(shipped_store_path()).load(50, settings=gcn_settings("reference-code"))


def test_shipped_store_is_declared_as_package_data():
    from pathlib import Path, PurePosixPath

    tomllib = pytest.importorskip("tomllib")

    from usnet_opt.gcn.store import shipped_store_path

    root = Path(__file__).resolve().parents[3]
    config = tomllib.loads((root / "pyproject.toml").read_text())
    patterns = config["tool"]["setuptools"]["package-data"]["usnet_opt.gcn"]
    package = shipped_store_path().parents[1]
    for file in shipped_store_path().rglob("*"):
        if file.is_file():
            relative = PurePosixPath(file.relative_to(package).as_posix())
            # setuptools' "*" does not cross "/": match part by part.
            fits = [p for p in patterns if len(relative.parts) == len(PurePosixPath(p).parts) and relative.match(p)]
            assert fits, relative
