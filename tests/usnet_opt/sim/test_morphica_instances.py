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
