"""Known-answer catalogue shared by the solver tests: instances of P1 with optima derived by hand.

* ``two-points``: two UAVs 200 m apart, R = 120 m: both move (200 - 120) / 2 = 40 m.
* ``three-collinear``: 0, 200, 400 m on a line: the ends move 80 m inwards, the middle stays;
  a tree must be a path a-b-c (a-c is 400 - 2t <= 120 only for t >= 140), and
  x_c - x_a <= 2R gives 400 - 2t <= 240, t >= 80 = D - R.
* ``uneven-collinear``: 0, 150, 400 m: x_a = 80, x_b = 200, x_c = 320 is feasible with t = 80;
  the path argument above gives 400 - 2t <= 240 again, so 80 is optimal.
* ``tripod``: a UAV at the centre and three at 300 m from it, 120 degrees apart (their
  circumcentre): a tree on the four either is the star around the centre, whose centre must be
  within t + R of all three (every point is at least 300 m from one of them), so t >= 180, or
  links two outer UAVs 519.6 m apart, t >= (519.6 - 120) / 2 > 180; the star with the outer
  UAVs flown 180 m in gives 180. The cut and projection bounds give 90 and 105, the star bound 180.
* ``connected``: already connected, optimum 0.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

KNOWN_ANSWERS = {
    "two-points": (np.array([[0.0, 0.0, 0.0], [200.0, 0.0, 0.0]]), 40.0),
    "two-points-3d": (np.array([[10.0, 20.0, 5.0], [10.0 + 120.0, 20.0 + 160.0, 5.0]]), 40.0),
    "three-collinear": (np.array([[0.0, 0.0, 50.0], [200.0, 0.0, 50.0], [400.0, 0.0, 50.0]]), 80.0),
    "uneven-collinear": (np.array([[0.0, 0.0, 0.0], [150.0, 0.0, 0.0], [400.0, 0.0, 0.0]]), 80.0),
    "tripod": (np.array([[0.0, 0.0, 0.0], [0.0, 300.0, 0.0], [-300.0 * np.sqrt(0.75), -150.0, 0.0],
                         [300.0 * np.sqrt(0.75), -150.0, 0.0]]), 180.0),
    "connected": (np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [100.0, 100.0, 0.0], [0, 50.0, 60.0]]), 0.0),
}

def benchmark_instance(remaining: int, seed: int) -> np.ndarray:
    """The instance of benchmarks/bench_solvers.py: seed s removes 200 - remaining UAVs."""
    from usnet_opt.graph import is_connected
    from usnet_opt.swarm import generate_connected_swarm

    keep = np.ones(200, dtype=bool)
    keep[np.random.default_rng(seed).choice(200, 200 - remaining, replace=False)] = False
    positions = generate_connected_swarm(200, seed=seed)[keep]
    assert not is_connected(positions)
    return positions


#: The shrunk range of the convex models costs at most ~1.2e-4 m per hop at R = 120 m.
ANSWER_TOLERANCE = 1e-3

#: The time limit of a solve or a SCIP round that a test needs to end by itself (proven, solved
#: or interrupted): a guard against a hang, never the reason it stops. Such a solve ends when its
#: gap closes, after a count of nodes that is the same on every machine, so a loaded machine only
#: makes it take longer; a limit of a few seconds would make its answer depend on the load.
PROOF_TIME_LIMIT = 600.0


def enumerated_sizes(smallest: int) -> list:
    """Parameters of the tests that check a search against every spanning tree of small swarms.

    ``(smallest, 4)`` UAVs in the default run (at most 16 trees to enumerate), 5 UAVs (125 trees,
    a tree SOCP each) in the slow run; a test draws its swarm with
    ``small_swarms(min_size=sizes[0], max_size=sizes[1])``.
    """
    return [pytest.param((smallest, 4), id=f"{smallest}-4"), pytest.param((5, 5), id="5", marks=pytest.mark.slow)]


def ticking_clock(step: float = 1.0):
    """A fake clock for a ``clock`` seam: each call returns ``step`` more than the last (0 first).

    Time read on it counts calls, so a stall or a time limit comes after the same work on any
    machine (e.g. :func:`solvers.tree_search.tree_branch_and_bound` reads it about once per node).
    """
    calls = itertools.count()
    return lambda: step * next(calls)


@pytest.fixture(params=sorted(KNOWN_ANSWERS))
def known_answer(request):
    positions, optimum = KNOWN_ANSWERS[request.param]
    return request.param, positions.copy(), optimum
