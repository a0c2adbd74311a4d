"""Shared fixtures and the hypothesis profiles.

Profiles: ``ci`` (the default: derandomised, no deadline, a few hundred examples per property)
and ``thorough`` (thousands). Choose with ``pytest --hypothesis-profile thorough``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci",
    derandomize=True,
    deadline=None,
    max_examples=200,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    print_blob=True,
)
settings.register_profile(
    "thorough",
    derandomize=False,
    deadline=None,
    max_examples=3000,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.load_profile("ci")


@pytest.fixture(scope="session")
def swarm200() -> np.ndarray:
    """A connected 200-UAV swarm in the paper's box (seed 0)."""
    from usnet_opt.swarm import generate_connected_swarm

    return generate_connected_swarm(200, seed=0)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
