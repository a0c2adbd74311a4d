"""What several checks share: the seeded one-off UEDs of the paper's swarm and the per-run cache."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["CACHE", "destroyed_instances"]

#: Results shared by several checks of one ledger run (campaigns, sweeps, meta parameters), by seed.
CACHE: dict[str, Any] = {}


def _paper_swarm():
    from usnet_opt.swarm import generate_connected_swarm

    return generate_connected_swarm(200, seed=0)


def destroyed_instances(counts: list[int], reps: int, seed: int) -> list[tuple[int, int, np.ndarray]]:
    """Remaining positions after seeded breaking one-off UEDs of the seed-0 paper swarm."""
    from usnet_opt.sim.ued import destroy_breaking

    swarm = _paper_swarm()
    instances = []
    for k in counts:
        for rep in range(reps):
            trial_seed = seed * 1000 + rep
            destroyed = destroy_breaking(swarm, k, seed=trial_seed)
            instances.append((k, trial_seed, np.delete(swarm, destroyed, axis=0)))
    return instances
