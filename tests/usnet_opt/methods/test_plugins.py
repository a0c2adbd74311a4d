"""Method plugins: an installed package adds a method through the ``usnet_opt.methods`` entry
points, and it works end to end (plan, simulate, a campaign, a report) with its own label.

The example package is ``tests/plugins/usnet_beacon``. The module fixture installs it the way
pip lays out an installed package (a ``*.dist-info`` folder with its ``entry_points.txt``, taken
from the package's own ``pyproject.toml``, on a path of its own) for this module only, and
removes it afterwards, so no other test sees the plugin.
"""

from __future__ import annotations

import json
import os
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from usnet_opt.cli import main
from usnet_opt.methods import registry

PLUGIN = Path(__file__).resolve().parents[2] / "plugins" / "usnet_beacon"


def _forget_plugins() -> None:
    from reports import figures

    registry._installed.cache_clear()
    figures._style.cache_clear()
    sys.modules.pop("usnet_beacon", None)


@pytest.fixture(scope="module")
def beacon_installed(tmp_path_factory):
    project = tomllib.loads((PLUGIN / "pyproject.toml").read_text())["project"]
    site = tmp_path_factory.mktemp("site-packages")
    dist_info = site / f"{project['name'].replace('-', '_')}-{project['version']}.dist-info"
    dist_info.mkdir()
    (dist_info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {project['name']}\nVersion: {project['version']}\n")
    entry_points = "".join(
        f"[{group}]\n" + "".join(f"{name} = {target}\n" for name, target in entries.items())
        for group, entries in project["entry-points"].items()
    )
    (dist_info / "entry_points.txt").write_text(entry_points)
    paths = [str(site), str(PLUGIN)]
    sys.path[:0] = paths
    saved_pythonpath = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join([*paths, *([saved_pythonpath] if saved_pythonpath else [])])
    _forget_plugins()
    yield project
    for path in paths:
        sys.path.remove(path)
    if saved_pythonpath is None:
        os.environ.pop("PYTHONPATH", None)
    else:
        os.environ["PYTHONPATH"] = saved_pythonpath
    _forget_plugins()


@pytest.fixture(scope="module")
def broken_swarm(tmp_path_factory):
    """A 200-UAV swarm file and the file of the 40 UAVs left after a breaking destruction."""
    from usnet_opt.sim.ued import destroy_breaking
    from usnet_opt.swarm import generate_connected_swarm, save_positions

    folder = tmp_path_factory.mktemp("plugin-swarm")
    swarm = generate_connected_swarm(200, seed=3)
    remaining = np.delete(swarm, destroy_breaking(swarm, 160, seed=3), axis=0)
    return save_positions(folder / "swarm.csv", swarm), save_positions(folder / "remaining.csv", remaining)


def test_the_plugin_is_registered_with_its_own_style(beacon_installed, capsys):
    assert "beacon" in registry.available_methods()
    style = registry.method_style("beacon")
    assert (style.label, style.colour, style.order) == ("Beacon (plugin)", "#00a087", 500)
    with pytest.raises(SystemExit) as stop:
        main(["plan", "--help"])
    assert stop.value.code == 0 and "beacon" in capsys.readouterr().out


def test_plan_with_the_plugin(beacon_installed, broken_swarm, capsys):
    _, remaining = broken_swarm
    status = main(["plan", "--positions", str(remaining), "--method", "beacon", "--json", "--no-progress"])
    payload = json.loads(capsys.readouterr().out)
    assert status == 0 and payload["method"] == "beacon" and payload["connected"]
    assert 0.0 < payload["info"]["fraction"] <= 1.0 and payload["solver"] is None


def test_simulate_with_the_plugin(beacon_installed, broken_swarm, capsys):
    swarm, _ = broken_swarm
    status = main(["simulate", "--positions", str(swarm), "--destroy", "160", "--breaking", "--method", "beacon",
                   "--seed", "3", "--json", "--no-progress"])
    payload = json.loads(capsys.readouterr().out)
    assert status == 0 and payload["method"] == "beacon" and payload["healed"]


def test_a_campaign_and_a_report_restricted_to_the_plugin(beacon_installed, tmp_path, capsys):
    from usnet_opt.campaign import ResultStore

    out = tmp_path / "report"
    status = main(["report", "--profile", "quick", "--method", "beacon", "--only", "fig11", "--no-pdf",
                   "--executor", "in-process", "--no-progress", "--json", "--out", str(out)])
    summary = json.loads(capsys.readouterr().out)
    assert status == 0 and summary["tag"] == "quick [methods: beacon]"
    with ResultStore(out / "results.sqlite") as store:
        records = store.records()
    assert records and {r["experiment"] for r in records} == {"fig11"}
    assert all(r["status"] == "ok" and r["metrics"]["label"] == "beacon" for r in records)
    # The beacon's plan always connects; it heals within T = 450 steps at 1 m/step exactly when
    # no UAV must fly farther than 450 m.
    for record in (r["metrics"] for r in records):
        assert record["plan_connected"] is True
        assert record["healed"] == (record["plan_J_s_m"] <= record["horizon"] + 1e-9)
    html = (out / "index.html").read_text(encoding="utf-8")
    assert "Beacon (plugin)" in html


def test_an_unknown_method_in_a_report_is_refused_before_any_work(tmp_path, capsys):
    status = main(["report", "--method", "no-such-planner", "--out", str(tmp_path / "r"), "--no-progress"])
    message = capsys.readouterr().err
    assert status == 2 and "'--method' option of usnet-opt report" in message and "no-such-planner" in message
    assert not (tmp_path / "r" / "results.sqlite").exists()
