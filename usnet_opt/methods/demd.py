"""DEMD: a diffusion GCN over a k-hop adjacency (the ``demd`` method).

Source: the MDSG repository's re-implementation (lytxzt/Multi-hop-Differential-Topology-based-
Algorithms-for-Resilient-Network-of-UAV-Swarm, commit 4e66ff9, ``Previous_Algorithm/DEMD.py``),
the comparison method of arXiv 2411.11342.

Two graphs. (1) The k-hop adjacency A_k of the remaining UAVs: i and j are linked when j is
within k hops of i on the link graph of *all* UAVs at their positions at the destruction (the
destroyed UAVs relay hops, as the code computes them); its propagation is
P = I - (0.99 / ||A_k||_inf) L_k. (2) The plain link adjacency A_f of all UAVs (remaining first,
then destroyed), without self-loops or normalisation, used by the first layer only: the first
layer diffuses the positions of every UAV, destroyed ones included, into the remaining UAVs'
rows, and the seven further layers propagate with P over the remaining UAVs. The 8-layer GCN
(width 512, ReLU, dropout 0.1 after layers 1, 3 and 5, on in every pass) outputs the targets in
metres directly (no tanh). Training minimises

    1000 (C - 1) + max_i ||t_i - p_i|| + ||sum_i w_i t_i - b||

(w_i the k-hop degree of i over the total, b the centre of the remaining UAVs' bounding box; C
carries no gradient) with Adam at 1e-4; after step 50 it stops once the best loss is below 600
and the current output has stayed disconnected for 5 steps. The targets are the best iterate.
The logged runs (``demd_adaptive``) train once per k = 4..8 and fly the k with the smallest
largest displacement, connected or not.

Settings (constructor options)
------------------------------
=====================  ===================  =====================================================
setting                default here         published
=====================  ===================  =====================================================
``hops``               (4,)                 4 (``demd``); 4..8 (``demd_adaptive``, the logs)
``width``, ``layers``  512, 8               512, 8
``dropout``            0.1                  0.1
``learning_rate``      1e-4                 1e-4
``episodes``           300                  up to 1000 (with the early stop above)
``area``               None: from the swarm 1000 x 1000 x 100 m (only its unused direction term)
``fallback``           ``"shrink"``         none
=====================  ===================  =====================================================

Why fewer episodes and one k by default: at 200 UAVs a step takes 0.01-0.02 s on one core, so
the code's budget (up to 1000 steps for each of five k) is minutes per plan; one k and at most
300 steps keep a plan to 4-6 s (median CPU time of 20 seeded 200-UAV cases on a busy machine).
The code's width 512 is kept: at width 256 and learning rate 1e-3 a plan takes about a fourth
of the time, but its mean J_s was 457.5 and 468.3 m against 456.7 and 457.9 m on two sets of
20 seeded one-off UEDs (``benchmarks/bench_learned_scale.py --section quality``, trial seeds
0-3 and 4-7), and 468.6 m against 456.7 m at width 128 and 1e-3. The hop counts, the first
layer's diffusion A_f X and the propagation are computed once per plan, and beyond
:data:`usnet_opt.gcn.layers.SPARSE_PROPAGATION_MIN_N` remaining UAVs the k-hop propagation is a
CSR product (:func:`khop_propagation`): a plan of 20 steps at 2,000 UAVs (1,000 destroyed) took
3.2 s of CPU time against 6.7 s before. ``DEMD(hops=range(4, 9), episodes=1000)`` is the logged
budget. With several k, the k chosen is the one with the smallest largest displacement among
the connected iterates (the code takes the smallest displacement even when disconnected, which
can fly a plan that never connects).

The area (:mod:`usnet_opt.area`, option ``area``): the network reads the positions mapped from the
swarm's area onto the paper's, and its metre outputs are mapped back, so that at any size it
works on inputs of the magnitude it has at the paper's sizes. ``area=None`` derives the area from
the remaining and destroyed UAVs (the paper's area, and no map at all, for a swarm inside it).

Where the published code differs from its paper: the code is the MDSG authors'
re-implementation of DEMD; it also computes a direction term (towards (500, 500)) that it
leaves out of the loss, and its GradNorm re-weighting of the two terms is replaced here by their
plain sum. ``fallback="shrink"`` (the toolkit's, not the code's): a plan whose targets are not
connected is replaced by shrinking the remaining UAVs towards their centroid just enough to
connect; ``fallback=None`` flies the network's output as the code does.

Information used: global positions of the remaining UAVs and last positions of the destroyed
ones (none when ``usnet-opt plan`` is handed the remaining UAVs only: hops are then counted on
the remaining UAVs' own graph).
"""

from __future__ import annotations

from typing import Any, ClassVar, Sequence

import numpy as np

from usnet_opt.area import Area, check_area, swarm_area
from usnet_opt.graph import adjacency, number_of_clusters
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
from usnet_opt.methods.mdsg_gc import gco_propagation

__all__ = ["DEMD", "khop_adjacency", "khop_propagation"]


