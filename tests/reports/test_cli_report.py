"""``usnet-opt report`` from the command line: an unknown ``--only`` name is refused before any
work, and ``--render-only`` renders the store of the real trial functions (conftest.py)."""

from __future__ import annotations

import json

from usnet_opt.cli import main
from validation.experiments import experiment_names


def test_unknown_only_name_is_an_error_listing_the_known_ones(tmp_path, capsys):
    out = tmp_path / "out"
    status = main(["report", "--only", "fig11", "--only", "nosuch", "--out", str(out), "--no-progress"])
    message = capsys.readouterr().err
    assert status == 2
    assert "usnet-opt report: error: The '--only' option of usnet-opt report must be experiment names from" in message
    assert str(experiment_names()) in message and "Got ['nosuch'] instead." in message
    assert not (out / "results.sqlite").exists()  # nothing ran


def test_render_only_reads_the_store(fixture_store, tmp_path, capsys):
    out = tmp_path / "out"
    status = main(["report", "--render-only", "--store", str(fixture_store), "--out", str(out), "--no-pdf", "--json",
                   "--only", "fig6"])
    summary = json.loads(capsys.readouterr().out)
    assert status == 0 and "campaign" not in summary and "pdf" not in summary
    text = (out / "index.html").read_text(encoding="utf-8")
    assert summary["html"] == str(out / "index.html") and 'id="fig6"' in text and "only fig6" in text
