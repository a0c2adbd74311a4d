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
