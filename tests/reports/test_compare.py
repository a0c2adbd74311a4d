"""``usnet-opt report --compare STORE_A STORE_B`` (issue 19): a store against itself is all
noise; a copy with one metric shifted is flagged, by key or, after a version change, by
parameters; a small shift is not; bad stores exit 2."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest

from reports.compare import compare_records, compare_stores, holm, write_comparison
from usnet_opt.cli import main
from usnet_opt.errors import InvalidParameterError


def _copy(source: Path, target: Path, *, experiment: str, metric: str, factor: float, rekey: bool = False) -> Path:
    """A copy of ``source`` whose ok ``experiment`` trials have ``metric`` multiplied by ``factor``."""
    with sqlite3.connect(source) as src, sqlite3.connect(target) as dst:
        src.backup(dst)  # the WAL's pages too, unlike a file copy
    connection = sqlite3.connect(target)
    rows = connection.execute("SELECT key, metrics FROM trials WHERE experiment = ? AND status = 'ok'", (experiment,))
    for key, text in rows.fetchall():
        metrics = json.loads(text)
        if metrics[metric] is not None:
            metrics[metric] *= factor
        connection.execute("UPDATE trials SET metrics = ? WHERE key = ?", (json.dumps(metrics), key))
    if rekey:  # as after a bump of every experiment's version: no key is shared
        connection.execute("UPDATE trials SET key = 'v2-' || key")
    connection.commit()
    connection.close()
    return target


@pytest.fixture(scope="module")
def slower(fixture_store, tmp_path_factory) -> Path:
    return _copy(fixture_store, tmp_path_factory.mktemp("b") / "slower.sqlite", experiment="fig11", metric="wall_time_s",
                 factor=3.0)


def test_a_store_against_itself_is_noise(fixture_store):
    comparison = compare_stores(fixture_store, fixture_store)
    assert comparison.changes and not comparison.flagged
    assert {c.verdict for c in comparison.changes} == {"~"}
    assert {"fig11", "gaps", "fig15_16"} <= {c.experiment for c in comparison.changes}
    fig11 = next(c for c in comparison.changes if (c.experiment, c.metric) == ("fig11", "J_s_script"))
    assert fig11.test.startswith("Wilcoxon") and fig11.n_pairs == fig11.n_a == 24 and fig11.ratio == 1.0


def test_a_shifted_metric_is_flagged_and_nothing_else(fixture_store, slower):
    comparison = compare_stores(fixture_store, slower)
    assert [(c.experiment, c.metric, c.verdict) for c in comparison.flagged] == [("fig11", "wall_time_s", "slower")]
    change = comparison.changes[0]  # flagged changes come first
    assert change.metric == "wall_time_s" and change.ratio == pytest.approx(3.0) and change.p_holm < 0.05
    # B against A the other way round reads faster.
    assert compare_stores(slower, fixture_store).flagged[0].verdict == "faster"


def test_trials_pair_by_parameters_when_keys_differ(fixture_store, tmp_path):
    rekeyed = _copy(fixture_store, tmp_path / "rekeyed.sqlite", experiment="fig11", metric="J_s_script", factor=2.0,
                    rekey=True)
    comparison = compare_stores(fixture_store, rekeyed, only=["fig11"])
    (flagged,) = comparison.flagged
    assert (flagged.metric, flagged.verdict, flagged.n_pairs) == ("J_s_script", "worse", 24)


def test_a_small_shift_is_noise_however_significant(fixture_store, tmp_path):
    nudged = _copy(fixture_store, tmp_path / "nudged.sqlite", experiment="fig11", metric="wall_time_s", factor=1.05)
    change = next(c for c in compare_stores(fixture_store, nudged).changes if (c.experiment, c.metric) == ("fig11", "wall_time_s"))
    assert change.p_holm < 0.05 and not change.large and change.verdict == "~"


def test_unpaired_trials_use_mann_whitney(ok_records):
    a = [r for r in ok_records if r["experiment"] == "fig11"]
    b = [{**r, "key": r["key"] + "-b", "seed": r["seed"] + 100} for r in a]
    change = next(c for c in compare_records(a, b).changes if c.metric == "J_s_script")
    assert change.test == "Mann-Whitney U" and change.n_pairs == 0 and change.verdict == "~"


def test_holm():
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert holm([0.5]) == [0.5] and holm([]) == []
    with pytest.raises(InvalidParameterError, match="'factor' parameter of compare_records"):
        compare_records([], [], factor=1.0)


def test_files(fixture_store, slower, tmp_path):
    paths = write_comparison(compare_stores(fixture_store, slower), tmp_path)
    html = paths["html"].read_text(encoding="utf-8")
    assert "slower" in html and "wall_time_s" in html and "http://" not in html and "https://" not in html
    assert paths["csv"].read_text(encoding="utf-8").splitlines()[1].startswith("fig11,wall_time_s,")


def test_cli(fixture_store, slower, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["report", "--compare", str(fixture_store), str(slower), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["flagged"] == 1 and summary["changes"][0]["verdict"] == "slower"
    assert Path(summary["html"]).is_file() and Path(summary["csv"]).is_file()
    assert main(["report", "--compare", str(fixture_store), str(fixture_store), "--out", str(out), "--only", "gaps"]) == 0
    text = capsys.readouterr().out
    assert "0 of" in text and "metrics changed" in text and "gaps" in text


def test_cli_refuses_a_missing_or_foreign_store(fixture_store, tmp_path, capsys):
    missing = tmp_path / "nosuch.sqlite"
    assert main(["report", "--compare", str(fixture_store), str(missing), "--out", str(tmp_path / "o")]) == 2
    assert "usnet-opt report: error: The result store" in capsys.readouterr().err and not missing.exists()
    foreign = tmp_path / "foreign.sqlite"
    foreign.write_text("not a database")
    assert main(["report", "--compare", str(foreign), str(fixture_store), "--out", str(tmp_path / "o")]) == 2
    assert "is not a usnet-opt result store" in capsys.readouterr().err


def test_trials_of_another_experiment_version_are_left_out_and_counted():
    from reports.compare import compare_records
    from validation.experiments import experiment_spec

    version = experiment_spec("fig6").version
    old = {"experiment": "fig6", "status": "ok", "version": "0", "key": "k-old", "seed": 0,
           "parameters": {}, "metrics": {"a_field_of_an_older_schema": 1.0}}
    comparison = compare_records([old], [], only=["fig6"])
    assert comparison.changes == () and comparison.older_versions == {"fig6": (1, 0)}
    assert "left out, run by another version of the experiment: fig6: 1 of A, 0 of B" in comparison.text_table()
    assert version != "0"
