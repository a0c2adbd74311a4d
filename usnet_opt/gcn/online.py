"""On-line execution of CR-MGC (Algorithm 2, on-line part).

Build the virtual RUAV graph with eta and epsilon, compute the propagation matrix once, load the
meta parameters (or any initial state), train M episodes with the loss of Sec. III-B and keep the
best iterate (the output with the lowest loss seen, as the authors' code does). The result says
whether the GCN's own output is connected; falling back to the GCO is the planner's business
(:class:`usnet_opt.methods.crmgc.CRMGC`).

:func:`train_online` works on any array of positions, so CR-MGCM can call it on a cluster's
view of the swarm with its own seed and reuse stored meta parameters::

    store = MetaStore.open("meta/")
    result = train_online(subset, settings=settings, initial_state=store.load(len(subset), settings=settings), seed=7)
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Literal, Mapping

import numpy as np
import torch

# The first optimiser step imports torch._dynamo (about 1.4 s here); do it at import time so that a
# plan's wall time measures planning, not a one-off import.
import torch._dynamo  # noqa: F401,E402

from usnet_opt._validation import as_positions
from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.gcn.layers import gco_propagation, kipf_welling_propagation, use_sparse_propagation
from usnet_opt.gcn.loss import restoration_loss
from usnet_opt.gcn.model import GCN, build_model
from usnet_opt.gcn.presets import GCNSettings, gcn_settings
from usnet_opt.graph import DEFAULT_ETA_READING, VirtualGraph, virtual_graph
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

__all__ = ["OnlineResult", "make_optimizer", "prepare_propagation", "train_online"]

Propagation = Literal["gco", "kipf-welling"]


@dataclass
class OnlineResult:
    """Outcome of on-line training on one instance.

    Attributes
    ----------
    targets : ndarray (n, 3)
        The best iterate's output X^Q (lowest faithful loss seen).
    connected : bool
        Whether ``targets`` form one cluster under the link model (C^Q = 1).
    clusters : int
        C^Q of ``targets``.
    max_displacement : float
        J_s of ``targets`` in metres.
    loss : float
        Faithful loss of ``targets``.
    best_episode : int
        Index of the kept iterate (0 = the initial parameters, M = after the last update).
    episodes_run : int
        Gradient updates performed (below M after an early stop).
    stopped_early : bool
    losses : list of float
        Faithful loss of every evaluated iterate (Fig. 10's curve).
    graph_time_s, network_time_s, total_time_s : float
        Time spent on graph work (VRG, propagation matrix, cluster counts, surrogate trees) and
        on the network (forward, backward, optimiser).
    graph : VirtualGraph or None
        The VRG (None for the Kipf-Welling propagation).
    model : GCN
        The trained network (its parameters are those after the last update).
    optimizer : torch.optim.Optimizer
        Its optimiser (to continue training with its state).
    """

    targets: np.ndarray
    connected: bool
    clusters: int
    max_displacement: float
    loss: float
    best_episode: int
    episodes_run: int
    stopped_early: bool
    losses: list[float]
    graph_time_s: float
    network_time_s: float
    total_time_s: float
    graph: VirtualGraph | None = field(default=None, repr=False)
    model: GCN | None = field(default=None, repr=False)
    optimizer: torch.optim.Optimizer | None = field(default=None, repr=False)

    def summary(self) -> dict[str, Any]:
        """JSON-ready facts (no arrays)."""
        return {
            "gcn_connected": bool(self.connected),
            "gcn_clusters": int(self.clusters),
            "gcn_max_displacement_m": float(self.max_displacement),
            "gcn_loss": float(self.loss),
            "best_episode": int(self.best_episode),
            "episodes": int(self.episodes_run),
            "stopped_early": bool(self.stopped_early),
            "graph_time_s": float(self.graph_time_s),
            "network_time_s": float(self.network_time_s),
        }


def prepare_propagation(
    positions: np.ndarray,
    *,
    kind: Propagation = "gco",
    eta: float = 0.3,
    epsilon: float = 1.0,
    eta_reading: str = DEFAULT_ETA_READING,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    dtype: torch.dtype = torch.float32,
    representation: str = "auto",
) -> tuple[torch.Tensor, VirtualGraph | None]:
    """The propagation matrix of one instance: I - H L_v of the VRG (eq. virtual_gcn_equ), or
    Kipf-Welling's.

    Parameters
    ----------
    positions : array (n, 3)
    kind : {"gco", "kipf-welling"}
    eta, epsilon : float
        VRG weight of eq. (d_range) and step factor H = epsilon / ||A_v||_inf.
    eta_reading : {"printed", "swapped"}
        The reading of eq. (d_range) (:func:`usnet_opt.graph.virtual_distance`).
    link_model : LinkModel
        The link graph of the Kipf-Welling matrix.
    dtype : torch.dtype
    representation : {"auto", "dense", "sparse"}
        ``"auto"``: dense up to :data:`usnet_opt.gcn.layers.SPARSE_PROPAGATION_MIN_N` UAVs, sparse
        CSR beyond, where the VRG too is built in CSR form (no n x n array anywhere).

    Returns
    -------
    (tensor (n, n), VirtualGraph or None)
    """
    if kind not in ("gco", "kipf-welling"):
        raise InvalidParameterError(
            parameter_message("kind", "prepare_propagation", "'gco' or 'kipf-welling'", kind)
        )
    n = int(np.asarray(positions).shape[0])
    want_sparse = use_sparse_propagation(n, representation, owner="prepare_propagation")
    form = "sparse" if want_sparse else "dense"
    if kind == "gco":
        graph = virtual_graph(
            positions, eta, eta_reading=eta_reading, representation="sparse" if want_sparse else "auto"  # type: ignore[arg-type]
        )
        return gco_propagation(graph, epsilon, dtype=dtype, representation=form), graph
    return kipf_welling_propagation(positions, link_model=link_model, dtype=dtype, representation=form), None


def make_optimizer(parameters, settings: GCNSettings, learning_rate: float) -> torch.optim.Optimizer:
    """The on-line optimiser of ``settings`` (Adam or plain gradient steps) at ``learning_rate``.

    Adam uses torch's fused CPU kernel when every parameter is a float32 CPU tensor: the same
    update as the default loop over tensors, in about a third of its time on the GCN's 16 small
    tensors (measured: 0.28 ms against 0.97 ms per step at width 128).
    """
    parameters = list(parameters)
    if settings.optimizer == "adam":
        fused = all(p.device.type == "cpu" and p.dtype == torch.float32 for p in parameters)
        return torch.optim.Adam(parameters, lr=learning_rate, fused=fused or None)
    return torch.optim.SGD(parameters, lr=learning_rate)


def train_online(
    positions: np.ndarray,
    *,
    settings: GCNSettings | None = None,
    preset: str = "fair",
    initial_state: Mapping[str, torch.Tensor] | None = None,
    model: GCN | None = None,
    optimizer: torch.optim.Optimizer | None = None,
    propagation: Propagation = "gco",
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    seed: int | None = 0,
    episodes: int | None = None,
    learning_rate: float | None = None,
) -> OnlineResult:
    """Train the GCN on one instance for M episodes and return the best output (Algorithm 2).

    Parameters
    ----------
    positions : array (n, 3), n >= 2
        X_t, the remaining UAVs (any subset: the network's parameters do not depend on n).
    settings : GCNSettings, optional
        Defaults to ``gcn_settings(preset)``.
    preset : str
        Used when ``settings`` is None.
    initial_state : mapping, optional
        Parameters to start from (meta parameters Gamma*_n, pre-trained ones, ...); the model is
        otherwise initialised randomly from ``seed``.
    model : GCN, optional
        A network to keep training in place (GCN-2017's persistent mode); ``initial_state`` is
        then ignored.
    optimizer : torch.optim.Optimizer, optional
        With ``model``: an optimiser whose state carries over too.
    propagation : {"gco", "kipf-welling"}
        I - H L_v of the VRG (CR-MGC) or D~^{-1/2}(A + I)D~^{-1/2} of the link graph (GCN-2017).
    link_model : LinkModel
        Counts the clusters of the output.
    seed : int or None
        Seeds the initialisation and dropout.
    episodes, learning_rate : optional
        Override M and the learning rate of ``settings``.

    Returns
    -------
    OnlineResult
    """
    start = time.perf_counter()
    positions = as_positions(positions, "train_online", min_count=2)
    settings = settings if settings is not None else gcn_settings(preset)
    episodes = settings.episodes if episodes is None else int(episodes)
    rate = settings.learning_rate if learning_rate is None else float(learning_rate)

    tick = time.perf_counter()
    matrix, graph = prepare_propagation(
        positions, kind=propagation, eta=settings.eta, epsilon=settings.epsilon, eta_reading=settings.eta_reading,
        link_model=link_model,
    )
    graph_time = time.perf_counter() - tick
    if model is None:
        model = build_model(settings, seed=seed)
        if initial_state is not None:
            model.load_state_dict(dict(initial_state))
    elif seed is not None:
        model.generator.manual_seed(int(seed))
    if optimizer is None:
        optimizer = make_optimizer(model.parameters(), settings, rate)
    x = torch.from_numpy(positions).to(torch.float32)

    loss_kwargs = dict(
        link_model=link_model, tau=settings.tau, surrogate=settings.surrogate, surrogate_weight=settings.surrogate_weight
    )
    losses: list[float] = []
    best: tuple[float, int, np.ndarray, int, float] | None = None
    bad_steps = 0
    stopped_early = False
    patience = settings.patience
    updates = 0
    network_time = 0.0

    def evaluate(out: torch.Tensor, index: int):
        nonlocal best, graph_time, network_time
        tick = time.perf_counter()
        terms = restoration_loss(out, x, **loss_kwargs)
        graph_time += time.perf_counter() - tick
        losses.append(terms.faithful)
        if best is None or terms.faithful < best[0]:
            best = (terms.faithful, index, out.detach().double().numpy().copy(), terms.clusters, terms.max_displacement)
        return terms

    model.train()
    for episode in range(episodes + 1):
        tick = time.perf_counter()
        out = model(x, matrix)
        network_time += time.perf_counter() - tick
        if model.dropout > 0:
            # The kept iterate is the deterministic network, not one dropout sample.
            with torch.no_grad():
                model.eval()
                evaluate(model(x, matrix), episode)
                model.train()
            terms = restoration_loss(out, x, **loss_kwargs)
        else:
            terms = evaluate(out, episode)
        if episode == episodes:
            break
        if patience is not None and best is not None and episode - best[1] >= patience:
            stopped_early = True
            break
        if settings.early_stop and episode >= settings.warmup_steps and terms.faithful > settings.tau:
            bad_steps += 1
            if settings.lr_drop_to is not None:
                for group in optimizer.param_groups:
                    group["lr"] = settings.lr_drop_to
            if bad_steps > settings.max_bad_steps:
                stopped_early = True
                break
        tick = time.perf_counter()
        optimizer.zero_grad(set_to_none=True)
        terms.total.backward()
        optimizer.step()
        network_time += time.perf_counter() - tick
        updates += 1

    assert best is not None
    loss, best_episode, targets, clusters, displacement = best
    return OnlineResult(
        targets=targets,
        connected=clusters == 1,
        clusters=clusters,
        max_displacement=displacement,
        loss=loss,
        best_episode=best_episode,
        episodes_run=updates,
        stopped_early=stopped_early,
        losses=losses,
        graph_time_s=graph_time,
        network_time_s=network_time,
        total_time_s=time.perf_counter() - start,
        graph=graph,
        model=model,
        optimizer=optimizer,
    )
