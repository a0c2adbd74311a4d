import json

import numpy as np
import pytest
import torch

from usnet_opt.errors import DataFileError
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
