"""A small real result store for the report tests, written by the real trial functions.

The trials are the quick profile's own (:func:`validation.experiments.campaign_trials`), shrunk
where a trial would take more than a moment: one-off UEDs of 190 of the 200 UAVs (10 RUAVs),
GCNs of width 8 with 3 episodes (a label with the shipped meta initialisation keeps its width
and only trains less), general UEDs cut at step 150, the scale experiment at 60 and 200 UAVs and a few cheap claims. Figs. 6-8 run
unchanged. They run through :func:`usnet_opt.campaign.run_campaign` in this process, tagged
with the profile, as ``usnet-opt report`` runs them, and one trial fails for real (an option
CSDS does not take). So the report's tests read exactly what the trial functions write: a
renamed metric, label or setting breaks them.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

from usnet_opt.campaign import ResultStore, Trial, run_campaign
from validation.experiments import campaign_trials, experiment_spec, trial_registry

from tests.solvers.conftest import PROOF_TIME_LIMIT

PROFILE = "quick"
#: A GCN small enough for a test.
TINY_GCN = {"width": 8, "episodes": 3}
#: The one-off labels of Fig. 12 here (Fig. 11 runs every label).
FIG12_LABELS = ("crmgc", "crmgc-meta", "crmgc-reference-code", "cen", "gco", "hero")
#: The general-UED labels per scenario and information.
GENERAL = {
    ("general-01", "global"): ("crmgcm-glob", "crmgcm-glob-paper", "crmgcm-glob-published", "cen"),
    ("general-01", "monitoring"): ("crmgcm", "crmgcm-paper", "crmgcm-published", "cen"),
    ("general-02", "global"): ("cen",),
    ("general-02", "monitoring"): ("cen",),
}
GENERAL_HORIZON = 150
GAP_PLANNERS = ("cen", "gco", "crmgc", "crmgc-reference-code", "gcn2017", "mst-socp", "misocp")
#: Claims whose checks take well under a second.
CLAIMS = ("link-range-120m", "small-scale-negligible", "algorithm-1-minimal", "centre-bound", "fig6-vrg-connects-at-c1")
#: The scale experiment's sizes here (its larger sizes are left out).
SCALE_SIZES = {200: 60, 1000: 200}
#: The gap study's MISOCP must prove its plan (the report's tests read it as proven): it ends when
#: its gap closes, and this limit is only a guard (a few seconds would race the machine's load).
MISOCP_TIME_LIMIT = PROOF_TIME_LIMIT
#: The fixture store's file name in its folder.
STORE_NAME = "results.sqlite"
#: The trial that fails: CSDS does not take this option.
FAILING_OPTIONS = {"no_such_option": 1}


def tiny(label: str, options: dict) -> dict:
    """A label's options at a test's size (GCN labels only; others keep theirs)."""
    if not label.startswith("crmgc"):
        return options
    # The shipped store fixes the network's width: a meta label keeps it and only trains less.
    return {**options, "episodes": TINY_GCN["episodes"]} if "meta_store" in options else {**options, **TINY_GCN}


def _shrunk(trial: Trial) -> Trial | None:
    """The quick profile's trial at the tests' size, or None when the tests do not run it."""
    p = dict(trial.parameters)
    if trial.experiment in ("fig6", "fig7", "fig8"):
        return trial
    if trial.experiment == "fig9":
        p.update(n={20: 10, 100: 12}[p["n"]], episodes=3, gcn={**p["gcn"], "width": 8})
    elif trial.experiment == "fig10":
        if trial.seed != 0:
            return None
        p.update(destroyed=190, meta_episodes=2, gcn={"episodes": 4} if "meta_store" in p else {"width": 8, "episodes": 4})
    elif trial.experiment == "fig11":
        if p["destroyed"] != 190:
            return None
        p["options"] = tiny(p["label"], p["options"])
    elif trial.experiment == "fig12":
        p.update(destroyed=190, methods={label: tiny(label, o) for label, o in p["methods"].items() if label in FIG12_LABELS})
    elif trial.experiment == "fig15_16":
        if p["label"] not in GENERAL.get((p["scenario"], p["information"]), ()):
            return None
        p.update(options=tiny(p["label"], p["options"]), horizon=GENERAL_HORIZON)
    elif trial.experiment == "gaps":
        if trial.seed != 0 or p["destroyed"] != 190:
            return None
        p["planners"] = {label: {"time_limit": MISOCP_TIME_LIMIT} if label == "misocp" else tiny(label, o)
                         for label, o in p["planners"].items() if label in GAP_PLANNERS}
    elif trial.experiment == "scale":
        if p["n_uavs"] not in SCALE_SIZES:
            return None
        p.update(n_uavs=SCALE_SIZES[p["n_uavs"]], heuristic_time_limit_s=0.5)
    elif trial.experiment == "mdsg":
        # One case of two labels: the comparison's table and figure, at a test's cost.
        first_case = min(t.seed for t in campaign_trials(PROFILE, only=["mdsg"]))
        return trial if p["label"] in ("cen", "mdsg-apf") and trial.seed == first_case else None
    elif trial.experiment == "morphica":
        # CEN and MORPHICA at 900 destroyed reconnect in about a second; the larger runs stay out.
        return trial if p["label"] in ("cen", "morphica") and p["destroyed"] == 900 else None
    elif trial.experiment == "limits":
        # At 500 destroyed the a-priori bound is proven at once; 900 keeps a gap (and the solve's time).
        return trial if p["destroyed"] == 500 else None
    elif trial.experiment == "claims":
        return trial if p["id"] in CLAIMS else None
    return Trial(trial.experiment, p, seed=trial.seed, version=trial.version)


def failing_trial() -> Trial:
    """A Fig. 11 trial that fails in its trial function."""
    parameters = {"n_uavs": 200, "swarm_seed": 0, "method": "csds", "label": "csds", "options": FAILING_OPTIONS, "destroyed": 190}
    return experiment_spec("fig11").trial(parameters, 0)


def _second_scenario(trials: list[Trial]) -> list[Trial]:
    """The general-UED trials of :data:`GENERAL` on scenarios the quick profile does not run (it runs
    general-01 alone): its trials of the same labels, on those scenarios, so that the figures and
    tables over scenarios have more than one."""
    quick = {t.parameters["scenario"] for t in trials if t.experiment == "fig15_16"}
    return [Trial(t.experiment, {**t.parameters, "scenario": scenario}, seed=t.seed, version=t.version)
            for t in trials if t.experiment == "fig15_16" and t.parameters["scenario"] == "general-01"
            for (scenario, information), labels in GENERAL.items()
            if scenario not in quick and t.parameters["information"] == information and t.parameters["label"] in labels]


def tiny_trials() -> list[Trial]:
    """The quick profile's trials at the tests' size, and the failing one."""
    shrunk = [t for t in (_shrunk(trial) for trial in campaign_trials(PROFILE)) if t is not None]
    return shrunk + _second_scenario(shrunk) + [failing_trial()]


def build_fixture_store(path: Path) -> Path:
    """Run :func:`tiny_trials` into a new store at ``path`` (tagged with the profile); return the path."""
    run_campaign(tiny_trials(), trial_registry(), path, executor="in-process", progress=False, tag=PROFILE)
    return path


def outcome(metrics: dict, *, wall: float = 0.5) -> dict:
    """An ok outcome of ``metrics`` as the executors return it (for tests that write records)."""
    return {
        "status": "ok",
        "metrics_json": json.dumps(metrics, sort_keys=True),
        "wall_time_s": wall,
        "hostname": "test-host",
        "started_at": "2026-12-12T06:00:00+00:00",
        "finished_at": "2026-12-12T06:00:01+00:00",
        "package_version": "0.1.0",
        "git_commit": "0123456789abcdef0123456789abcdef01234567",
    }


def stored(experiment: str, record, *, seed: int = 0) -> dict:
    """A store record (as :meth:`ResultStore.records` gives it) of an experiment's typed record."""
    return {"experiment": experiment, "status": "ok", "seed": seed, "parameters": {}, "metrics": record.to_dict(), "tags": []}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The tests that read the fixture store form one xdist group (``--dist loadgroup``, the default
    addopts): one worker builds the store and the report while the other runs other tests, rather
    than both building them or one waiting for the other's build."""
    for item in items:
        if "fixture_store" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("fixture-store"))


