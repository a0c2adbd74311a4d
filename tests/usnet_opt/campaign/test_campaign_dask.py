"""Tests of the Dask executors of usnet_opt.campaign (skipped where distributed is missing)."""

from __future__ import annotations

import sys

import pytest

from usnet_opt.campaign import (
    DASK_INSTALL_HINT,
    DaskExecutor,
    ExecutorError,
    ExecutorUnavailableError,
    ResultStore,
    Trial,
    get_executor,
    run_campaign,
)
from usnet_opt.errors import InvalidParameterError, UsnetError

FAIL = "usnet_opt.campaign.examples:fail_when"


def comparable(path):
    with ResultStore(path) as store:
        return {
            r["key"]: (r["experiment"], r["parameters"], r["seed"], r["status"], r["metrics"], r["error"])
            for r in store.records(status=None)
        }


def campaign():
    return [Trial("fragile", {"x": x, "fail_on": [2]}, seed=100 + x) for x in range(6)]


def test_missing_distributed_gives_install_hint(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # makes `import distributed` raise ImportError
    for executor in ("dask-local", "dask://127.0.0.1:8786"):
        with pytest.raises(ExecutorUnavailableError) as caught:
            run_campaign(campaign(), FAIL, tmp_path / "r.sqlite", executor=executor, progress=False)
        assert DASK_INSTALL_HINT in str(caught.value) and "pip install 'usnet-opt[dask]'" in str(caught.value)
        assert isinstance(caught.value, ImportError) and isinstance(caught.value, UsnetError)
    with ResultStore(tmp_path / "r.sqlite") as store:
        assert len(store) == 0


def test_executor_names():
    pytest.importorskip("distributed")
    local = get_executor("dask-local", workers=2)
    assert isinstance(local, DaskExecutor) and local.address is None and local.workers == 2
    remote = get_executor("dask://10.0.0.1:8786")
    assert remote.address == "tcp://10.0.0.1:8786"
    with pytest.raises(InvalidParameterError, match="'address' parameter of DaskExecutor"):
        DaskExecutor("10.0.0.1:8786")


def test_local_cluster_gives_the_local_executor_records(tmp_path):
    pytest.importorskip("distributed")
    run_campaign(campaign(), FAIL, tmp_path / "local.sqlite", workers=1, progress=False)
    result = run_campaign(campaign(), FAIL, tmp_path / "dask.sqlite", executor="dask-local", workers=2,
                          progress=False)
    assert (result.n_ok, result.n_failed) == (5, 1) and "LocalCluster(n_workers=2)" in result.executor
    assert comparable(tmp_path / "dask.sqlite") == comparable(tmp_path / "local.sqlite")
    with ResultStore(tmp_path / "dask.sqlite") as store:
        (failed,) = store.records(status="failed")
        assert "fail_when was asked to fail for x=2" in failed["error"] and "Traceback" in failed["traceback"]


def test_existing_scheduler_by_address(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, processes=False, threads_per_worker=1, dashboard_address=None, protocol="tcp"
    ) as cluster:
        address = cluster.scheduler_address.replace("tcp://", "dask://")
        result = run_campaign(campaign(), FAIL, tmp_path / "remote.sqlite", executor=address, progress=False)
    assert (result.n_ok, result.n_failed) == (5, 1)
    run_campaign(campaign(), FAIL, tmp_path / "local.sqlite", workers=1, progress=False)
    assert comparable(tmp_path / "remote.sqlite") == comparable(tmp_path / "local.sqlite")


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    pytest.importorskip("distributed")
    executor = DaskExecutor("dask://127.0.0.1:9", connect_timeout_s=1.0)
    with pytest.raises(ExecutorError, match="No Dask scheduler answers at 'tcp://127.0.0.1:9'"):
        run_campaign(campaign(), FAIL, tmp_path / "r.sqlite", executor=executor, progress=False)


def test_local_cluster_workers_ignore_ctrl_c_and_cap_threads(tmp_path):
    """The dask-local workers load usnet_opt.campaign.dask_worker: Ctrl-C is the campaign's, threads are 1."""
    pytest.importorskip("distributed")
    trials = [Trial("threads", {"torch": False}, seed=s) for s in range(4)]
    run_campaign(trials, "usnet_opt.campaign.examples:thread_report", tmp_path / "r.sqlite", executor="dask-local",
                 workers=2, progress=False)
    with ResultStore(tmp_path / "r.sqlite") as store:
        reports = [r["metrics"] for r in store.records()]
    assert len(reports) == 4
    assert all(m["sigint_ignored"] and m["solver_processes"] == "1" for m in reports)
    assert all(m["env"]["OMP_NUM_THREADS"] == "1" and m["env"]["OPENBLAS_NUM_THREADS"] == "1" for m in reports)


def test_bad_addresses_are_refused_before_anything_runs(tmp_path):
    pytest.importorskip("distributed")
    for address, because in [("dask://10.0.0.1", "no ':PORT'"), ("dask://h:0", "not an integer in [1, 65535]"),
                             ("http://h:80", "scheme 'http'"), ("dask://a b:1/x", "not an integer")]:
        with pytest.raises(InvalidParameterError, match="'executor' parameter of run_campaign") as caught:
            run_campaign(campaign(), FAIL, tmp_path / "r.sqlite", executor=address, progress=False)
        assert because in str(caught.value) and address in str(caught.value)
    assert not (tmp_path / "r.sqlite").exists()