def khop_adjacency(remaining: np.ndarray, destroyed: np.ndarray, *, hops: int, link_model: LinkModel,
                   reach: np.ndarray | None = None) -> np.ndarray:
    """A_k (n, n): remaining UAVs within ``hops`` hops on the link graph of all UAVs.

    ``reach``: the hop counts (n, n) between the remaining UAVs on that graph, when several k share
    them (:func:`~usnet_opt.methods._mdsg_common.hop_counts` of all UAVs, remaining first).

    Examples
    --------
    >>> import numpy as np
    >>> from usnet_opt.links import DEFAULT_LINK_MODEL
    >>> khop_adjacency(np.array([[0, 0, 0], [200, 0, 0.0]]), np.array([[100, 0, 0.0]]), hops=2,
    ...                link_model=DEFAULT_LINK_MODEL).astype(int).tolist()
    [[0, 1], [1, 0]]
    """
    n = len(remaining)
    if reach is None:
        everything = np.vstack([remaining, destroyed]) if len(destroyed) else remaining
        reach = hop_counts(everything, link_model)[:n, :n]
    a = ((reach >= 1) & (reach <= hops)).astype(float)
    np.fill_diagonal(a, 0.0)
    return a


def khop_propagation(a: np.ndarray, factor: float, *, representation: str = "auto"):
    """I - (factor / ||A||_inf) L of a k-hop adjacency as a torch matrix: dense up to
    :data:`usnet_opt.gcn.layers.SPARSE_PROPAGATION_MIN_N` UAVs (the paper's sizes, as
    :func:`~usnet_opt.methods.mdsg_gc.gco_propagation` builds it), a CSR tensor beyond, where a
    k-hop graph of a large swarm links a few percent of the pairs (3% at k = 4 and 1,000 remaining
    UAVs of a 2,000-UAV swarm).

    Examples
    --------
    >>> import numpy as np
    >>> a = np.array([[0, 1.0], [1.0, 0]])
    >>> khop_propagation(a, 0.5, representation="sparse").to_dense().tolist()
    [[0.5, 0.5], [0.5, 0.5]]
    """
    import torch
    from scipy import sparse

    from usnet_opt.gcn.layers import to_torch_matrix, use_sparse_propagation

    if not use_sparse_propagation(len(a), representation, owner="khop_propagation"):
        return torch.as_tensor(gco_propagation(a, factor), dtype=torch.float32)
    csr = sparse.csr_matrix(a)
    degree = np.asarray(csr.sum(axis=1)).ravel()
    norm = float(degree.max()) if len(degree) else 0.0
    step = factor / norm if norm > 0 else 0.0
    matrix = sparse.identity(len(a), format="csr") - step * (sparse.diags(degree) - csr)
    return to_torch_matrix(matrix.tocsr(), dtype=torch.float32)


