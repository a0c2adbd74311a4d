"""Tests of usnet_opt.sim.ued: one-off, regional and general UEDs and the shipped scenarios."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from usnet_opt.errors import DataFileError, DestructionNotFoundError, InvalidParameterError
from usnet_opt.graph import is_connected
from usnet_opt.sim.ued import (
    DestructionEvent,
    destroy_breaking,
    destroy_random,
    destroy_region,
    load_scenario_file,
    load_scenarios,
    scenario_by_name,
)


@given(n=st.integers(1, 300), data=st.data())
def test_destroy_random_is_seeded_distinct_and_in_range(n, data):
    k = data.draw(st.integers(0, n))
    seed = data.draw(st.integers(0, 2**32 - 1))
    first = destroy_random(n, k, seed=seed)
    assert np.array_equal(first, destroy_random(n, k, seed=seed))
    assert first.size == k == np.unique(first).size
    assert k == 0 or (first.min() >= 0 and first.max() < n)


def test_destroy_random_rejects_more_than_available():
    with pytest.raises(InvalidParameterError, match="'k'"):
        destroy_random(5, 6)


def test_destroy_breaking_disconnects(swarm200):
    for k in (10, 100, 190):
        destroyed = destroy_breaking(swarm200, k, seed=k)
        keep = np.setdiff1d(np.arange(200), destroyed)
        assert destroyed.size == k
        assert not is_connected(swarm200[keep])


def test_destroy_breaking_reports_impossible_cases():
    # A tight ball: every subset stays connected, so no breaking destruction exists.
    ball = np.random.default_rng(0).uniform(0, 10, (30, 3))
    with pytest.raises(DestructionNotFoundError, match="no destruction"):
        destroy_breaking(ball, 5, seed=0, max_attempts=50)
    with pytest.raises(DestructionNotFoundError, match="at least 2"):
        destroy_breaking(ball, 29)


def test_destroy_region_selects_the_ball():
    positions = np.array([[0, 0, 0], [5, 0, 0], [20, 0, 0.0]])
    assert destroy_region(positions, (0, 0, 0), 5.0).tolist() == [0, 1]
    with pytest.raises(InvalidParameterError, match="'centre'"):
        destroy_region(positions, (0, np.nan, 0), 5.0)


def test_shipped_scenarios_match_the_paper_text():
    scenarios = load_scenarios()
    assert [s.name for s in scenarios] == [f"general-{i:02d}" for i in range(1, 11)]
    first = scenario_by_name("general-01")
    # Fig. 13/14 text: 50, 8, 9, 7 and 20 UAVs at steps 10, 90, 100, 131 and 230 (+1 at 310).
    assert [(e.step, e.count) for e in first.events] == [(10, 50), (90, 8), (100, 9), (131, 7), (230, 20), (310, 1)]
    assert first.horizon == 450
    with pytest.raises(InvalidParameterError, match="general-01"):
        scenario_by_name("general-99")


def test_event_never_destroys_more_than_remain():
    alive = np.zeros(10, dtype=bool)
    alive[:3] = True
    chosen = DestructionEvent(step=1, count=8).choose(np.zeros((10, 3)), alive, np.random.default_rng(0))
    assert sorted(chosen.tolist()) == [0, 1, 2]


def test_scenario_file_round_trip_and_bad_file(tmp_path):
    good = tmp_path / "s.json"
    good.write_text(json.dumps({"scenarios": [{"name": "mine", "events": [{"step": 4, "destroy": 2}]}]}))
    (scenario,) = load_scenario_file(good)
    assert scenario.name == "mine" and scenario.events[0].count == 2
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"scenarios": [{"events": []}]}))
    with pytest.raises(DataFileError):
        load_scenario_file(bad)
    with pytest.raises(DataFileError):
        load_scenario_file(tmp_path / "missing.json")
