"""Helpers of the large-swarm tests of the GCN methods: no dense n x n tensor, and peak memory."""

from __future__ import annotations

import numpy as np
import torch

from usnet_opt.sim.ued import destroy_breaking

__all__ = ["SquareTensorSpy", "large_remaining", "peak_numpy_bytes"]


class SquareTensorSpy:
    """Records every torch op (forward and backward) that takes or returns a strided tensor with
    two dimensions of at least ``n`` (a dense n x n matrix)."""

    def __init__(self, n: int) -> None:
        from torch.utils._python_dispatch import TorchDispatchMode

        spy = self

        class Mode(TorchDispatchMode):
            def __torch_dispatch__(self, func, types, args=(), kwargs=None):
                out = func(*args, **(kwargs or {}))
                for value in torch.utils._pytree.tree_leaves((args, kwargs, out)):
                    if (isinstance(value, torch.Tensor) and value.layout == torch.strided and value.dim() >= 2
                            and sorted(value.shape)[-2] >= spy.n):
                        spy.seen.append((str(func), tuple(value.shape)))
                return out

        self.n = n
        self.seen: list[tuple[str, tuple[int, ...]]] = []
        self.mode = Mode()


def large_remaining(n_total: int, seed: int) -> np.ndarray:
    from usnet_opt.swarm import generate_connected_swarm, paper_density_box

    swarm = generate_connected_swarm(n_total, seed=seed, box=paper_density_box(n_total))
    return np.delete(swarm, destroy_breaking(swarm, n_total // 2, seed=seed), axis=0)


def peak_numpy_bytes(work) -> int:
    import tracemalloc

    tracemalloc.start()
    try:
        work()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