def _built_once(request: pytest.FixtureRequest, tmp_path_factory, name: str, build: Callable[[Path], object]) -> Path:
    """The folder where ``build(folder)`` ran once for the whole test run; returns the folder.

    pytest-xdist's workers share it (its documented recipe for a session fixture built once),
    should a test of the store run outside its group: the first worker to take the lock builds,
    the others read what it wrote. Tests only read it (the store is copied before any change).
    POSIX file locks; without xdist, no lock.
    """
    if getattr(request.config, "workerinput", None) is None:  # one process: nobody to share with
        folder = tmp_path_factory.mktemp(name)
        build(folder)
        return folder
    import fcntl

    root = tmp_path_factory.getbasetemp().parent  # the run's folder, above each worker's own
    folder, done = root / name, root / f"{name}.done"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.is_file():
            shutil.rmtree(folder, ignore_errors=True)  # a build that failed half way
            folder.mkdir()
            build(folder)
            done.touch()
    return folder


@pytest.fixture(scope="session")
def fixture_store(request, tmp_path_factory) -> Path:
    """The store of :func:`tiny_trials`, built once for all report tests (and xdist's workers)."""
    return _built_once(request, tmp_path_factory, "store", lambda folder: build_fixture_store(folder / STORE_NAME)) / STORE_NAME


def _build_report_and_its_steps(fixture_store: Path, out: Path) -> None:
    """The report of the fixture store in ``out``, and in ``out/progress.json`` the calls
    ``(step, done, total)`` its progress callback received (the workers that did not build it read them)."""
    from reports import build_report

    calls: list[tuple[str, int, int]] = []
    build_report(fixture_store, out, profile=PROFILE, pdf=True, progress=lambda *call: calls.append(call))
    (out / "progress.json").write_text(json.dumps(calls), encoding="utf-8")


@pytest.fixture(scope="session")
def report_build(request, fixture_store, tmp_path_factory):
    """The report (HTML and PDF) of the fixture store, built once for all report tests, and the
    calls ``(step, done, total)`` its progress callback received."""
    from reports.html import ReportPaths

    folder = _built_once(request, tmp_path_factory, "report", lambda out: _build_report_and_its_steps(fixture_store, out))
    calls = [tuple(call) for call in json.loads((folder / "progress.json").read_text(encoding="utf-8"))]
    return ReportPaths(folder / "index.html", folder / "report.pdf"), calls


@pytest.fixture(scope="session")
def built_report(report_build):
    """The report (HTML and PDF) of the fixture store."""
    return report_build[0]


@pytest.fixture(scope="session")
def fixture_records(fixture_store) -> list[dict]:
    with ResultStore(fixture_store) as store:
        return store.records(status=None)


@pytest.fixture(scope="session")
def ok_records(fixture_records) -> list[dict]:
    return [r for r in fixture_records if r["status"] == "ok"]
