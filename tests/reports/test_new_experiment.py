"""Issue 31's "done when": a new experiment -- its module and this test, nothing else -- appears in
the campaign, the report (a figure and a table), the manifest and the per-instance tables.

The experiment's module is written into a temporary folder (as a newcomer's file would sit beside
the others) and added to the catalogue with ``register_experiment``; its two trials run into a
real store, and the report is rendered from that store.
"""

from __future__ import annotations

import importlib
import json
import sys
import textwrap

import pandas as pd
import pytest

from reports.html import build_report
from reports.manifest import MANIFEST_NAME
from usnet_opt.campaign import ResultStore, run_campaign
from usnet_opt.errors import InvalidParameterError
from validation.experiments import (
    campaign_trials,
    experiment_names,
    register_experiment,
    trial_registry,
    unregister_experiment,
)

#: The whole experiment: record, trials, trial function, figure and declaration, in one module.
MODULE = '''
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from reports.figure_spec import FigureSpec, TableSpec
from reports.records import read_rows
from reports.styles import new_figure
from validation.experiments.base import Experiment, ExperimentRecord, ExperimentSpec, InstanceHashes


@dataclass(frozen=True)
class Record(ExperimentRecord):
    schema_name = "probe.Record"

    n_uavs: int
    spread_m: float
    instance: InstanceHashes | None = None


SPEC = ExperimentSpec("probe", "(test)", "Spread of a seeded swarm", "Nothing: a test's experiment.",
                      "probe_experiment:probe_trial", Record, version="1")


def build_trials(profile):
    return [SPEC.trial({"n_uavs": n_uavs, "destroyed": 1}, 0) for n_uavs in (5, 8)]


def probe_trial(parameters, seed):
    swarm = np.random.default_rng([seed, int(parameters["n_uavs"])]).uniform(0.0, 100.0, (int(parameters["n_uavs"]), 3))
    return Record(n_uavs=int(parameters["n_uavs"]), spread_m=float(np.ptp(swarm[:, 0])),
                  instance=InstanceHashes.of(swarm, [0], swarm[1:])).to_dict()


def draw(records):
    rows = read_rows(records, "probe")
    if not rows:
        return None
    figure, axes = new_figure()
    axes[0, 0].bar([row.record.n_uavs for row in rows], [row.record.spread_m for row in rows])
    return figure


def measure(records):
    rows = sorted(read_rows(records, "probe"), key=lambda row: row.record.n_uavs)
    return "Probe spreads: " + ", ".join(f"n = {row.record.n_uavs} {row.record.spread_m:.1f} m" for row in rows) + "."


FIGURE = FigureSpec("probe-figure", "Probe figure", "Spread of the probe swarms", ("probe",), "probe", draw, measure,
                    "One bar per swarm size: the spread in x of a seeded swarm.")



def table(records):
    rows = sorted(read_rows(records, "probe"), key=lambda row: row.record.n_uavs)
    return pd.DataFrame({"swarm size": [row.record.n_uavs for row in rows],
                         "spread [m]": [row.record.spread_m for row in rows]})


TABLE = TableSpec("probe_table", "Probe spreads per swarm size", ("probe",), table, "One row per swarm size.",
                  "No probe records.")

EXPERIMENT = Experiment((SPEC,), build_trials, order=55, instance_kind="one-off", figures=(FIGURE,), tables=(TABLE,))
'''


@pytest.fixture()
def probe(tmp_path, monkeypatch):
    """The probe experiment's module, importable by name (workers import trial functions so), and
    registered in the catalogue for the test's duration."""
    folder = tmp_path / "module"
    folder.mkdir()
    (folder / "probe_experiment.py").write_text(textwrap.dedent(MODULE), encoding="utf-8")
    monkeypatch.syspath_prepend(str(folder))
    module = importlib.import_module("probe_experiment")
    register_experiment(module.EXPERIMENT)
    yield module
    unregister_experiment(module.EXPERIMENT)
    sys.modules.pop("probe_experiment", None)


def test_a_registered_experiment_joins_the_catalogue_in_its_order(probe):
    names = experiment_names()
    assert names.index("fig11") < names.index("probe") < names.index("fig12")
    assert [t.experiment for t in campaign_trials("quick", only=["probe"])] == ["probe", "probe"]
    assert sum(t.experiment == "probe" for t in campaign_trials("quick")) == 2
    assert trial_registry()["probe"] == "probe_experiment:probe_trial"
    with pytest.raises(InvalidParameterError, match="not taken"):
        register_experiment(probe.Experiment((probe.SPEC,), probe.build_trials, order=1))
    unregister_experiment(probe.EXPERIMENT)
    assert "probe" not in experiment_names()
    register_experiment(probe.EXPERIMENT)


def test_a_new_experiment_appears_in_the_report_the_manifest_and_the_csvs(probe, tmp_path):
    store_path = tmp_path / "store.sqlite"
    run_campaign(campaign_trials("quick", only=["probe"]), trial_registry(), store_path, executor="in-process",
                 progress=False, tag="quick")
    with ResultStore(store_path) as store:
        records = store.records(status=None)
    assert [(r["experiment"], r["status"]) for r in records] == [("probe", "ok")] * 2

    out = tmp_path / "report"
    paths = build_report(store_path, out, profile="quick")
    html = paths.html.read_text(encoding="utf-8")
    # The figure, under "Paper figures" and in the contents, drawn and measured from the two records.
    assert 'id="probe-figure"' in html and 'href="#probe-figure"' in html
    spreads = sorted((r["metrics"]["n_uavs"], r["metrics"]["spread_m"]) for r in records)
    assert ("Probe spreads: " + ", ".join(f"n = {n} {spread:.1f} m" for n, spread in spreads) + ".") in html
    figure_block = html[html.index('id="probe-figure"'):]
    assert "data:image/png;base64," in figure_block[:figure_block.index('class="caption"')]
    # The paper-says line comes from the experiment's spec.
    assert "Nothing: a test&#39;s experiment." in html
    # Its table, under "Result tables", one row per trial.
    results = html[html.index('<section id="results-tables">'):]
    results = results[:results.index("</section>")]
    assert "<h3>Probe spreads per swarm size</h3>" in results and "One row per swarm size." in results
    assert all(f"<td>{n}</td>" in results for n, _ in spreads)

    manifest = json.loads((out / MANIFEST_NAME).read_text(encoding="utf-8"))
    entries = [entry for entry in manifest["instances"] if entry["experiment"] == "probe"]
    assert len(entries) == 2 and {entry["kind"] for entry in entries} == {"one-off"}
    by_key = {r["key"]: r for r in records}
    for entry in entries:
        stored = by_key[entry["key"]]["metrics"]["instance"]
        assert entry["swarm_sha256"] == stored["swarm_sha256"] and entry["destroyed_sha256"] == stored["destroyed_sha256"]
        assert entry["n_destroyed"] == 1
    assert {"instances/probe.csv", "instances/probe.parquet"} <= set(manifest["data_files"])

    table = pd.read_csv(out / "instances" / "probe.csv")
    shown = sorted(zip(table["n_uavs"], table["spread_m"]))
    assert [n for n, _ in shown] == [n for n, _ in spreads]
    assert [spread for _, spread in shown] == pytest.approx([spread for _, spread in spreads], rel=1e-12)
    assert 'href="instances/probe.csv"' in html
