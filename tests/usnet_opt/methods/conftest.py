"""Fixtures of the method tests: flying a method over a cell of MORPHICA's N = 1,000 benchmark."""

from __future__ import annotations

from typing import Callable

import numpy as np
import pytest


@pytest.fixture
def morphica_cell() -> Callable:
    """``morphica_cell(make_method, published_name, destroyed)`` -> (logged steps of the 50 cases, published row).

    Flies a fresh ``make_method()`` on every case of ``destroyed`` destroyed UAVs of
    ``morphica-n1000`` over the benchmark's horizon and maps each run to the step MORPHICA's logs
    record (:func:`usnet_opt.sim.morphica_instances.benchmark_step`).
    """
    from usnet_opt.sim.instance_sets import instance_set
    from usnet_opt.sim.morphica_instances import benchmark_step, morphica_published_table
    from usnet_opt.sim.simulator import simulate

    def fly(make_method: Callable, published_name: str, destroyed: int):
        benchmark = instance_set("morphica-n1000")
        steps = []
        for case in benchmark.cases(destroyed):
            result = simulate(benchmark.swarm(), make_method(), destroyed=list(case.destroyed),
                              horizon=benchmark.horizon, link_model=benchmark.link_model(), seed=case.seed_index)
            steps.append(benchmark_step(result.steps_to_connect, benchmark))
        row = next(r for r in morphica_published_table() if r.method == published_name and r.destroyed == destroyed)
        return np.array(steps, dtype=float), row

    return fly
