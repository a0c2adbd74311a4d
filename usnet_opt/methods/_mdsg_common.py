"""Pieces shared by the MDSG-GC, MDSG-APF and DEMD methods (private).

* :func:`active_axes`: the planar setting (every UAV at one z) works on x and y only;
* :func:`hop_counts`: hop distances on the link graph (``inf`` where unreachable);
* :func:`shrink_to_connect`: the connected-by-construction fallback plan;
* :class:`TargetController`: plan targets at each destruction from the full observation (the
  destroyed UAVs' frozen positions included), fly straight at v_0, land exactly, stop once
  connected; every plan is re-checked by :func:`usnet_opt.methods.base.checked_plan`;
* :class:`DeepGCN`: the 8-layer graph-convolution stack both GCN methods use.
"""

from __future__ import annotations

import time
from abc import abstractmethod
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
from scipy.sparse import csgraph, csr_matrix

from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.graph import adjacency, is_connected
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import Controller, Observation, Plan, checked_plan, unit_directions

__all__ = ["active_axes", "hop_counts", "shrink_to_connect", "TargetController", "build_deep_gcn", "check_fallback",
           "check_threads", "prepare_torch", "torch_threads"]


def active_axes(positions: np.ndarray) -> int:
    """2 when every UAV has the same z (the planar setting, z kept), else 3."""
    return 2 if positions.shape[0] == 0 or float(np.ptp(positions[:, 2])) == 0.0 else 3


def hop_counts(positions: np.ndarray, link_model: LinkModel) -> np.ndarray:
    """Hop distances (N, N) on the link graph of ``positions``; ``inf`` between components."""
    matrix = csr_matrix(adjacency(positions, link_model, representation="sparse"))
    return csgraph.shortest_path(matrix, directed=False, unweighted=True)


def prepare_torch() -> None:
    """Import torch and what its first optimiser step loads (``torch._dynamo``, about a second of
    CPU time), once per process: called by the GCN methods' constructors, so that a plan's time
    measures planning (as importing :mod:`usnet_opt.gcn.online` does for CR-MGC)."""
    import torch  # noqa: F401
    import torch._dynamo  # noqa: F401


def check_threads(value: Any, owner: str) -> int | str | None:
    """``value`` if it is ``"auto"``, None or an int >= 1, else InvalidParameterError."""
    if value is None or value == "auto" or (isinstance(value, (int, np.integer)) and not isinstance(value, bool)
                                            and value >= 1):
        return value if value is None or value == "auto" else int(value)
    raise InvalidParameterError(parameter_message("threads", owner, "'auto', None or an int >= 1", value))


@contextmanager
def torch_threads(count: int | str | None, *, rows: int = 0, width: int = 0) -> Iterator[None]:
    """torch's intra-op threads set to ``count`` for the block and restored after (None: left as they are).

    ``"auto"`` is CR-MGC's measured policy (:func:`usnet_opt.methods.crmgc.online_threads`) for
    ``rows`` node rows (every graph of a batch counted) at ``width`` hidden columns: one thread up
    to 200 x 512 hidden activations, torch's setting beyond (campaign workers cap it at one).
    """
    import torch

    from usnet_opt.methods.crmgc import online_threads

    previous = torch.get_num_threads()
    if count == "auto":
        count = online_threads(rows, width, available=previous)
    if count is not None and count != previous:
        torch.set_num_threads(int(count))
    try:
        yield
    finally:
        if torch.get_num_threads() != previous:
            torch.set_num_threads(previous)


def shrink_to_connect(positions: np.ndarray, link_model: LinkModel, *, iterations: int = 40) -> np.ndarray:
    """Targets c + s (p - c) with c the centroid and the largest s in [0, 1] found by bisection
    that keeps them connected (s = 0 puts every UAV at c, which is connected)."""
    centre = positions.mean(axis=0, keepdims=True)
    if is_connected(positions, link_model):
        return positions.copy()
    low, high = 0.0, 1.0
    for _ in range(iterations):
        middle = 0.5 * (low + high)
        if is_connected(centre + middle * (positions - centre), link_model):
            low = middle
        else:
            high = middle
    return centre + low * (positions - centre)


def check_hops(value: Any, owner: str) -> tuple[int, ...]:
    """``value`` as a tuple of hop counts k >= 1 (a non-empty sequence), else InvalidParameterError."""
    chosen = tuple(value) if not isinstance(value, (str, bytes)) else ()
    if not chosen or any(isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1 for k in chosen):
        raise InvalidParameterError(parameter_message("hops", owner, "a non-empty sequence of ints >= 1", value))
    return tuple(int(k) for k in chosen)


def check_fallback(value: Any, owner: str) -> str | None:
    """``value`` if it is ``"shrink"`` or None, else InvalidParameterError."""
    if value not in ("shrink", None):
        raise InvalidParameterError(parameter_message("fallback", owner, "'shrink' or None", value))
    return value


