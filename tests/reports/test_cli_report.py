"""``usnet-opt report`` from the command line: an unknown ``--only`` name is refused before any
work, ``--render-only`` renders the store of the real trial functions (conftest.py), and the
rendering's bar counts its steps."""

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


def test_the_rendering_bar_counts_every_step_and_no_progress_hides_it(fixture_store, tmp_path, monkeypatch):
    from reports.html import report_steps
    from usnet_opt.commands import _common

    class CountingBar:
        def __init__(self, total: int, description: str) -> None:
            self.total, self.description, self.updates, self.steps, self.closed = total, description, 0, [], False

        def set_postfix_str(self, step: str, refresh: bool = True) -> None:
            self.steps.append(step)

        def update(self, n: int) -> None:
            self.updates += n

        def close(self) -> None:
            self.closed = True

    bars: list[CountingBar] = []

    def counting_progress(total: int, *, description: str, unit: str, enabled: bool) -> CountingBar | None:
        if not enabled:
            return None
        bars.append(CountingBar(total, description))
        return bars[-1]

    monkeypatch.setattr(_common, "step_progress", counting_progress)
    argv = ["report", "--render-only", "--store", str(fixture_store), "--no-pdf", "--only", "fig6", "--only", "fig11"]
    assert main([*argv, "--out", str(tmp_path / "shown")]) == 0
    (bar,) = bars
    steps = report_steps(only=["fig6", "fig11"])
    assert bar.description == "report" and bar.total == bar.updates == len(steps) and bar.steps == steps and bar.closed
    assert main([*argv, "--out", str(tmp_path / "hidden"), "--no-progress"]) == 0
    assert len(bars) == 1
