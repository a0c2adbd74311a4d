"""MORPHICA's N = 1,000 benchmark: its swarms, damage rule, cases and published table."""

from __future__ import annotations

import random

import numpy as np
import pytest

from usnet_opt.errors import DataFileError, InvalidParameterError
from usnet_opt.graph import is_connected
from usnet_opt.sim import morphica_instances as benchmark
from usnet_opt.sim.morphica_instances import (
    PUBLISHED_METHODS,
    SWARM_SIZES,
    benchmark_case,
    benchmark_cases,
    benchmark_destroyed,
    benchmark_link_model,
    benchmark_setting,
    benchmark_healed,
    benchmark_step,
    benchmark_swarm,
    morphica_published_table,
)
from usnet_opt.sim.shipped_data import indices_sha256


@pytest.mark.parametrize("n_uavs", SWARM_SIZES)
def test_every_shipped_swarm_is_connected_and_inside_its_area(n_uavs):
    swarm = benchmark_swarm(n_uavs)
    setting = benchmark_setting(n_uavs)
    assert swarm.shape == (n_uavs, 3)
    assert is_connected(swarm, benchmark_link_model())
    assert (swarm >= 0).all() and (swarm <= np.array(setting.area_m)).all()


def test_the_n1000_setting_is_the_benchmarks():
    setting = benchmark_setting(1000)
    assert setting.area_m == (2250.0, 2250.0, 100.0)
    assert (setting.max_steps, setting.censor_step) == (1800, 1799)
    assert setting.destroyed_counts == tuple(range(50, 1000, 50))


def test_the_damage_rule_is_morphicas_seeding():
    # random.seed(seed[c] + 1718) with seed = range(7, 10007), then random.sample(range(N), D).
    random.seed(7 + 1718)
    assert benchmark_destroyed(0, 50) == random.sample(range(1000), 50)
    random.seed(12 + 7 + 1718)
    assert benchmark_destroyed(12, 500) == random.sample(range(1000), 500)


def test_at_500_destroyed_the_cases_are_the_ablation_logs_seed_indices_0_to_49():
    # Logs/manuscript_revision/ablation/no-P_d500_50cases.txt lists cases 0..49: every draw disconnects.
    assert [case.seed_index for case in benchmark_cases(500)] == list(range(50))


def test_at_50_destroyed_connected_draws_are_skipped():
    cases = benchmark_cases(50)
    assert len(cases) == 50
    assert [case.seed_index for case in cases[:4]] == [4, 7, 12, 17]
    assert cases[-1].seed_index == 130  # 81 of the first 131 draws leave the swarm connected
    swarm = benchmark_swarm(1000)
    for skipped in (0, 1, 2, 3, 5, 6):
        assert is_connected(np.delete(swarm, benchmark_destroyed(skipped, 50), axis=0), benchmark_link_model())


def test_at_100_destroyed_the_cases_are_the_published_audits():
    # Paper/tables/supplement_audit.json lists, per cell of the N = 1,000 table, the seed indices
    # of its 50 cases; at D = 100 (draws 5, 8, 18, 30, 31, 38, 43, 49, 55 stay connected):
    published = [0, 1, 2, 3, 4, 6, 7, 9, 10, 11, 12, 13, 14, 15, 16, 17, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29,
                 32, 33, 34, 35, 36, 37, 39, 40, 41, 42, 44, 45, 46, 47, 48, 50, 51, 52, 53, 54, 56, 57, 58]
    assert [case.seed_index for case in benchmark_cases(100)] == published


def test_cases_disconnect_and_carry_their_hash():
    swarm = benchmark_swarm(1000)
    for case in benchmark_cases(900)[:5] + benchmark_cases(50)[:5]:
        assert case.destroyed == tuple(sorted(benchmark_destroyed(case.seed_index, case.destroyed_count)))
        assert case.destroyed_sha256 == indices_sha256(case.destroyed)
        assert not is_connected(np.delete(swarm, list(case.destroyed), axis=0), benchmark_link_model())
    assert benchmark_case(900, 3) == benchmark_cases(900)[3]


def test_smaller_swarms_follow_the_same_rule():
    setting = benchmark_setting(50)
    assert setting.area_m[0] == 500.0 and setting.max_steps == 400
    assert setting.destroyed_counts[:4] == (3, 5, 8, 10)
    assert benchmark_setting(20).destroyed_counts == tuple(range(1, 19))
    cases = benchmark_cases(10, n_uavs=50, max_cases=5)
    assert len(cases) == 5 and all(len(case.destroyed) == 10 for case in cases)


