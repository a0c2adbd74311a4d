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
propagation is P_k = I - (0.5 / ||A_k||_inf) L_k. An 8-layer GCN (width 512, ReLU, dropout 0.1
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
``width``, ``layers``         512, 8                   512, 8
``dropout``                   0.1                      0.1
``learning_rate``             1e-4                     1e-4 (batch); 1e-3 (``MDSG_GC.py``)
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

Time: about 0.3 s per training step on one core at 200 UAVs (ten k of 201 nodes, width 512),
so a plan takes about 15-20 s at the defaults.

Information used: global positions of the remaining UAVs and last positions of the destroyed
ones. When none is known (``usnet-opt plan`` is handed the remaining UAVs only) the graph has
the remaining UAVs and the centre node only.
"""

from __future__ import annotations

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
    hop_counts,
    torch_threads,
)

__all__ = ["MDSGGC", "damage_differential_adjacency", "gco_propagation"]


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
    threads : int, optional
        torch intra-op threads while training (restored after); None leaves torch's setting.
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

    def __init__(self, *, hops: Sequence[int] = tuple(range(1, 11)), width: int = 512, layers: int = 8,
                 dropout: float = 0.1, learning_rate: float = 1e-4, episodes: int = 50, penalty: float = 5000.0,
                 normalise_inputs: bool = False, fallback: str | None = "shrink", seed: int | None = None,
                 threads: int | None = 1, area: Any = None) -> None:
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
        self.threads = None if threads is None else check_int(threads, "threads", owner, minimum=1)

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
        # One hop-count matrix serves every k of the batch.
        reach = hop_counts(nodes, link_model)
        propagations = np.stack([
            gco_propagation(damage_differential_adjacency(remaining, destroyed, centre, hops=k, link_model=link_model,
                                                          reach=reach), 0.5)
            for k in self.hops
        ])
        # The network reads the nodes in the paper's area (the identity for a swarm inside it).
        framed = (nodes[:, :axes] - lower) * (frame / sides)
        features = framed / frame if self.normalise_inputs else framed
        with torch_threads(self.threads):
            with torch.random.fork_rng(devices=[]):
                torch.manual_seed(seed)
                network = build_deep_gcn(axes, self.width, axes, layers=self.layers, dropout=self.dropout)
                optimiser = torch.optim.Adam(network.parameters(), lr=self.learning_rate)
                p = torch.as_tensor(propagations, dtype=torch.float32)
                x = torch.as_tensor(np.broadcast_to(features, (len(self.hops), *features.shape)).copy(), dtype=torch.float32)
                start = torch.as_tensor(remaining[:, :axes], dtype=torch.float32)
                area_lower = torch.as_tensor(lower, dtype=torch.float32)
                half_area = torch.as_tensor(0.5 * sides, dtype=torch.float32)
                best_loss, best_targets, best_k, best_step = np.inf, remaining[:, :axes].copy(), self.hops[0], -1
                for step in range(self.episodes):
                    out = area_lower + half_area * (torch.tanh(network(x, p)[:, :n, :]) + 1.0)
                    moved = out - start
                    losses = moved.norm(dim=2).max(dim=1).values + moved.abs().sum(dim=2).sum(dim=1) / n
                    candidates = out.detach().numpy().astype(float)
                    for index, k in enumerate(self.hops):
                        positions = remaining.copy()
                        positions[:, :axes] = candidates[index]
                        value = self.penalty * (number_of_clusters(positions, link_model) - 1) + float(losses[index].detach())
                        if value < best_loss:
                            best_loss, best_targets, best_k, best_step = value, candidates[index], k, step
                    optimiser.zero_grad()
                    losses.sum().backward()
                    optimiser.step()
        targets = remaining.copy()
        targets[:, :axes] = best_targets
        return targets, {"hops": best_k, "best_episode": best_step, "best_loss": float(best_loss),
                         "episodes": self.episodes, "dimension": axes, "area": area.to_dict()}
