"""Tests of the optimality-gap analysis (validation.gaps) on instances with known optima."""

from __future__ import annotations

import numpy as np
import pytest

from validation.gaps import gap_rows, gap_table, summarise_gaps


def test_two_points_known_optimum():
    # Two UAVs 300 m apart: the optimum moves each (300 - 120) / 2 = 90 m towards the other.
    positions = np.array([[0.0, 0, 0], [300.0, 0, 0]])
    rows = {row["planner"]: row for row in gap_rows(positions, {"mst-socp": {}, "gco": {}, "cen": {}})}
    assert rows["mst-socp"]["lower_bound_m"] == pytest.approx(90.0, rel=1e-6)
    assert rows["mst-socp"]["J_s_m"] == pytest.approx(90.0, rel=1e-4)
    assert rows["mst-socp"]["ratio_to_bound"] == pytest.approx(1.0, rel=1e-4)
    assert rows["cen"]["J_s_m"] == pytest.approx(90.0, abs=1.0)
    assert rows["cen"]["connected"] and rows["mst-socp"]["connected"]
    # The GCO at epsilon = 1 swaps two nodes forever; the planner reruns it at the authors' 0.99, whose
    # contracting iteration stops once the two UAVs are within range: a little above the optimum.
    assert rows["gco"]["connected"] and 1.0 <= rows["gco"]["ratio_to_bound"] < 1.05
    assert rows["gco"]["best_known_m"] == pytest.approx(90.0, rel=1e-4)


def test_a_failing_planner_is_a_row_not_a_crash():
    positions = np.array([[0.0, 0, 0], [300.0, 0, 0]])
    rows = gap_rows(positions, {"gco": {"no_such_option": 1}, "cen": {}})
    broken = rows[0]
    assert broken["status"] == "error" and not broken["connected"] and "no_such_option" in broken["error"]
    assert rows[1]["connected"]


def test_table_and_summary():
    instances = [
        ("a", np.array([[0.0, 0, 0], [300.0, 0, 0], [0.0, 300, 0]])),
        ("b", np.array([[0.0, 0, 0], [200.0, 0, 0], [400.0, 0, 0]])),
    ]
    frame = gap_table(instances, {"mst-socp": {}, "gco": {}})
    assert set(frame["instance"]) == {"a", "b"} and len(frame) == 4
    summary = summarise_gaps(frame)
    assert set(summary["planner"]) == {"mst-socp", "gco"}
    assert (summary["connected_share"] == 1.0).all()
    # No planner beats the certified bound.
    assert (frame["J_s_m"] >= frame["lower_bound_m"] - 1e-6).all()


def test_planners_under_labels():
    # One method under two settings, each row named by its label.
    positions = np.array([[0.0, 0, 0], [300.0, 0, 0]])
    rows = gap_rows(positions, {"cen": {}, "cen-again": {}}, method_names={"cen-again": "cen"})
    assert [row["planner"] for row in rows] == ["cen", "cen-again"]
    assert rows[0]["J_s_m"] == pytest.approx(rows[1]["J_s_m"]) and "error" not in rows[1]