class TargetController(Controller):
    """Plan targets once per destruction from the whole observation and fly them at v_0.

    Subclasses implement :meth:`plan_targets`, which sees the remaining UAVs and the destroyed
    UAVs' last positions (an empty array when none is known, e.g. under ``usnet-opt plan``,
    which is handed the remaining UAVs only).
    """

    fallback: str | None = "shrink"

    def reset(self, initial_positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> None:
        self._targets: np.ndarray | None = None
        self._seed = seed
        self._plans: list[Plan] = []

    @abstractmethod
    def plan_targets(self, remaining: np.ndarray, destroyed: np.ndarray, *, link_model: LinkModel,
                     seed: int | None) -> tuple[np.ndarray, dict[str, Any]]:
        """Targets (n, 3) for the remaining UAVs and the method's facts."""

    def plan_after(self, remaining: np.ndarray, destroyed: np.ndarray, *, link_model: LinkModel,
                   seed: int | None = 0) -> Plan:
        """One checked plan for ``remaining`` (n, 3) given the ``destroyed`` (m, 3) positions,
        with the fallback applied when the method's own targets are not connected."""
        start = time.perf_counter()
        if len(remaining) < 2 or is_connected(remaining, link_model):
            targets, info = remaining.copy(), {"already_connected": True}
        else:
            targets, info = self.plan_targets(remaining, destroyed, link_model=link_model, seed=seed)
            own = is_connected(targets, link_model)
            info = {**info, "method_connected": own, "fallback": self.fallback, "fallback_used": False}
            if not own and self.fallback == "shrink":
                targets = shrink_to_connect(remaining, link_model)
                info["fallback_used"] = True
        return checked_plan(remaining, targets, method=self.name, link_model=link_model,
                            wall_time_s=time.perf_counter() - start, info=info)

    def velocities(self, observation: Observation) -> np.ndarray:
        positions = observation.positions
        velocity = np.zeros_like(positions)
        if observation.connected:
            return velocity
        alive = np.flatnonzero(observation.alive)
        if getattr(self, "_targets", None) is None or observation.destroyed_now.size:
            if not hasattr(self, "_plans"):
                self.reset(positions, link_model=observation.link_model, seed=0)
            plan = self.plan_after(positions[alive], positions[~observation.alive], link_model=observation.link_model,
                                   seed=self._seed)
            self._plans.append(plan)
            self._targets = positions.copy()
            self._targets[alive] = plan.targets
        offset = self._targets[alive] - positions[alive]
        distance = np.linalg.norm(offset, axis=1, keepdims=True)
        # A UAV within one step lands on its target exactly (the published flight moves by the
        # residual once closer than 1 m).
        step = np.where(distance > observation.speed, unit_directions(offset) * observation.speed, offset)
        velocity[alive] = step
        return velocity

    def run_info(self) -> dict[str, Any]:
        """The plans made during the run (``Plan.to_dict``), as a planner's run records them."""
        return {"plans": [plan.to_dict() for plan in getattr(self, "_plans", [])]}


def build_deep_gcn(in_features: int, width: int, out_features: int, *, layers: int, dropout: float):
    """The published 8-layer GCN stack as a torch module (imported lazily: torch is heavy).

    Layer q computes ``P (H W_q) + b_q`` with weights and biases uniform in +-1/sqrt(fan_out)
    (the code's ``reset_parameters``), ReLU between layers and dropout after the 1st, 3rd and
    5th layer. ``forward(x, propagate, first=None)`` takes x (..., N, F) and the propagation P
    as a tensor (multiplied with ``@``) or as a callable Y -> P Y; ``first`` is the first layer's
    own P the same way, or ``"done"`` when x already is P X: the input is the same at every
    training step, so its product is computed once per plan and the first layer is x W_1 + b_1
    (P (X W_1) = (P X) W_1).
    """
    import math

    import torch
    from torch import nn

    def apply(propagation, y):
        return propagation(y) if callable(propagation) else propagation @ y

    class _Layer(nn.Module):
        def __init__(self, fan_in: int, fan_out: int) -> None:
            super().__init__()
            self.weight = nn.Parameter(torch.empty(fan_in, fan_out))
            self.bias = nn.Parameter(torch.empty(fan_out))
            self.reset_parameters()

        def reset_parameters(self) -> None:
            bound = 1.0 / math.sqrt(self.weight.shape[1])
            nn.init.uniform_(self.weight, -bound, bound)
            nn.init.uniform_(self.bias, -bound, bound)

        def forward(self, x, propagation):
            if isinstance(propagation, str):
                return x @ self.weight + self.bias
            return apply(propagation, x @ self.weight) + self.bias

    class DeepGCN(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            sizes = [in_features] + [width] * (layers - 1) + [out_features]
            self.layers = nn.ModuleList(_Layer(a, b) for a, b in zip(sizes[:-1], sizes[1:]))
            self.dropout = dropout

        def forward(self, x, propagation, *, first=None):
            if isinstance(first, str) and first != "done":
                raise InvalidParameterError(parameter_message("first", "DeepGCN.forward", "a propagation or 'done'", first))
            for index, layer in enumerate(self.layers):
                x = layer(x, first if (index == 0 and first is not None) else propagation)
                if index < len(self.layers) - 1:
                    x = torch.relu(x)
                    if index in (0, 2, 4) and self.dropout > 0:
                        # The code builds its network with training=True: dropout stays on while
                        # the best iterate is chosen, so it is applied at every forward pass.
                        x = nn.functional.dropout(x, self.dropout, training=True)
            return x

    return DeepGCN()