class DEMD(TargetController):
    """DEMD: train a diffusion GCN on the k-hop adjacency, fly its best output.

    Parameters
    ----------
    hops : sequence of int
        The k tried (one training each).
    width, layers : int
    dropout : float
    learning_rate : float
    episodes : int
        The most Adam steps per k.
    penalty : float
        Weight of (C - 1) in the loss.
    fallback : {"shrink", None}
    seed : int, optional
        Fixes the initialisation and dropout; otherwise the run's seed is used.
    threads : int, "auto" or None
        torch intra-op threads while training (restored after). ``"auto"`` (the default) is
        CR-MGC's measured policy (:func:`usnet_opt.methods.crmgc.online_threads`) for n rows at
        ``width``; None leaves torch's setting; an int forces it.
    area : None, 3 side lengths or 2 corners
        The swarm's area (:mod:`usnet_opt.area`): the network reads the positions mapped from it
        onto the paper's area and its outputs are mapped back. None: derived from the remaining
        and destroyed UAVs' positions (the paper's area, and no map, for a swarm inside it).
    """

    name: ClassVar[str] = "demd"
    label = "DEMD"
    colour = "#393b79"
    display_order = 72
    information_used: ClassVar[str] = "global positions of the remaining UAVs and last positions of the destroyed UAVs"

    def __init__(self, *, hops: Sequence[int] = (4,), width: int = 512, layers: int = 8, dropout: float = 0.1,
                 learning_rate: float = 1e-4, episodes: int = 300, penalty: float = 1000.0,
                 fallback: str | None = "shrink", seed: int | None = None, threads: int | str | None = "auto",
                 area: Any = None) -> None:
        owner = "DEMD"
        self.area = check_area(area, owner)
        self.hops = check_hops(hops, owner)
        self.width = check_int(width, "width", owner, minimum=1)
        self.layers = check_int(layers, "layers", owner, minimum=2)
        self.dropout = check_in_range(dropout, "dropout", owner, 0.0, 1.0, high_open=True)
        self.learning_rate = check_positive(learning_rate, "learning_rate", owner)
        self.episodes = check_int(episodes, "episodes", owner, minimum=1)
        self.penalty = check_positive(penalty, "penalty", owner, allow_zero=True)
        self.fallback = check_fallback(fallback, owner)
        self.seed = None if seed is None else check_int(seed, "seed", owner, minimum=0)
        self.threads = check_threads(threads, owner)
        prepare_torch()

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "kind": self.kind, "hops": list(self.hops), "width": self.width,
                "layers": self.layers, "dropout": self.dropout, "learning_rate": self.learning_rate,
                "episodes": self.episodes, "penalty": self.penalty, "fallback": self.fallback, "seed": self.seed,
                "area": None if self.area is None else [list(corner) for corner in self.area]}

    def _train(self, remaining: np.ndarray, reach: np.ndarray, first_input: np.ndarray, hops: int, axes: int,
               link_model: LinkModel, seed: int, area: Area):
        import torch

        from usnet_opt.gcn.layers import propagate

        n = len(remaining)
        a = khop_adjacency(remaining, np.empty((0, 3)), hops=hops, link_model=link_model, reach=reach)
        degree = a.sum(axis=0)
        weights = degree / degree.sum() if degree.sum() > 0 else np.full(n, 1.0 / n)
        box_centre = 0.5 * (remaining[:, :axes].max(axis=0) + remaining[:, :axes].min(axis=0))
        lower = np.asarray(area.lower)[:axes]
        scale = np.asarray(area.frame_scale())[:axes]
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            network = build_deep_gcn(axes, self.width, axes, layers=self.layers, dropout=self.dropout)
            optimiser = torch.optim.Adam(network.parameters(), lr=self.learning_rate)
            matrix = khop_propagation(a, 0.99)
            p = matrix if matrix.layout == torch.strided else (lambda y: propagate(matrix, y))
            x = torch.as_tensor(first_input, dtype=torch.float32)
            area_lower = torch.as_tensor(lower, dtype=torch.float32)
            metres_per_unit = torch.as_tensor(1.0 / scale, dtype=torch.float32)
            start = torch.as_tensor(remaining[:, :axes], dtype=torch.float32)
            w = torch.as_tensor(weights[:, None], dtype=torch.float32)
            b = torch.as_tensor(box_centre, dtype=torch.float32)
            best = (np.inf, remaining[:, :axes].copy(), -1, False)
            stalled = 0
            for step in range(self.episodes):
                out = area_lower + network(x, p, first="done") * metres_per_unit
                loss = (out - start).norm(dim=1).max() + ((out * w).sum(dim=0) - b).norm()
                positions = remaining.copy()
                positions[:, :axes] = out.detach().numpy()
                clusters = number_of_clusters(positions, link_model)
                value = self.penalty * (clusters - 1) + float(loss.detach())
                if value < best[0]:
                    best = (value, positions[:, :axes].copy(), step, clusters == 1)
                # The code's early stop: past step 50, five steps in a row with a good best loss
                # but a disconnected current output end the training.
                stalled = stalled + 1 if (best[0] < 600 and clusters > 1 and step > 50) else 0
                if stalled > 4:
                    break
                optimiser.zero_grad()
                loss.backward()
                optimiser.step()
        return best, step + 1

    def plan_targets(self, remaining: np.ndarray, destroyed: np.ndarray, *, link_model: LinkModel,
                     seed: int | None) -> tuple[np.ndarray, dict[str, Any]]:
        seed = self.seed if self.seed is not None else (0 if seed is None else int(seed))
        everything = np.vstack([remaining, destroyed]) if len(destroyed) else remaining
        axes = active_axes(everything)
        area = swarm_area(everything, self.area, owner="DEMD")
        n = len(remaining)
        # What every k and every training step share, computed once: the hop counts, and the first
        # layer's diffusion of every UAV's position (the network reads and writes metres of the
        # paper's area: the identity inside it) into the remaining UAVs' rows, A_f X, whose
        # product with the first weights is the code's A_f (X W_1).
        reach = hop_counts(everything, link_model)[:n, :n]
        framed = (everything[:, :axes] - np.asarray(area.lower)[:axes]) * np.asarray(area.frame_scale())[:axes]
        links = adjacency(everything, link_model, representation="sparse")
        first_input = np.asarray(links[:n] @ framed)
        chosen = None
        with torch_threads(self.threads, rows=n, width=self.width):
            for k in self.hops:
                (value, targets, step, connected), ran = self._train(remaining, reach, first_input, k, axes,
                                                                     link_model, seed, area)
                displacement = float(np.linalg.norm(targets - remaining[:, :axes], axis=1).max())
                key = (not connected, displacement)
                if chosen is None or key < chosen[0]:
                    chosen = (key, k, targets, step, ran, value)
        assert chosen is not None
        _, k, best, step, ran, value = chosen
        targets = remaining.copy()
        targets[:, :axes] = best
        return targets, {"hops": k, "best_episode": step, "episodes_run": ran, "best_loss": float(value),
                         "dimension": axes, "area": area.to_dict()}
