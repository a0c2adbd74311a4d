"""Tests of the CR-MGC planner (usnet_opt.methods.crmgc)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from usnet_opt.errors import DataFileError, InvalidParameterError
from usnet_opt.gcn.store import MetaStoreCoverageWarning
from usnet_opt.gco import iterate_to_connected
from usnet_opt.graph import is_connected
from usnet_opt.methods.base import PlannerController
from usnet_opt.methods.crmgc import CRMGC
from usnet_opt.methods.registry import get_method
from usnet_opt.sim.ued import destroy_breaking

from tests.usnet_opt.methods.large_swarms import SquareTensorSpy, large_remaining, peak_numpy_bytes

TINY = dict(width=16, layers=8, episodes=5)


@pytest.fixture(scope="module")
def remaining():
    from usnet_opt.swarm import generate_connected_swarm

    swarm = generate_connected_swarm(200, seed=0)
    return np.delete(swarm, destroy_breaking(swarm, 120, seed=4), axis=0)


def test_registry_builds_crmgc_with_options():
    planner = get_method("crmgc", preset="reference-code", width=12, episodes=3, seed=1)
    assert isinstance(planner, CRMGC) and planner.name == "crmgc"
    assert planner.settings.width == 12 and planner.settings.episodes == 3 and planner.settings.eta == 0.25
    with pytest.raises(InvalidParameterError):
        CRMGC(fallback="cen")


def test_plan_reports_gcn_facts(remaining):
    plan = CRMGC(**TINY).plan(remaining, seed=0)
    info = plan.info
    for key in ("gcn_connected", "fallback_used", "episodes", "k_star", "initialisation", "gcn_max_displacement_m"):
        assert key in info
    assert info["initialisation"] == "random" and info["episodes"] == 5
    assert plan.connected == is_connected(plan.targets)
    if info["gcn_connected"]:
        assert not info["fallback_used"]
        assert plan.J_s_m == pytest.approx(info["gcn_max_displacement_m"], rel=1e-5)
    json.dumps(plan.to_dict())


def test_disconnected_gcn_output_falls_back_to_gco(remaining):
    # The displacement output starts at the input (disconnected) and barely moves in 2 episodes.
    options = dict(TINY, episodes=2, output="displacement", displacement_scale=1.0)
    plan = CRMGC(**options).plan(remaining, seed=0)
    assert plan.info["gcn_connected"] is False and plan.info["fallback_used"] is True
    reference = iterate_to_connected(remaining, eta=0.3, epsilon=1.0)
    np.testing.assert_allclose(plan.targets, reference.positions)
    assert plan.info["k_star"] == reference.k_star and plan.connected

    paper = CRMGC(**options, fallback=None).plan(remaining, seed=0)
    assert paper.info["fallback_used"] is False and paper.info["gcn_connected"] is False
    assert not paper.connected  # never reported as healed


def test_already_connected_input_is_left_alone():
    x = np.array([[0.0, 0, 0], [100, 0, 0], [200, 0, 0]])
    plan = CRMGC(**TINY).plan(x)
    assert plan.connected and plan.J_s_m == 0.0 and plan.info["already_connected"]


def test_seed_makes_plans_reproducible(remaining):
    a = CRMGC(**TINY).plan(remaining, seed=3)
    b = CRMGC(**TINY).plan(remaining, seed=3)
    np.testing.assert_array_equal(a.targets, b.targets)
    c = CRMGC(**TINY, seed=3).plan(remaining, seed=99)  # the constructor seed wins
    np.testing.assert_array_equal(a.targets, c.targets)


def test_meta_store_is_used_for_stored_n_only(tmp_path, remaining):
    from usnet_opt.gcn.meta import meta_train_range

    planner = CRMGC(**TINY)
    n = len(remaining)
    meta_train_range(tmp_path / "m", n_min=n, n_max=n, settings=planner.settings, episodes=2, progress=False)
    with_meta = CRMGC(**TINY, meta_store=tmp_path / "m")
    plan = with_meta.plan(remaining, seed=0)
    assert plan.info["initialisation"] == "meta"
    if not is_connected(remaining[:-1]):
        with pytest.warns(MetaStoreCoverageWarning):
            assert with_meta.plan(remaining[:-1], seed=0).info["initialisation"] == "random"
    with pytest.raises(DataFileError, match="width"):
        CRMGC(**dict(TINY, width=20), meta_store=tmp_path / "m").plan(remaining)
    with pytest.raises(DataFileError):
        CRMGC(**TINY, meta_store=tmp_path / "missing").plan(remaining)


def test_surrogate_option_is_passed_through(remaining):
    plan = CRMGC(**TINY, surrogate="mst").plan(remaining)
    assert plan.info["surrogate"] == "mst"


def test_flown_as_controller_by_the_planner_adapter():
    controller = PlannerController(CRMGC(**TINY))
    assert controller.name == "crmgc" and controller.describe()["flown_as"] == "controller"


def test_plan_command_with_crmgc(tmp_path, remaining, capsys):
    from usnet_opt.cli import main
    from usnet_opt.swarm import load_positions, save_positions

    path = save_positions(tmp_path / "rest.csv", remaining)
    out = tmp_path / "targets.csv"
    argv = ["plan", "--positions", str(path), "--method", "crmgc", "--option", "width=16", "--option", "episodes=3",
            "--json", "--out", str(out)]
    code = main(argv)
    payload = json.loads(capsys.readouterr().out)
    assert code == (0 if payload["connected"] else 1)
    assert {"J_s_m", "connected", "wall_time_s", "info", "solver"} <= set(payload)
    assert {"fallback_used", "gcn_connected"} <= set(payload["info"]) and payload["solver"] is None
    assert load_positions(out).shape == remaining.shape


def test_threads_option_is_restored(remaining):
    import torch

    before = torch.get_num_threads()
    seen = []
    planner = CRMGC(**TINY, threads=1)
    original = planner._train
    planner._train = lambda *a, **k: seen.append(torch.get_num_threads()) or original(*a, **k)
    planner.plan(remaining)
    assert seen == [1] and torch.get_num_threads() == before


# -- meta stores: the shipped one, and no silent fallback to random parameters -----------------------

def test_shipped_store_plans_with_meta_initialisation(remaining):
    import warnings

    planner = CRMGC(meta_store="shipped", episodes=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error", MetaStoreCoverageWarning)
        plan = planner.plan(remaining, seed=0)
    assert plan.info["initialisation"] == "meta" and plan.info["meta_store"] == "shipped"
    assert "meta_store_missing_n" not in plan.info
    described = planner.describe()
    assert described["meta_store"] == "shipped" and described["meta_store_path"].endswith("meta")
    json.dumps(plan.to_dict())
    # The shipped network is the fair preset's (width 128); another width is refused, clearly.
    with pytest.raises(DataFileError, match="width=128"):
        CRMGC(meta_store="shipped", width=64, episodes=1).plan(remaining)


def test_a_store_without_n_warns_and_says_so_in_the_info(tmp_path, remaining):
    from usnet_opt.gcn.meta import meta_train_range

    n = len(remaining)
    planner = CRMGC(**TINY)
    meta_train_range(tmp_path / "m", n_min=n - 3, n_max=n - 2, settings=planner.settings, episodes=1, progress=False)
    with pytest.warns(MetaStoreCoverageWarning, match=rf"n = {n} remaining UAVs \(it covers n = {n - 3}\.\.{n - 2}\)"):
        plan = CRMGC(**TINY, meta_store=tmp_path / "m").plan(remaining, seed=0)
    info = plan.info
    assert info["initialisation"] == "random" and info["meta_store_missing_n"] == n
    assert str(tmp_path / "m") in info["initialisation_reason"] and "covers n = " in info["initialisation_reason"]
    # A shared store outside the range it was trained for is not used silently either.
    meta_train_range(tmp_path / "s", n_min=2, n_max=10, settings=planner.settings, episodes=1, mode="shared",
                     progress=False)
    with pytest.warns(MetaStoreCoverageWarning, match="covers n = 2..10"):
        shared = CRMGC(**TINY, meta_store=tmp_path / "s").plan(remaining, seed=0)
    assert shared.info["meta_store_missing_n"] == n and shared.info["initialisation"] == "random"


def test_a_covered_n_does_not_warn_and_a_shared_store_is_read_once(tmp_path, remaining):
    import warnings

    from usnet_opt.gcn.meta import meta_train_range
    from usnet_opt.gcn.store import MetaStore

    planner = CRMGC(**TINY)
    meta_train_range(tmp_path / "s", n_min=2, n_max=200, settings=planner.settings, episodes=1, mode="shared",
                     progress=False)
    with_meta = CRMGC(**TINY, meta_store=tmp_path / "s")
    calls = []
    original = MetaStore.load
    MetaStore.load = lambda self, *a, **k: calls.append(a) or original(self, *a, **k)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", MetaStoreCoverageWarning)
            for subset in (remaining, remaining[:-5]):
                info = with_meta.plan(subset, seed=0).info
                assert info["initialisation"] == "meta" or info["already_connected"]
    finally:
        MetaStore.load = original
    assert len(calls) == 1


def test_plan_command_with_the_shipped_store(tmp_path, remaining, capsys):
    from usnet_opt.cli import main
    from usnet_opt.swarm import save_positions

    path = save_positions(tmp_path / "rest.csv", remaining)
    code = main(["plan", "--positions", str(path), "--method", "crmgc", "--option", "meta_store=shipped",
                 "--option", "episodes=2", "--json"])
    payload = json.loads(capsys.readouterr().out)
    assert code == (0 if payload["connected"] else 1)
    assert payload["info"]["initialisation"] == "meta" and payload["info"]["meta_store"] == "shipped"


def _largest_distance_to_centroid(targets: np.ndarray) -> float:
    return float(np.linalg.norm(targets - targets.mean(axis=0), axis=1).max())


# Two drawn cases: the degenerate default collapsed every swarm, whatever the seed and count (and
# the test below shows the property catching it on a fixed one).
@settings(max_examples=2, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), destroyed=st.integers(10, 150))
def test_default_crmgc_is_not_degenerate(seed, destroyed):
    # The degenerate default (eq. d_range as printed, eta = 0.3: a nearly complete VRG) sent
    # every UAV to one point, within a metre of it; a fair plan keeps the swarm's extent.
    from usnet_opt.swarm import generate_connected_swarm

    swarm = generate_connected_swarm(200, seed=seed)
    remaining = np.delete(swarm, destroy_breaking(swarm, destroyed, seed=seed), axis=0)
    plan = CRMGC().plan(remaining, seed=seed)
    assert plan.connected
    assert _largest_distance_to_centroid(plan.targets) > 100.0


def test_printed_eta_reading_is_the_degenerate_one(remaining):
    # The same planner with eq. (d_range) read as printed collapses the swarm: the property
    # above would have caught the old default.
    collapsed = CRMGC(eta_reading="printed", episodes=50).plan(remaining, seed=0)
    assert _largest_distance_to_centroid(collapsed.targets) < 5.0
    fair = CRMGC(episodes=50).plan(remaining, seed=0)
    assert _largest_distance_to_centroid(fair.targets) > 100.0


def test_threads_policy():
    from usnet_opt.methods.crmgc import AUTO_SINGLE_THREAD_SIZE, online_threads

    assert online_threads(190, 128, available=2) == 1
    assert online_threads(200, 500, available=2) == 1  # the authors' width at the paper's N
    assert online_threads(AUTO_SINGLE_THREAD_SIZE // 64 + 1, 64, available=2) == 2
    assert online_threads(10_000, 128, available=1) == 1  # a campaign worker's cap is kept
    with pytest.raises(InvalidParameterError, match="threads"):
        CRMGC(threads=0)
    with pytest.raises(InvalidParameterError, match="threads"):
        CRMGC(threads="many")


# ---------------------------------------------------------------- large swarms: no n x n array
def test_crmgc_on_1700_uavs_builds_one_dense_n_by_n_tensor_at_most(monkeypatch):
    # The paper's eta = 0.3: the VRG holds about 40% of all pairs, built as CSR; the one n x n
    # tensor is the propagation matrix expanded from it for BLAS, which the products read.
    from usnet_opt.gcn import layers

    positions = large_remaining(3400, seed=11)
    n = positions.shape[0]
    spy = SquareTensorSpy(n)
    planner = CRMGC(width=8, layers=2, episodes=2, fallback=None)
    with spy.mode:
        plan = planner.plan(positions, seed=0)
    assert plan.info["episodes"] == 2
    made = [op for op, _ in spy.seen if op not in ("aten.mm.default", "aten.addmm.default")]
    assert made == ["aten._to_dense.default"]
    # Past the dense matrix's memory bound the products read the CSR values: no n x n tensor.
    monkeypatch.setattr(layers, "DENSE_PRODUCT_MAX_BYTES", 0)
    spy = SquareTensorSpy(n)
    with spy.mode:
        planner.plan(positions, seed=0)
    assert spy.seen == []
    # The spy does see a dense propagation matrix when one is forced (the check can fail).
    from usnet_opt.gcn.online import prepare_propagation

    with spy.mode:
        prepare_propagation(positions, representation="dense")
    assert spy.seen


def test_crmgc_on_3200_uavs_stays_far_below_n_squared_memory():
    # A sparse VRG (eta = 0, d_v = d_min) so that the edges themselves are O(n): every array of
    # the planner's NumPy/SciPy side must then be far below one n x n boolean matrix.
    positions = large_remaining(6400, seed=12)
    n = positions.shape[0]
    planner = CRMGC(width=8, layers=2, episodes=2, fallback=None, eta=0.0, output="displacement")
    peak = peak_numpy_bytes(lambda: planner.plan(positions, seed=0))
    assert peak < n * n / 2, f"peak {peak / 1e6:.1f} MB against n^2 = {n * n / 1e6:.1f} MB"


def test_the_gco_fallback_contracts_where_epsilon_one_swaps_two_uavs():
    # Two UAVs 5 km apart: the GCN's output stays apart, and at epsilon = 1 the GCO fallback swaps
    # them for ever (no fallback, not connected); it runs again at the authors' epsilon = 0.99.
    apart = np.array([[0.0, 0, 0], [5000.0, 0, 0]])
    plan = CRMGC(**dict(TINY, episodes=2, output="displacement", displacement_scale=1.0)).plan(apart, seed=0)
    assert plan.info["gcn_connected"] is False and plan.info["fallback_used"] is True
    assert plan.info["fallback_epsilon"] == 0.99 and plan.info["fallback_reason"] == "connected"
    assert plan.connected and 2440.0 <= plan.J_s_m < 2600.0


# -- the default start: the shipped meta initialisation where it applies ------------------------

def test_default_starts_from_the_shipped_meta_initialisation_where_it_fits(remaining):
    import warnings

    from usnet_opt.methods.gcn2017 import GCN2017

    with warnings.catch_warnings():
        warnings.simplefilter("error", MetaStoreCoverageWarning)
        default = CRMGC(episodes=3).plan(remaining, seed=0)
        assert default.info["initialisation"] == "meta" and default.info["meta_store"] == "auto"
        # The shipped network is the fair preset's: another width starts randomly, saying why,
        # without an error or a warning (an explicit store would raise).
        narrow = CRMGC(**TINY).plan(remaining, seed=0)
    assert narrow.info["initialisation"] == "random" and "width" in narrow.info["initialisation_reason"]
    with pytest.raises(DataFileError, match="width"):
        CRMGC(**TINY, meta_store="shipped").plan(remaining)
    # The same plan as naming the shipped store; None always starts randomly.
    shipped = CRMGC(episodes=3, meta_store="shipped").plan(remaining, seed=0)
    np.testing.assert_array_equal(default.targets, shipped.targets)
    assert CRMGC(episodes=3, meta_store=None).plan(remaining, seed=0).info["initialisation"] == "random"
    # The meta parameters are CR-MGC's (GCO propagation): GCN-2017 does not take them.
    assert GCN2017().meta_store is None


def test_default_outside_the_shipped_range_starts_randomly_without_a_warning():
    import warnings

    positions = large_remaining(440, seed=3)
    assert positions.shape[0] > 200
    with warnings.catch_warnings():
        warnings.simplefilter("error", MetaStoreCoverageWarning)
        plan = CRMGC(episodes=2).plan(positions, seed=0)
    info = plan.info
    assert info["initialisation"] == "random" and info["meta_store_missing_n"] == positions.shape[0]
    assert "covers n = 2..200" in info["initialisation_reason"]
