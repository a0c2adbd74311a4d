"""MDSG-GC: a GCN over the k-hop damage-differential graph (the ``mdsg-gc`` method).

Source: the MDSG repository (lytxzt/Multi-hop-Differential-Topology-based-Algorithms-for-
Resilient-Network-of-UAV-Swarm, commit 4e66ff9, ``MDSG_Algorithm/MDSG_GC_batch.py`` (what
``Swarm.py`` runs for the logs), ``MDSG_GC.py``, ``Bipartite_GCN.py``, ``Utils.make_khop_A_matrix``;
arXiv 2411.11342).

The damage-differential graph has n + m + 1 nodes: the n remaining UAVs, the m destroyed UAVs at
their last positions and one centre node at the area's centre ((500, 500) in 2-D, (500, 500, 50)
in 3-D, in the paper's area; see ``area`` below). Remaining UAV i and destroyed UAV j are linked when j is within k hops of i on the link
graph of all n + m + 1 positions; every node is linked to the centre; remaining UAVs are not
linked to each other (hence the code's "bipartite" GCN). For each k of a batch (k = 1..10) the
propagation is P_k = I - (0.5 / ||A_k||_inf) L_k. An 8-layer GCN (width 512 in the code, 128 here,
see below; ReLU, dropout 0.1
after layers 1, 3 and 5, dropout on in every pass) maps the node positions to 0.5 area
(tanh(z) + 1) and the rows of the remaining UAVs are their targets. All k of the batch share the
network; training minimises, per k,

    loss_k = 5000 (C_k - 1) + max_i ||t_i - p_i|| + (1/n) sum_i ||t_i - p_i||_1

(C_k the clusters of the k-th output, which carries no gradient) over ``episodes`` Adam steps, and
the targets are the best loss_k over all k and steps. The UAVs then fly straight at v_0 and land
exactly (the code moves by the residual once closer than 1 m).

Settings (constructor options) and where they come from
-------------------------------------------------------
============================  =======================  ======================================
setting                       default here             published
============================  =======================  ======================================
``hops`` (batch of k)         1..10                    1..10 (``MDSG_GC_batch``); the paper and
                                                       ``MDSG_GC.py``: one k = 3 (k = 4..6 in
                                                       its adaptive variant)
``width``, ``layers``         128, 8                   512, 8
``dropout``                   0.1                      0.1
``learning_rate``             1e-3                     1e-4 (batch, from the pre-trained
                                                       network); 1e-3 (``MDSG_GC.py``, from
                                                       scratch)
``episodes``                  50                       50 (batch) from a pre-trained network
                                                       ``Pretrained_model/model.pt``; up to
                                                       1000 from scratch (``MDSG_GC.py``)
``penalty``                   5000                     5000 (batch); 50000 (``MDSG_GC.py``)
``normalise_inputs``          False                    False (raw metres)
``area``                      None: from the swarm     1000 x 1000 x 100 m, fixed
``fallback``                  ``"shrink"``             none
============================  =======================  ======================================

Where the published code differs from its paper. The paper describes one k-hop graph, k = 3,
1000 training steps at learning rate 1e-3 and a loss of the largest displacement plus a
degree-weighted centroid term; the logged runs use the batch version above (ten k at once,
50 steps at 1e-4 from a pre-trained network, the mean L1 displacement instead of the centroid
term; in ``MDSG_GC.py`` the centroid term is computed but commented out of the loss). The code's
normalised-Laplacian propagation I - D^-1/2 A D^-1/2 is in ``MDSG_GC.py`` only; the batch uses
the GCO-style I - (0.5/||A||_inf) L.

Differences of this implementation, and why:

* no pre-trained network: ``Pretrained_model/model.pt`` is a pickled torch model, which the
  toolkit does not load; training starts from the code's random initialisation (seeded);
* width 128 at learning rate 1e-3 (``MDSG_GC.py``'s rate for a network trained from scratch)
  instead of the batch's 512 at 1e-4, which was fine-tuning a pre-trained network. A step at
  width 512 costs about 25 GFLOP at 200 UAVs (the ten graphs' 2,010 rows times 512 x 512 weights,
  forward and backward), so a plan took 11.6 s (issue 30) to 14.4 s (median CPU time on a busy
  machine). On 20 seeded one-off UEDs of the one-off sweep's 200-UAV swarm
  (``benchmarks/bench_learned_scale.py --section quality``, trial seeds 0-3) the mean J_s was
  355.5 m at 512 and 1e-4, 459.6 m at 128 and 1e-4, 393.0 m at 256 and 1e-4, 376.2 m at 64 and
  1e-3 and 335.4 m at 128 and 1e-3 (331.1 m with this module's products; 330.1 m on 20 further
  cases, trial seeds 4-7), at about a seventh of the time, every plan connected.
  ``width=512, learning_rate=1e-4`` is the published batch;
* inputs are raw metres as in the code (``normalise_inputs=False``); dividing them by the area
  (True) was measured worse: on the MDSG swarm, first cases at 50 and 150 destroyed, J_s 573 and
  513 m normalised against 198 and 341 m raw, both connected after 50 steps;
* the code's GradNorm re-weighting of the ten loss_k is replaced by their plain sum (with one
  network shared by the batch, GradNorm only rescales the ten terms);
* the area (:mod:`usnet_opt.area`): the code fixes it at 1000 x 1000 x 100 m, so on a larger
  swarm every target lies in that box and the plan collapses (at N = 1,000 at the paper's density
  the targets' median pairwise distance was 64-66 m, the swarm's 1,150 m). Here the centre node
  lies at the centre of the swarm's area, the node positions are read mapped from it onto the
  paper's area and the outputs are 0.5 area (tanh(z) + 1) of the swarm's area. ``area=None``
  derives it from the remaining and destroyed UAVs (the smallest box holding them and the
  paper's area: the paper's area itself, and the code's plans, for a swarm inside it);
* a destroyed UAV unreachable from a remaining one is simply not linked (the code's hop loop
  would not terminate there);
* ``fallback="shrink"``: when no iterate is connected, the targets shrink the remaining UAVs
  towards their centroid just enough to connect (connected by construction) and the plan says
  ``fallback_used``; ``fallback=None`` flies the network's best iterate as the code does.

Cost. The ten graphs are one batch of every product. Each P_k is applied from its structure
(:class:`DamageDifferentialPropagation`: the remaining-destroyed block and the centre node,
half the dense product's work or less, as a sparse product for the graphs that link few pairs),
the first layer's P_k X is computed once per plan, and the hop counts once for the batch.
Measured times are in ``benchmarks/RESULTS.md`` (section ``bench_learned_scale``).

Information used: global positions of the remaining UAVs and last positions of the destroyed
ones. When none is known (``usnet-opt plan`` is handed the remaining UAVs only) the graph has
the remaining UAVs and the centre node only.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, ClassVar, Sequence

import numpy as np

from usnet_opt.area import PAPER_AREA_M, check_area, swarm_area
from usnet_opt.graph import number_of_clusters
from usnet_opt.links import LinkModel
from usnet_opt._validation import check_in_range, check_int, check_positive
from usnet_opt.methods._mdsg_common import (
    TargetController,
    active_axes,
    build_deep_gcn,
    check_fallback,
    check_hops,
    check_threads,
    hop_counts,
    prepare_torch,
    torch_threads,
)

__all__ = ["MDSGGC", "SPARSE_BLOCK_SHARE", "DamageDifferentialPropagation", "damage_differential_adjacency",
           "gco_propagation"]


def damage_differential_adjacency(remaining: np.ndarray, destroyed: np.ndarray, centre: np.ndarray, *,
                                  hops: int, link_model: LinkModel, reach: np.ndarray | None = None) -> np.ndarray:
    """The k-hop damage-differential adjacency (n + m + 1, n + m + 1) of MDSG-GC.

    Node order: the n remaining UAVs, the m destroyed UAVs, the centre node. Remaining i and
    destroyed j are linked when j is within ``hops`` hops of i on the link graph of all the
    nodes' positions; every node is linked to the centre; nothing else is linked. ``reach``: the
    hop counts of those nodes (:func:`~usnet_opt.methods._mdsg_common.hop_counts`), when a batch of
    k shares them.

    Examples
    --------
    >>> import numpy as np
    >>> from usnet_opt.links import DEFAULT_LINK_MODEL
    >>> a = damage_differential_adjacency(np.array([[0, 0, 0], [200, 0, 0.0]]), np.array([[100, 0, 0.0]]),
    ...                                   np.array([900, 900, 0.0]), hops=1, link_model=DEFAULT_LINK_MODEL)
    >>> a.astype(int).tolist()
    [[0, 0, 1, 1], [0, 0, 1, 1], [1, 1, 0, 1], [1, 1, 1, 0]]
    """
    n, m = len(remaining), len(destroyed)
    if reach is None:
        reach = hop_counts(np.vstack([remaining, destroyed, centre[None, :]]), link_model)
    a = np.zeros((n + m + 1, n + m + 1))
    block = reach[:n, n:n + m] <= hops
    a[:n, n:n + m] = block
    a[n:n + m, :n] = block.T
    a[-1, :-1] = a[:-1, -1] = 1.0
    return a


def gco_propagation(a: np.ndarray, factor: float) -> np.ndarray:
    """I - (factor / ||A||_inf) L with L = D - A (the code's ``A_hat``).

    Examples
    --------
    >>> gco_propagation(np.array([[0, 1.0], [1.0, 0]]), 0.5).tolist()
    [[0.5, 0.5], [0.5, 0.5]]
    """
    norm = float(np.abs(a).sum(axis=1).max()) if a.size else 0.0
    laplacian = np.diag(a.sum(axis=1)) - a
    return np.eye(len(a)) - (factor / norm if norm > 0 else 0.0) * laplacian


#: A k-hop graph whose remaining-to-destroyed block links at most this share of the pairs is
#: propagated with a sparse CSR product, a denser one with dense products of its two blocks.
#: Measured (``benchmarks/bench_learned_scale.py --section propagation``, forward and backward,
#: one thread): at 2,000 UAVs the CSR product took 1.8-8.8 ms against the blocks' 14-15 ms (the
#: dense matrix's 26 ms) at width 128 for shares of 0.4-15%; at 200 UAVs every form takes
#: 0.3-0.6 ms at width 128 and the CSR product falls behind beyond about 35% at width 512.
SPARSE_BLOCK_SHARE = 0.2


@lru_cache(maxsize=1)
def _constant_sparse_product():
    """An autograd function B Y for a constant sparse B with its transpose at hand: the gradient
    is B^T G (torch's own sparse backward also differentiates B, a constant here). Built once,
    on first use (torch is imported lazily)."""
    import torch

    class ConstantSparseProduct(torch.autograd.Function):
        @staticmethod
        def forward(ctx, matrix, transpose, value):  # type: ignore[override]
            ctx.transpose = transpose
            return torch.sparse.mm(matrix, value)

        @staticmethod
        def backward(ctx, grad):  # type: ignore[override]
            return None, None, torch.sparse.mm(ctx.transpose, grad.contiguous())

    return ConstantSparseProduct


class DamageDifferentialPropagation:
    """P_k Y for a batch of k-hop damage-differential graphs, without their (N', N') matrices.

    With the node order of :func:`damage_differential_adjacency` (n remaining, m destroyed, the
    centre), A_k has one n x m block B_k (remaining i, destroyed j within k hops) and the centre's
    row and column of ones, so with c_k = factor / ||A_k||_inf and the degrees d,

        (P_k Y)_r = (1 - c_k d_r) Y_r + c_k (B_k Y_d + y_c)
        (P_k Y)_d = (1 - c_k d_d) Y_d + c_k (B_k^T Y_r + y_c)
        (P_k Y)_c = (1 - c_k (n + m)) y_c + c_k (sum of every other row),

    the operator of :func:`gco_propagation` on the adjacency, at a fraction of the dense product's
    cost: a dense B_k is multiplied as two blocks (2 n m instead of (n + m + 1)^2 per column), a
    sparse one (at most :data:`SPARSE_BLOCK_SHARE` of its pairs linked, the small k of a large
    swarm) as CSR matrices. The batch is kept in the order :attr:`hops` (the dense graphs first).

    Parameters
    ----------
    reach : array (n, m)
        Hop counts from each remaining UAV to each destroyed one (``inf``: unreachable).
    hops : sequence of int
        The k of the batch.
    factor : float
        0.5 in the code (``K = 0.5 / ||A||_inf``).
    sparse_share : float
        :data:`SPARSE_BLOCK_SHARE` by default; 0 makes every graph dense, 1 every one sparse.

    Examples
    --------
    >>> import numpy as np, torch
    >>> reach = np.array([[1.0, 3.0], [2.0, np.inf]])
    >>> batch = DamageDifferentialPropagation(reach, (1, 2))
    >>> y = torch.randn(2, 5, 4, dtype=torch.float64)
    >>> dense = torch.as_tensor(batch.dense_matrices())
    >>> bool(torch.allclose(batch(y), dense @ y))
    True
    """

    def __init__(self, reach: np.ndarray, hops, *, factor: float = 0.5, sparse_share: float = SPARSE_BLOCK_SHARE,
                 dtype=None) -> None:
        import torch
        from scipy import sparse

        dtype = torch.float64 if dtype is None else dtype
        n, m = reach.shape
        blocks = {k: reach <= k for k in hops}
        share = {k: float(block.mean()) if block.size else 0.0 for k, block in blocks.items()}
        dense = [k for k in hops if share[k] > sparse_share or m == 0]
        sparse_ks = [k for k in hops if k not in dense]
        self.hops, self.n, self.m, self.dense_count = tuple(dense + sparse_ks), n, m, len(dense)
        self.factor = float(factor)
        ordered = np.stack([blocks[k] for k in self.hops]).astype(float)
        row_degree = ordered.sum(axis=2) + 1.0
        column_degree = ordered.sum(axis=1) + 1.0
        norms = np.maximum(float(n + m), np.maximum(row_degree.max(axis=1, initial=0.0),
                                                    column_degree.max(axis=1, initial=0.0)))
        c = factor / norms
        self.c = torch.as_tensor(c[:, None, None], dtype=dtype)
        self.diagonal = torch.as_tensor(np.concatenate(
            [1.0 - c[:, None] * row_degree, 1.0 - c[:, None] * column_degree, (1.0 - c * (n + m))[:, None]],
            axis=1)[:, :, None], dtype=dtype)
        self._blocks = ordered
        # c_k is folded into the blocks: one scaling less per product.
        scaled = ordered[:len(dense)] * c[:len(dense), None, None]
        self.dense_blocks = torch.as_tensor(scaled, dtype=dtype)
        self.dense_blocks_transposed = torch.as_tensor(np.ascontiguousarray(scaled.transpose(0, 2, 1)), dtype=dtype)
        self.sparse_blocks = None
        if sparse_ks:
            diagonal = sparse.block_diag([sparse.csr_matrix(blocks[k] * c[len(dense) + i])
                                          for i, k in enumerate(sparse_ks)], format="csr")
            self.sparse_blocks = (_csr_tensor(diagonal, dtype), _csr_tensor(diagonal.T.tocsr(), dtype))

    def dense_matrices(self) -> np.ndarray:
        """P_k (len(hops), N', N') as dense arrays, in batch order (for checks)."""
        out = []
        for block in self._blocks:
            a = np.zeros((self.n + self.m + 1,) * 2)
            a[:self.n, self.n:self.n + self.m] = block
            a[self.n:self.n + self.m, :self.n] = block.T
            a[-1, :-1] = a[:-1, -1] = 1.0
            out.append(gco_propagation(a, self.factor))
        return np.stack(out) if out else np.zeros((0, self.n + self.m + 1, self.n + self.m + 1))

    def __call__(self, y):
        import torch

        n, m, dense = self.n, self.m, self.dense_count
        remaining, destroyed = y[:, :n], y[:, n:n + m]
        to_remaining = [torch.bmm(self.dense_blocks, destroyed[:dense])] if dense else []
        to_destroyed = [torch.bmm(self.dense_blocks_transposed, remaining[:dense])] if dense else []
        if self.sparse_blocks is not None:
            block, transpose = self.sparse_blocks
            count, width = y.shape[0] - dense, y.shape[2]
            product = _constant_sparse_product().apply
            to_remaining.append(product(block, transpose, destroyed[dense:].reshape(count * m, width))
                                .reshape(count, n, width))
            to_destroyed.append(product(transpose, block, remaining[dense:].reshape(count * n, width))
                                .reshape(count, m, width))
        centre = self.c * y[:, n + m:]
        others = self.c * y[:, :n + m].sum(dim=1, keepdim=True)
        linked = torch.cat([torch.cat(to_remaining) + centre, torch.cat(to_destroyed) + centre, others], dim=1)
        return torch.addcmul(linked, self.diagonal, y)


def _csr_tensor(matrix, dtype):
    import warnings

    import torch

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Sparse CSR tensor support is in beta state")
        # int32 indices: torch's CPU kernel multiplies faster with them (usnet_opt.gcn.layers).
        return torch.sparse_csr_tensor(torch.from_numpy(matrix.indptr.astype(np.int32)),
                                       torch.from_numpy(matrix.indices.astype(np.int32)),
                                       torch.from_numpy(matrix.data).to(dtype), matrix.shape, check_invariants=True)


class MDSGGC(TargetController):
    """MDSG-GC: train a GCN on the k-hop damage-differential graphs, fly its best output.

    Parameters
    ----------
    hops : sequence of int
        The batch of k (one graph each, one shared network).
    width, layers : int
    dropout : float
    learning_rate : float
    episodes : int
        Adam steps.
    penalty : float
        Weight of (C - 1) in the loss.
    normalise_inputs : bool
        Divide the node positions by the area before the first layer.
    fallback : {"shrink", None}
    seed : int, optional
        Fixes the initialisation and dropout; otherwise the run's seed is used.
    threads : int, "auto" or None
        torch intra-op threads while training (restored after). ``"auto"`` (the default) is
        CR-MGC's measured policy (:func:`usnet_opt.methods.crmgc.online_threads`) for the batch's
        rows (every graph's nodes) at ``width``; None leaves torch's setting; an int forces it.
    area : None, 3 side lengths or 2 corners
        The swarm's area (:mod:`usnet_opt.area`): the centre node lies at its centre, the inputs
        are mapped from it onto the paper's area and the outputs back. None: derived from the
        remaining and destroyed UAVs' positions (the paper's area for a swarm inside it).
    """

    name: ClassVar[str] = "mdsg-gc"
    label = "MDSG-GC"
    colour = "#a6761d"
    display_order = 71
    information_used: ClassVar[str] = "global positions of the remaining UAVs and last positions of the destroyed UAVs"

    def __init__(self, *, hops: Sequence[int] = tuple(range(1, 11)), width: int = 128, layers: int = 8,
                 dropout: float = 0.1, learning_rate: float = 1e-3, episodes: int = 50, penalty: float = 5000.0,
                 normalise_inputs: bool = False, fallback: str | None = "shrink", seed: int | None = None,
                 threads: int | str | None = "auto", area: Any = None) -> None:
        owner = "MDSGGC"
        self.area = check_area(area, owner)
        self.hops = check_hops(hops, owner)
        self.width = check_int(width, "width", owner, minimum=1)
        self.layers = check_int(layers, "layers", owner, minimum=2)
        self.dropout = check_in_range(dropout, "dropout", owner, 0.0, 1.0, high_open=True)
        self.learning_rate = check_positive(learning_rate, "learning_rate", owner)
        self.episodes = check_int(episodes, "episodes", owner, minimum=1)
        self.penalty = check_positive(penalty, "penalty", owner, allow_zero=True)
        self.normalise_inputs = bool(normalise_inputs)
        self.fallback = check_fallback(fallback, owner)
        self.seed = None if seed is None else check_int(seed, "seed", owner, minimum=0)
        self.threads = check_threads(threads, owner)
        prepare_torch()

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "kind": self.kind, "hops": list(self.hops), "width": self.width,
                "layers": self.layers, "dropout": self.dropout, "learning_rate": self.learning_rate,
                "episodes": self.episodes, "penalty": self.penalty, "normalise_inputs": self.normalise_inputs,
                "fallback": self.fallback, "seed": self.seed,
                "area": None if self.area is None else [list(corner) for corner in self.area]}

    def plan_targets(self, remaining: np.ndarray, destroyed: np.ndarray, *, link_model: LinkModel,
                     seed: int | None) -> tuple[np.ndarray, dict[str, Any]]:
        import torch

        seed = self.seed if self.seed is not None else (0 if seed is None else int(seed))
        everything = np.vstack([remaining, destroyed]) if len(destroyed) else remaining
        axes = active_axes(everything)
        area = swarm_area(everything, self.area, owner="MDSGGC")
        centre = np.asarray(area.centre)
        if axes == 2:
            centre[2] = remaining[0, 2]  # the plane's z: the centre node lies in the plane
        lower, sides = np.asarray(area.lower)[:axes], np.asarray(area.sides)[:axes]
        frame = np.asarray(PAPER_AREA_M)[:axes]
        n = len(remaining)
        nodes = np.vstack([remaining, destroyed, centre[None, :]])
        # One hop-count matrix serves every k of the batch; the propagations are built from it once
        # and serve every layer of every training step.
        reach = hop_counts(nodes, link_model)[:n, n:n + len(destroyed)]
        propagate = DamageDifferentialPropagation(reach, self.hops, dtype=torch.float32)
        hops = propagate.hops
        # The network reads the nodes in the paper's area (the identity for a swarm inside it).
        framed = (nodes[:, :axes] - lower) * (frame / sides)
        features = framed / frame if self.normalise_inputs else framed
        with torch_threads(self.threads, rows=len(hops) * len(nodes), width=self.width):
            with torch.random.fork_rng(devices=[]):
                torch.manual_seed(seed)
                network = build_deep_gcn(axes, self.width, axes, layers=self.layers, dropout=self.dropout)
                optimiser = torch.optim.Adam(network.parameters(), lr=self.learning_rate)
                x = torch.as_tensor(np.broadcast_to(features, (len(hops), *features.shape)).copy(), dtype=torch.float32)
                # The input is the same at every step: its first propagation is done once.
                propagated = propagate(x)
                start = torch.as_tensor(remaining[:, :axes], dtype=torch.float32)
                area_lower = torch.as_tensor(lower, dtype=torch.float32)
                half_area = torch.as_tensor(0.5 * sides, dtype=torch.float32)
                best_loss, best_targets, best_k, best_step = np.inf, remaining[:, :axes].copy(), hops[0], -1
                for step in range(self.episodes):
                    out = area_lower + half_area * (torch.tanh(network(propagated, propagate, first="done")[:, :n, :]) + 1.0)
                    moved = out - start
                    losses = moved.norm(dim=2).max(dim=1).values + moved.abs().sum(dim=2).sum(dim=1) / n
                    candidates = out.detach().numpy().astype(float)
                    values = losses.detach().numpy()
                    for index, k in enumerate(hops):
                        positions = remaining.copy()
                        positions[:, :axes] = candidates[index]
                        value = self.penalty * (number_of_clusters(positions, link_model) - 1) + float(values[index])
                        if value < best_loss:
                            best_loss, best_targets, best_k, best_step = value, candidates[index], k, step
                    optimiser.zero_grad()
                    losses.sum().backward()
                    optimiser.step()
        targets = remaining.copy()
        targets[:, :axes] = best_targets
        return targets, {"hops": best_k, "best_episode": best_step, "best_loss": float(best_loss),
                         "episodes": self.episodes, "dimension": axes, "area": area.to_dict()}
