import json

from usnet_opt.cli import main
from usnet_opt.gcn.store import MetaStore


def test_meta_train_command_is_resumable(tmp_path, capsys):
    out = tmp_path / "meta"
    argv = ["meta-train", "--n-min", "2", "--n-max", "3", "--episodes", "2", "--width", "6", "--layers", "2",
            "--out", str(out), "--json", "--no-progress"]
    assert main(argv) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["trained"] == ["n002", "n003"] and first["width"] == 6
    argv[4] = "4"
    assert main(argv) == 0
    second = json.loads(capsys.readouterr().out)
    assert second["trained"] == ["n004"] and second["skipped"] == ["n002", "n003"]
    assert MetaStore.open(out).has(4) and (out / "curves.csv").exists()


def test_meta_train_command_reports_mismatch(tmp_path, capsys):
    out = tmp_path / "meta"
    base = ["meta-train", "--n-min", "2", "--n-max", "2", "--episodes", "1", "--layers", "2", "--out", str(out),
            "--no-progress"]
    assert main([*base, "--width", "6"]) == 0
    capsys.readouterr()
    assert main([*base, "--width", "7"]) == 2
    assert "width" in capsys.readouterr().err


def test_meta_train_command_options_and_provenance(tmp_path, capsys):
    out = tmp_path / "meta"
    argv = ["meta-train", "--mode", "shared", "--n-min", "2", "--n-max", "6", "--episodes", "3", "--width", "6",
            "--layers", "2", "--seed", "4", "--meta-update", "adam-delta", "--meta-lr-schedule", "0:1e-3,2:1e-4",
            "--guard", "connected", "--out", str(out), "--json", "--no-progress"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["guard"] == "connected" and summary["meta_update"] == "adam-delta"
    manifest = MetaStore.open(out).manifest
    assert manifest["training"] == {"guard": "connected"} and manifest["seed"] == 4
    assert manifest["settings"]["meta_update"] == "adam-delta"
    assert manifest["settings"]["meta_lr_schedule"] == [[0, 1e-3], [2, 1e-4]]
    # The recorded command rebuilds the same store (byte for byte: same seed, same sha256).
    command = manifest["command"].split()
    assert command[:2] == ["usnet-opt", "meta-train"] and manifest["wall_time_s"] >= 0
    again = tmp_path / "again"
    command[command.index("--out") + 1] = str(again)
    assert main([*command[1:], "--no-progress"]) == 0
    capsys.readouterr()
    assert (MetaStore.open(again).manifest["entries"]["shared"]["sha256"]
            == manifest["entries"]["shared"]["sha256"])


def test_meta_train_command_rejects_a_bad_schedule(tmp_path, capsys):
    import pytest

    with pytest.raises(SystemExit):
        main(["meta-train", "--out", str(tmp_path / "x"), "--meta-lr-schedule", "5:1e-3"])
    assert "--meta-lr-schedule" in capsys.readouterr().err


def test_meta_train_command_refuses_an_n_max_beyond_the_largest_swarm(tmp_path, capsys):
    # Every n up to --n-max is trained: 100000000 would start a run that never ends in practice.
    status = main(["meta-train", "--n-min", "2", "--n-max", "100000000", "--episodes", "1", "--out", str(tmp_path / "m")])
    err = capsys.readouterr().err
    assert status == 2 and "--n-max" in err and "10,000" in err and "100000000" in err
    assert not (tmp_path / "m").exists()