def test_published_table_matches_its_aggregates():
    rows = morphica_published_table()
    assert len(rows) == 19 * len(PUBLISHED_METHODS)
    mean = {method: np.mean([row.rmst_steps for row in rows if row.method == method]) for method in PUBLISHED_METHODS}
    failures = {method: sum(row.failures for row in rows if row.method == method) for method in PUBLISHED_METHODS}
    assert round(mean["MORPHICA"], 1) == 226.9 and failures["MORPHICA"] == 0
    assert round(mean["CEN"], 1) == 950.4 and failures["CEN"] == 137
    assert round(mean["HERO"], 1) == 1725.7 and failures["HERO"] == 911
    assert all(row.rmst_ci_low <= row.rmst_steps <= row.rmst_ci_high for row in rows)


@pytest.mark.parametrize("call", [
    lambda: benchmark_setting(300),
    lambda: benchmark_swarm(0),
    lambda: benchmark_cases(999),
    lambda: benchmark_cases(0),
    lambda: benchmark_cases(50, max_cases=0),
    lambda: benchmark_case(500, 50),
    lambda: benchmark_destroyed(-1, 5),
    lambda: benchmark_destroyed(0, 1000),
])
def test_bad_parameters_are_refused(call):
    with pytest.raises(InvalidParameterError):
        call()


def test_a_tampered_swarm_file_is_refused(monkeypatch):
    provenance = benchmark.morphica_provenance()
    tampered = {**provenance, "files": {**provenance["files"], "dagl_swarm_positions_20.csv": {"sha256": "0" * 64}}}
    monkeypatch.setattr(benchmark, "morphica_provenance", lambda: tampered)
    benchmark._swarm.cache_clear()
    try:
        with pytest.raises(DataFileError, match="sha256"):
            benchmark_swarm(20)
    finally:
        benchmark._swarm.cache_clear()


def _their_loop(swarm, alive, method, max_steps):
    """MORPHICA's ``Swarm.solve``, written out: move, count the clusters, break at one, return the loop index."""
    from usnet_opt.graph import number_of_clusters
    from usnet_opt.methods.base import Observation

    positions = swarm.copy()
    connected = number_of_clusters(positions[alive], benchmark_link_model()) == 1
    for step in range(max_steps):
        observation = Observation(step=step + 1, positions=positions, alive=alive, destroyed_now=np.flatnonzero(~alive),
                                  connected=connected, link_model=benchmark_link_model(), speed=1.0,
                                  rng=np.random.default_rng(0))
        positions = positions + method.velocities(observation) * alive[:, None]
        connected = number_of_clusters(positions[alive], benchmark_link_model()) == 1
        if connected:
            break
    return step


@pytest.mark.parametrize("max_steps", [200, 91, 90, 50])
def test_benchmark_step_is_the_index_their_loop_returns(max_steps):
    # Two pairs 300 m apart on a line: CEN closes the gap to 120 m after exactly 90 moves. Their
    # loop returns 89; with 90 or 50 steps in all it ends at its last index, the censoring step.
    from usnet_opt.methods.cen import CEN
    from usnet_opt.sim.simulator import simulate

    swarm = np.array([[0.0, 0, 50], [100.0, 0, 50], [400.0, 0, 50], [500.0, 0, 50], [1000.0, 0, 50]])
    alive = np.array([True, True, True, True, False])
    setting = benchmark.BenchmarkSetting(n_uavs=5, area_m=(1000.0, 1000.0, 100.0), max_steps=max_steps)
    result = simulate(swarm, CEN(), destroyed=[4], horizon=max_steps, link_model=benchmark_link_model())
    assert result.steps_to_connect == (90 if max_steps >= 90 else None)
    logged = _their_loop(swarm, alive, CEN(), max_steps)
    assert benchmark_step(result.steps_to_connect, setting) == logged == min(89, max_steps - 1)
    # The table counts a run logged at the censoring step as failed, even one that healed there.
    assert benchmark_healed(result.steps_to_connect, setting) == (max_steps > 90)


def test_benchmark_step_conventions_and_bad_input():
    setting = benchmark_setting(1000)
    assert [benchmark_step(t, setting) for t in (None, 0, 1, 2, 1799, 1800, 5000)] == [1799, 0, 0, 1, 1798, 1799, 1799]
    from usnet_opt.sim.instance_sets import instance_set

    assert benchmark_step(None, instance_set("morphica-n1000")) == 1799
    for bad in (-1, 2.5, "3"):
        with pytest.raises(InvalidParameterError, match="steps_to_connect"):
            benchmark_step(bad, setting)
    with pytest.raises(InvalidParameterError, match="setting"):
        benchmark_step(10, object())
