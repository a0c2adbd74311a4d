"""Fixtures of the GCN tests: small disconnected instances (seeded)."""

from __future__ import annotations

import numpy as np
import pytest

from usnet_opt.graph import is_connected
from usnet_opt.swarm import generate_connected_swarm


def disconnected_rest(n_uavs: int, destroyed: int, seed: int) -> np.ndarray:
    """A seeded connected swarm minus ``destroyed`` random UAVs, redrawn until the rest is split."""
    swarm = generate_connected_swarm(n_uavs, seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(1000):
        keep = np.sort(rng.choice(n_uavs, n_uavs - destroyed, replace=False))
        if not is_connected(swarm[keep]):
            return swarm[keep]
    raise RuntimeError("no disconnecting destruction found")


@pytest.fixture(scope="session")
def split60() -> np.ndarray:
    """60 remaining UAVs of a 200-UAV swarm (140 destroyed), disconnected."""
    return disconnected_rest(200, 140, seed=3)


@pytest.fixture(scope="session")
def split150() -> np.ndarray:
    return disconnected_rest(200, 50, seed=4)
