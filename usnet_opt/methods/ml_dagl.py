"""ML-DAGL: a bipartite GCN over dilated damage-attention graphs (the ``ml-dagl`` method).

Sources: lytxzt/Damage-Attentive-Graph-Learning at commit e11a3e1 (arXiv 2506.09703):
``DAGL_Algorithm/DAGL_Framework.py``, ``Bipartite_GCN.py``, ``Damage_Attention.py``, called once
per destruction from ``Swarm.py`` (``algorithm_mode == 8``) with the settings of
``Configurations.py``; and the copy in MORPHICA's benchmark (lytxzt/morphica-swarm-repair at
commit b151586, ``DAGL_Algorithm/`` and, at b688238, ``baselines/dagl/``), which produced the
published N = 1,000 table (:func:`usnet_opt.sim.morphica_instances.morphica_published_table`).
Of MORPHICA's copy only ``DAGL_Framework.py`` and ``Damage_Attention.py`` could be read; its
``Bipartite_GCN.py`` could not, so the network follows ML-DAGL's (at 0aa6369). How close the
toolkit comes to the published table is measured in ``benchmarks/RESULTS.md`` ("ML-DAGL
fidelity").

The method (one plan per destruction, then straight flight)
-----------------------------------------------------------
Nodes: the n remaining UAVs, the m destroyed UAVs at their last positions and one virtual node
at the centre of the area, M = n + m + 1. For each k of a batch (k = 1..10, the "dilation"),
the damage-attention adjacency A_k links remaining UAV i and destroyed UAV j when j is within k
hops of i on the link graph of all M positions, and links every node to the centre; nothing
else (the graph is bipartite but for the centre). It is MDSG-GC's damage-differential graph
(:func:`usnet_opt.methods.mdsg_gc.damage_differential_adjacency`, reused here). Each k gets the
propagation P_k = I - (0.5 / ||A_k||_inf) L_k, applied without forming it
(:class:`DamageAttentivePropagation`: the bipartite block and the centre, so no M x M matrix).

The network (``Bipartite_GCN.py``): eight graph-convolution layers ``P (H W) + b`` of width 512
with ReLU and residual links from the first layer's output::

    h1 = relu(g1(x));  h = dropout(h1)
    h = relu(g3(relu(g2(h))));  h = dropout(h + h1)
    h = relu(g5(relu(g4(h))));  h = dropout(h + h1)
    h = relu(g7(relu(g6(h))));  out = g8(h + h1)

dropout 0.1, on in every forward pass (the code builds the network with ``training=True`` and
also picks its best iterate with dropout on). The inputs are the node positions normalised to
the area; the rows of the remaining UAVs map to targets ``lo + (hi - lo) (tanh(out) + 1) / 2``
inside the area [lo, hi]. One network serves the whole batch (the ten graphs are one
block-diagonal graph in the code, a batch here). Training: Adam at 1e-4 on

    loss = sum_k [ 5000 (C_k - 1) + max_i ||t_i^k - p_i|| ]

where C_k, the clusters of the k-th output, carries no gradient. At every step the k with the
smallest loss_k is a candidate, and the targets are the best candidate over all steps; the UAVs
fly straight there at v_0 (the code moves one unit step, and the residual once closer than 1 m)
and stop once connected.

Settings (constructor options) and where they come from
-------------------------------------------------------
===================  ==========================  =================================================
setting              ``preset="benchmark"``      published
                     (default) / ``"dagl"``
===================  ==========================  =================================================
``hops``             1..10 / 1..10               ``khop=1, batch_size=10`` (both copies)
``width``            512                         512 (both)
``dropout``          0.1                         0.1 (both)
``learning_rate``    1e-4                        1e-4 (both)
``episodes``         200 / 50                    MORPHICA's copy: up to 200; ML-DAGL: 50
``early_stop``       True / False                MORPHICA's copy: from step 51 on, stop when the
                                                 previous step's best loss exceeds 10,000 (two
                                                 times the penalty: at least three clusters);
                                                 ML-DAGL: none (commented out)
``input_scale``      ``"half-area"`` / 500 m     inputs (p - c) / c (MORPHICA's copy, c the
                                                 area's centre) and (p - c) / 500 (ML-DAGL)
``penalty``          5000                        5000 (both)
``area``             the swarm's bounding box    ``config_range_list`` by N: 20: 320 m, 50: 500,
                                                 100: 750, 200: 1000, 500: 1600, 1000: 2250,
                                                 2000: 3200 (square, height 100 m, from 0)
``fallback``         ``"shrink"``                none (the best iterate flies, connected or not)
``seed``             the run's seed              ``torch.manual_seed(3407)`` once at import
===================  ==========================  =================================================

The area. The code places its outputs in [0, W] x [0, W] x [0, 100] with W from N, which is the
area of the benchmark's swarms. Here ``area=None`` (the default) takes the bounding box of all
positions the method knows at the destruction (remaining and destroyed UAVs), which scales with
any swarm: at the benchmark's N = 1,000 it is [3, 2248] x [3, 2236] x [1, 100] m against the
code's [0, 2250]^2 x [0, 100]. ``area=(W, L, H)`` gives the code's box [0, W] x [0, L] x [0, H];
``usnet_opt.sim.instance_sets.instance_set("morphica-n1000").area_m`` is (2250, 2250, 100).

Which initialisation, and why. ``Swarm.py`` can load ``Pretrained_model/model_N{N}.pt`` (a pickled
torch state dict; that repository has no licence file, and the toolkit loads no pickle), but
both experiment scripts that produced published statistics run with ``use_pretrained = False``
(``Experiment_Statistic.py`` of ML-DAGL and of MORPHICA), so the published N = 1,000 figures
come from a random initialisation trained on-line for up to 200 steps. This module does the
same from a seeded random initialisation (the code's layer initialisation, uniform in
+-1/sqrt(fan_out)); :meth:`MLDAGL.online_training` also takes a start (``initial_state``).

Where the published code differs from its paper, and which behaviour is followed
---------------------------------------------------------------------------------
The paper describes a pre-trained network refined on-line; the published statistics use a
random start (above), which is followed. Between the two copies of the code:

* input normalisation (p - c) / c in MORPHICA's copy (x, y divided by W / 2 and z by 50 m)
  against (p - c) / 500 in ML-DAGL's (at N = 1,000 the latter gives x, y in about [-2.25, 2.25]
  and z in [-0.1, 0.1]); the default follows MORPHICA's copy (``input_scale="half-area"``);
* 200 steps with the early stop above (MORPHICA) against 50 steps (ML-DAGL); default MORPHICA's;
* a destroyed UAV that no remaining UAV reaches: MORPHICA's copy leaves it unlinked, ML-DAGL's
  hop loop never ends there (``while j not in all_neighbor[i][hop - 1]`` runs off the list);
  followed: unlinked;
* one pre-trained file ``model.pt`` (MORPHICA) against one per N (ML-DAGL), unused by both.

Differences of this implementation, and why:

* C_k is the exact number of connected components of the k-th output
  (:func:`usnet_opt.graph.number_of_clusters`); the code counts the Laplacian's eigenvalues
  below 1e-4 in float32, which over-counts a connected output whose algebraic connectivity is
  below 1e-4 (a thin chain of some 300 UAVs or more) and costs an n x n eigendecomposition;
* the batch of ten graphs is a (10, M, .) batch with the propagation applied blockwise instead
  of one block-diagonal (10 M x 10 M) dense matrix (the same result, no 10 M x 10 M array);
* the code's loss weights ``torch.nn.Parameter(torch.ones_like(loss))`` are created afresh each
  step and never optimised: a plain sum;
* the area is the swarm's bounding box by default (above); the code's is by N;
* ``fallback="shrink"``: when no iterate is connected, the targets shrink the remaining UAVs
  towards their centroid just enough to connect (connected by construction, as for MDSG-GC and
  DEMD) and the plan says ``fallback_used``; ``fallback=None`` flies the network's best
  iterate as the code does (a run that then never reconnects is censored by the horizon);
* seeded per plan (``seed``, else the run's seed), not once per process.

Information used: global positions of the remaining UAVs and last positions of the destroyed
ones. When none is known (``usnet-opt plan`` is handed the remaining UAVs only) the graph has
the remaining UAVs and the centre node only.

Examples
--------
>>> import numpy as np
>>> from usnet_opt.links import DEFAULT_LINK_MODEL
>>> remaining = np.array([[0.0, 0, 50], [100, 0, 50], [300, 0, 50], [400, 0, 50]])
>>> plan = MLDAGL(width=16, episodes=5, seed=0).plan_after(remaining, np.array([[200.0, 0, 50]]),
...                                                        link_model=DEFAULT_LINK_MODEL)
>>> plan.connected, plan.targets.shape
(True, (4, 3))
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping, Sequence

import numpy as np

from usnet_opt._validation import as_positions, check_in_range, check_int, check_positive
from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.graph import number_of_clusters
from usnet_opt.links import LinkModel
from usnet_opt.methods._mdsg_common import (
    TargetController,
    active_axes,
    check_fallback,
    check_hops,
    hop_counts,
    torch_threads,
)
from usnet_opt.methods.crmgc import online_threads
from usnet_opt.methods.mdsg_gc import damage_differential_adjacency

__all__ = [
    "MLDAGL",
    "OnlineTraining",
    "PRESETS",
    "DamageAttentivePropagation",
    "damage_attention_blocks",
    "derived_box",
    "build_bipartite_gcn",
]

#: The two copies of the published code (see the module docstring): episodes, early stop, input scale.
PRESETS: dict[str, dict[str, Any]] = {
    "benchmark": {"episodes": 200, "early_stop": True, "input_scale": "half-area"},
    "dagl": {"episodes": 50, "early_stop": False, "input_scale": 500.0},
}

#: MORPHICA's copy stops from this step on (``train_step > 50``) ...
EARLY_STOP_AFTER = 50
#: ... when the previous step's best loss exceeds this many times the penalty (10,000 = 2 x 5000).
EARLY_STOP_PENALTIES = 2.0


def damage_attention_blocks(remaining: np.ndarray, destroyed: np.ndarray, centre: np.ndarray, *,
                            hops: Sequence[int], link_model: LinkModel) -> np.ndarray:
    """The remaining-destroyed blocks (K, n, m) of the damage-attention adjacencies A_k, k in ``hops``.

    Block k holds 1 where destroyed UAV j is within k hops of remaining UAV i on the link graph
    of all the nodes (remaining, destroyed, centre); the rest of A_k is its transpose and the
    links of every node to the centre (:func:`usnet_opt.methods.mdsg_gc.damage_differential_adjacency`).

    Parameters
    ----------
    remaining, destroyed : array (n, 3), (m, 3)
        The remaining UAVs and the destroyed UAVs' last positions.
    centre : array (3,)
        The virtual centre node.
    hops : sequence of int
        The k of the batch.
    link_model : LinkModel
        Defines the hops (one hop: one link).

    Returns
    -------
    ndarray (K, n, m) of bool

    Examples
    --------
    >>> import numpy as np
    >>> from usnet_opt.links import DEFAULT_LINK_MODEL
    >>> damage_attention_blocks(np.array([[0.0, 0, 0], [330, 0, 0]]), np.array([[110.0, 0, 0], [220, 0, 0]]),
    ...                         np.array([900.0, 900, 0]), hops=(1, 2), link_model=DEFAULT_LINK_MODEL).astype(int).tolist()
    [[[1, 0], [0, 1]], [[1, 1], [1, 1]]]
    """
    n, m = len(remaining), len(destroyed)
    reach = hop_counts(np.vstack([remaining, destroyed, centre[None, :]]), link_model)
    return np.stack([
        damage_differential_adjacency(remaining, destroyed, centre, hops=k, link_model=link_model, reach=reach)[:n, n:n + m]
        for k in hops
    ]).astype(bool)


class DamageAttentivePropagation:
    """P_k X = X - (0.5 / ||A_k||_inf) (D_k X - A_k X) for a batch of damage-attention graphs.

    Node order in each graph: n remaining UAVs, m destroyed UAVs, the centre. A_k X is computed
    from the (n, m) block B_k and the centre's links, ``A_k X = [B_k X_d + x_c; B_k^T X_r + x_c;
    sum of the other rows]``, so no (M, M) matrix is formed.

    Parameters
    ----------
    blocks : ndarray (K, n, m) of bool
        :func:`damage_attention_blocks`.

    Notes
    -----
    Shapes: ``__call__`` takes X (K, M, F) and returns (K, M, F), M = n + m + 1, as float32
    tensors; :meth:`dense` gives the K matrices P_k (K, M, M) as a NumPy array, for checks.
    ||A_k||_inf is the centre's degree n + m whenever the centre is linked to every node, so
    each factor is 0.5 / (n + m).

    Examples
    --------
    >>> import numpy as np
    >>> import torch
    >>> propagate = DamageAttentivePropagation(np.array([[[True, False], [False, True]]]))
    >>> matrices = propagate.dense()
    >>> matrices.shape, bool(np.allclose(matrices.sum(axis=2), 1.0))  # P = I - f L: rows sum to 1
    ((1, 5, 5), True)
    >>> x = torch.arange(10.0).reshape(1, 5, 2)
    >>> bool(np.allclose(propagate(x).numpy(), matrices[0] @ x[0].numpy()))
    True
    """

    def __init__(self, blocks: np.ndarray) -> None:
        import torch

        blocks = np.asarray(blocks, dtype=bool)
        if blocks.ndim != 3:
            raise InvalidParameterError(parameter_message("blocks", "DamageAttentivePropagation", "an array (K, n, m)",
                                                          f"shape {blocks.shape}"))
        self.n, self.m = blocks.shape[1], blocks.shape[2]
        degree = np.concatenate([blocks.sum(axis=2) + 1, blocks.sum(axis=1) + 1,
                                 np.full((len(blocks), 1), self.n + self.m)], axis=1).astype(float)
        factor = 0.5 / np.maximum(degree.max(axis=1), 1.0)
        self._blocks_np = blocks
        self._block = torch.as_tensor(blocks, dtype=torch.float32)
        self._diagonal = torch.as_tensor(1.0 - factor[:, None] * degree, dtype=torch.float32)[..., None]
        self._factor = torch.as_tensor(factor, dtype=torch.float32)[:, None, None]

    def __call__(self, x):
        import torch

        n, m = self.n, self.m
        remaining, destroyed, centre = x[:, :n], x[:, n:n + m], x[:, n + m:]
        linked = torch.cat([
            torch.bmm(self._block, destroyed) + centre,
            torch.bmm(self._block.transpose(1, 2), remaining) + centre,
            x[:, :n + m].sum(dim=1, keepdim=True),
        ], dim=1)
        return self._diagonal * x + self._factor * linked

    def dense(self) -> np.ndarray:
        """The matrices P_k (K, M, M) (float64), equal to ``gco_propagation(A_k, 0.5)``."""
        k, n, m = self._blocks_np.shape
        size = n + m + 1
        a = np.zeros((k, size, size))
        a[:, :n, n:n + m] = self._blocks_np
        a[:, n:n + m, :n] = self._blocks_np.transpose(0, 2, 1)
        a[:, -1, :-1] = a[:, :-1, -1] = 1.0
        degree = a.sum(axis=2)
        factor = 0.5 / degree.max(axis=1)
        laplacian = degree[:, :, None] * np.eye(size)[None] - a
        return np.eye(size)[None] - factor[:, None, None] * laplacian


def derived_box(positions: np.ndarray, area: Sequence[float] | None) -> tuple[np.ndarray, np.ndarray]:
    """The output box (lo, hi) of ML-DAGL, each (3,) in metres.

    Parameters
    ----------
    positions : array (N, 3)
        Every UAV the method knows at the destruction (remaining and destroyed).
    area : sequence of 3 floats or None
        ``(W, L, H)``: the code's box [0, W] x [0, L] x [0, H]. None: the bounding box of
        ``positions``.

    Returns
    -------
    lo, hi : ndarray (3,)

    Examples
    --------
    >>> import numpy as np
    >>> lo, hi = derived_box(np.array([[3.0, 5, 1], [2248, 2236, 100]]), None)
    >>> lo.tolist(), hi.tolist()
    ([3.0, 5.0, 1.0], [2248.0, 2236.0, 100.0])
    >>> [b.tolist() for b in derived_box(np.zeros((1, 3)), (2250, 2250, 100))]
    [[0.0, 0.0, 0.0], [2250.0, 2250.0, 100.0]]
    """
    if area is None:
        return positions.min(axis=0).astype(float), positions.max(axis=0).astype(float)
    return np.zeros(3), np.asarray(area, dtype=float)


def _check_area(value: Any, owner: str) -> tuple[float, float, float] | None:
    if value is None:
        return None
    expected = "None or three finite numbers > 0 (width, length, height in metres)"
    try:
        numbers = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise InvalidParameterError(parameter_message("area", owner, expected, value)) from None
    if len(numbers) != 3 or not all(math.isfinite(v) and v > 0 for v in numbers):
        raise InvalidParameterError(parameter_message("area", owner, expected, value))
    return numbers  # type: ignore[return-value]


def _check_input_scale(value: Any, owner: str) -> str | float:
    if value == "half-area":
        return "half-area"
    if isinstance(value, str) or isinstance(value, bool):
        raise InvalidParameterError(parameter_message("input_scale", owner, "'half-area' or a finite number > 0 (metres)", value))
    return check_positive(value, "input_scale", owner)


def build_bipartite_gcn(in_features: int, width: int, out_features: int, *, dropout: float):
    """ML-DAGL's 8-layer residual GCN (``Bipartite_GCN.py``) as a torch module (torch is imported
    here, lazily, as for :func:`usnet_opt.methods._mdsg_common.build_deep_gcn`).

    Parameters
    ----------
    in_features, width, out_features : int
        Input columns (the active axes), hidden width, output columns.
    dropout : float
        Dropout probability after the first layer and on the two residual sums before layers 4
        and 6.

    Returns
    -------
    torch.nn.Module

    Notes
    -----
    Layers are :class:`usnet_opt.gcn.layers.GraphConvolution` (weights and biases uniform in
    +-1/sqrt(fan_out), the code's initialisation) applied with a propagation callable such as
    :class:`DamageAttentivePropagation`. ``forward(x, propagate)`` takes x (K, M, in_features)
    and returns (K, M, out_features); dropout is on in every pass (see the module docstring).
    """
    import torch
    from torch import nn

    from usnet_opt.gcn.layers import GraphConvolution

    class _Convolution(GraphConvolution):
        def forward(self, x, propagate):  # type: ignore[override]
            if self.in_channels < self.out_channels:
                out = propagate(x) @ self.weight
            else:
                out = propagate(x @ self.weight)
            return out + self.bias

    class BipartiteGCN(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            sizes = [in_features] + [width] * 7 + [out_features]
            self.layers = nn.ModuleList(_Convolution(a, b) for a, b in zip(sizes[:-1], sizes[1:]))
            self.dropout = dropout

        def _drop(self, x):
            return nn.functional.dropout(x, self.dropout, training=True) if self.dropout > 0 else x

        def forward(self, x, propagate):
            first = torch.relu(self.layers[0](x, propagate))
            h = self._drop(first)
            for index in (1, 3, 5):
                h = torch.relu(self.layers[index + 1](torch.relu(self.layers[index](h, propagate)), propagate))
                h = h + first if index == 5 else self._drop(h + first)
            return self.layers[7](h, propagate)

    return BipartiteGCN()


def _load_start(network, initial_state: Mapping[str, Any]) -> None:
    """Load ``initial_state`` into ``network``, or say which tensors do not fit."""
    expected = "a state dict of this network (OnlineTraining.best_state of the same width and dimension)"
    if not isinstance(initial_state, Mapping):
        raise InvalidParameterError(parameter_message("initial_state", "MLDAGL.online_training", expected,
                                                      type(initial_state).__name__))
    try:
        network.load_state_dict(dict(initial_state))
    except (RuntimeError, TypeError, KeyError) as error:
        raise InvalidParameterError(parameter_message("initial_state", "MLDAGL.online_training", expected,
                                                      "tensors that do not fit", because=str(error).splitlines()[0])) from None


@dataclass(frozen=True)
class OnlineTraining:
    """What one on-line training of ML-DAGL gives (:meth:`MLDAGL.online_training`).

    Attributes
    ----------
    targets : ndarray (n, 3)
        The best iterate's targets (the network's own, before any fallback).
    info : dict
        JSON-ready facts: ``best_loss``, ``hops`` (the k of the best iterate), ``best_episode``,
        ``best_clusters``, ``episodes_run``, ``dimension``, ``box_m``, ``preset``, ``initialisation``.
    best_state : dict of str to torch.Tensor or None
        The network's parameters that produced the best iterate (None when no step ran).
    """

    targets: np.ndarray
    info: dict[str, Any]
    best_state: dict[str, Any] | None


class MLDAGL(TargetController):
    """ML-DAGL: train the bipartite GCN on the dilated damage-attention graphs, fly its best output.

    Parameters
    ----------
    preset : {"benchmark", "dagl"}
        Defaults of ``episodes``, ``early_stop`` and ``input_scale``: MORPHICA's copy of the code,
        which produced the published N = 1,000 table, or ML-DAGL's own (module docstring).
    hops : sequence of int
        The batch of k (one graph each, one shared network).
    width : int
        Hidden width of the seven hidden layers.
    dropout : float
        In [0, 1).
    learning_rate : float
        Adam's step size.
    episodes : int, optional
        The most Adam steps (the preset's when None).
    early_stop : bool, optional
        MORPHICA's early stop (the preset's when None).
    input_scale : "half-area" or float, optional
        Inputs (p - c) / s with c the area's centre and s half the area per axis, or s this many
        metres (the preset's when None).
    penalty : float
        Weight of (C_k - 1) in the loss.
    area : sequence of 3 floats, optional
        Output box [0, W] x [0, L] x [0, H] in metres; None: the bounding box of the known
        positions (:func:`derived_box`).
    fallback : {"shrink", None}
    seed : int, optional
        Fixes the initialisation and dropout; otherwise the run's seed is used.
    threads : int, "auto" or None
        torch intra-op threads while training (restored after): ``"auto"`` is the project's
        policy (:func:`usnet_opt.methods.crmgc.online_threads` on the batch's K M nodes), None
        leaves torch's setting, an int forces it.

    Raises
    ------
    InvalidParameterError
        For an option out of range (named in the message).

    Examples
    --------
    >>> MLDAGL().episodes, MLDAGL().early_stop, MLDAGL(preset="dagl").episodes
    (200, True, 50)
    >>> MLDAGL(area=(2250, 2250, 100)).describe()["area"]
    [2250.0, 2250.0, 100.0]
    """

    name: ClassVar[str] = "ml-dagl"
    label = "ML-DAGL"
    colour = "#bcbd22"
    display_order = 73
    information_used: ClassVar[str] = "global positions of the remaining UAVs and last positions of the destroyed UAVs"

    def __init__(self, *, preset: str = "benchmark", hops: Sequence[int] = tuple(range(1, 11)), width: int = 512,
                 dropout: float = 0.1, learning_rate: float = 1e-4, episodes: int | None = None,
                 early_stop: bool | None = None, input_scale: str | float | None = None, penalty: float = 5000.0,
                 area: Sequence[float] | None = None, fallback: str | None = "shrink", seed: int | None = None,
                 threads: int | str | None = "auto") -> None:
        owner = "MLDAGL"
        if preset not in PRESETS:
            raise InvalidParameterError(parameter_message("preset", owner, f"one of {sorted(PRESETS)}", preset))
        defaults = PRESETS[preset]
        self.preset = preset
        self.hops = check_hops(hops, owner)
        self.width = check_int(width, "width", owner, minimum=1)
        self.dropout = check_in_range(dropout, "dropout", owner, 0.0, 1.0, high_open=True)
        self.learning_rate = check_positive(learning_rate, "learning_rate", owner)
        self.episodes = check_int(defaults["episodes"] if episodes is None else episodes, "episodes", owner, minimum=1)
        chosen_stop = defaults["early_stop"] if early_stop is None else early_stop
        if not isinstance(chosen_stop, (bool, np.bool_)):
            raise InvalidParameterError(parameter_message("early_stop", owner, "True, False or None", early_stop))
        self.early_stop = bool(chosen_stop)
        self.input_scale = _check_input_scale(defaults["input_scale"] if input_scale is None else input_scale, owner)
        self.penalty = check_positive(penalty, "penalty", owner, allow_zero=True)
        self.area = _check_area(area, owner)
        self.fallback = check_fallback(fallback, owner)
        self.seed = None if seed is None else check_int(seed, "seed", owner, minimum=0)
        if not (threads is None or threads == "auto" or (isinstance(threads, int) and not isinstance(threads, bool)
                                                         and threads >= 1)):
            raise InvalidParameterError(parameter_message("threads", owner, "'auto', None or an int >= 1", threads))
        self.threads = threads

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "kind": self.kind, "preset": self.preset, "hops": list(self.hops),
                "width": self.width, "dropout": self.dropout, "learning_rate": self.learning_rate,
                "episodes": self.episodes, "early_stop": self.early_stop, "input_scale": self.input_scale,
                "penalty": self.penalty, "area": None if self.area is None else list(self.area),
                "fallback": self.fallback, "seed": self.seed}

    def _thread_count(self, nodes: int) -> int | None:
        import torch

        if self.threads is None:
            return None
        if self.threads == "auto":
            return online_threads(nodes, self.width, available=torch.get_num_threads())
        return int(self.threads)

    def plan_targets(self, remaining: np.ndarray, destroyed: np.ndarray, *, link_model: LinkModel,
                     seed: int | None) -> tuple[np.ndarray, dict[str, Any]]:
        trained = self.online_training(remaining, destroyed, link_model=link_model, seed=seed)
        return trained.targets, trained.info

    def online_training(self, remaining: np.ndarray, destroyed: np.ndarray, *, link_model: LinkModel,
                        seed: int | None = 0, initial_state: Mapping[str, Any] | None = None) -> OnlineTraining:
        """The on-line training of one plan: the best iterate's targets (n, 3) and its facts.

        Parameters
        ----------
        remaining, destroyed : array (n, 3), (m, 3)
            The remaining UAVs and the destroyed UAVs' last positions (m may be 0).
        link_model : LinkModel
        seed : int, optional
            Used when the method has no ``seed`` of its own (None: 0).
        initial_state : mapping, optional
            A state dict of the network (``OnlineTraining.best_state`` of an earlier training)
            to start from instead of the seeded random initialisation.

        Returns
        -------
        OnlineTraining

        Raises
        ------
        InvalidPositionsError
            For positions that are not finite (n, 3) arrays.
        TooFewUAVsError
            For no remaining UAV.
        InvalidParameterError
            For an ``initial_state`` that is not a state dict of this network (other width, other
            dimension, missing or extra tensors).

        Examples
        --------
        >>> import numpy as np
        >>> from usnet_opt.links import DEFAULT_LINK_MODEL
        >>> remaining = np.array([[0.0, 0, 50], [100, 0, 50], [300, 0, 50], [400, 0, 50]])
        >>> method = MLDAGL(width=16, episodes=3, threads=1)
        >>> first = method.online_training(remaining, np.array([[200.0, 0, 50]]), link_model=DEFAULT_LINK_MODEL, seed=0)
        >>> first.info["episodes_run"], first.targets.shape, first.info["initialisation"]
        (3, (4, 3), 'random')
        >>> again = method.online_training(remaining, np.array([[200.0, 0, 50]]), link_model=DEFAULT_LINK_MODEL,
        ...                                seed=0, initial_state=first.best_state)
        >>> again.info["initialisation"]
        'given'
        """
        owner = "MLDAGL.online_training"
        remaining = as_positions(remaining, owner, name="remaining", min_count=1)
        destroyed = as_positions(np.empty((0, 3)) if destroyed is None or len(destroyed) == 0 else destroyed, owner,
                                 name="destroyed")
        seed = self.seed if self.seed is not None else (0 if seed is None else int(seed))
        known = np.vstack([remaining, destroyed]) if len(destroyed) else remaining
        axes = active_axes(known)
        lo, hi = derived_box(known, self.area)
        centre = 0.5 * (lo + hi)
        if axes == 2:
            centre[2] = remaining[0, 2]  # the plane's z: the centre node lies in the plane
        blocks = damage_attention_blocks(remaining, destroyed, centre, hops=self.hops, link_model=link_model)
        nodes = np.vstack([remaining, destroyed, centre[None, :]])[:, :axes]
        half = 0.5 * (hi - lo)[:axes]
        scale = np.where(half > 0, half, 1.0) if self.input_scale == "half-area" else np.full(axes, float(self.input_scale))
        features = (nodes - centre[:axes]) / scale
        with torch_threads(self._thread_count(len(self.hops) * len(nodes))):
            best = self._train(remaining, features, blocks, lo[:axes], hi[:axes], axes, link_model, seed, initial_state)
        targets = remaining.copy()
        targets[:, :axes] = best.pop("targets")
        state = best.pop("state")
        info = {**best, "dimension": axes, "box_m": [lo.tolist(), hi.tolist()], "preset": self.preset,
                "initialisation": "random" if initial_state is None else "given"}
        return OnlineTraining(targets=targets, info=info, best_state=state)

    def _train(self, remaining: np.ndarray, features: np.ndarray, blocks: np.ndarray, lo: np.ndarray, hi: np.ndarray,
               axes: int, link_model: LinkModel, seed: int, initial_state: Mapping[str, Any] | None) -> dict[str, Any]:
        import torch

        n = len(remaining)
        count = len(self.hops)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            network = build_bipartite_gcn(axes, self.width, axes, dropout=self.dropout)
            if initial_state is not None:
                _load_start(network, initial_state)
            optimiser = torch.optim.Adam(network.parameters(), lr=self.learning_rate)
            propagate = DamageAttentivePropagation(blocks)
            x = torch.as_tensor(np.broadcast_to(features, (count, *features.shape)).copy(), dtype=torch.float32)
            start = torch.as_tensor(remaining[:, :axes], dtype=torch.float32)
            low = torch.as_tensor(lo, dtype=torch.float32)
            half_range = torch.as_tensor(0.5 * (hi - lo), dtype=torch.float32)
            best: dict[str, Any] = {"targets": remaining[:, :axes].copy(), "best_loss": math.inf, "hops": self.hops[0],
                                    "best_episode": -1, "best_clusters": None, "state": None}
            step_loss = 0.0
            ran = 0
            for step in range(self.episodes):
                if self.early_stop and step > EARLY_STOP_AFTER and step_loss > EARLY_STOP_PENALTIES * self.penalty:
                    break
                out = low + half_range * (torch.tanh(network(x, propagate)[:, :n, :]) + 1.0)
                largest = (out - start).norm(dim=2).max(dim=1).values
                candidates = out.detach().numpy().astype(float)
                clusters = np.array([number_of_clusters(self._positions(remaining, candidate, axes), link_model)
                                     for candidate in candidates])
                losses = self.penalty * (clusters - 1) + largest.detach().numpy().astype(float)
                index = int(np.argmin(losses))
                step_loss = float(losses[index])
                if step_loss < best["best_loss"]:
                    state = {name: tensor.detach().clone() for name, tensor in network.state_dict().items()}
                    best = {"targets": candidates[index], "best_loss": step_loss, "hops": self.hops[index],
                            "best_episode": step, "best_clusters": int(clusters[index]), "state": state}
                optimiser.zero_grad()
                largest.sum().backward()
                optimiser.step()
                ran = step + 1
        return {**best, "episodes_run": ran}

    @staticmethod
    def _positions(remaining: np.ndarray, candidate: np.ndarray, axes: int) -> np.ndarray:
        positions = remaining.copy()
        positions[:, :axes] = candidate
        return positions
