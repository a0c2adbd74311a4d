"""On-line execution of CR-MGC (Algorithm 2, on-line part).

Build the virtual RUAV graph with eta and epsilon, compute the propagation matrix once, load the
meta parameters (or any initial state), train M episodes with the loss of Sec. III-B and keep the
best iterate (the output with the lowest loss seen, as the authors' code does). The result says
whether the GCN's own output is connected; falling back to the GCO is the planner's business
(:class:`usnet_opt.methods.crmgc.CRMGC`).

Cost. The training runs on :class:`usnet_opt.gcn.fused.FusedTrainer` (a hand-written backward
pass on one flat parameter buffer) wherever it computes what autograd would (no dropout, Adam or
plain steps); autograd otherwise. The cluster count C^Q only decides which iterate is kept, so
with ``trace=False`` (CR-MGC's planner) it is skipped for iterates whose J_s alone reaches the
best loss so far: they cannot be kept (the faithful loss is J_s plus a non-negative term).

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
from usnet_opt.gcn.fused import FusedTrainer, fused_training_supported, resolve_precision
from usnet_opt.gcn.layers import for_dense_products, gco_propagation, kipf_welling_propagation, use_sparse_propagation
from usnet_opt.gcn.loss import count_clusters, max_displacement_gradient, training_objective
from usnet_opt.gcn.model import GCN, build_model
from usnet_opt.gcn.presets import GCNSettings, gcn_settings
from usnet_opt.graph import DEFAULT_ETA_READING, VirtualGraph, virtual_graph
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

__all__ = ["ENGINES", "OnlineResult", "make_optimizer", "prepare_propagation", "train_online"]

Propagation = Literal["gco", "kipf-welling"]
Engine = Literal["auto", "fused", "autograd"]
#: Choices of :func:`train_online`'s ``engine``.
ENGINES: tuple[str, ...] = ("auto", "fused", "autograd")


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
        Faithful loss of every evaluated iterate (Fig. 10's curve); empty when trained with
        ``trace=False``.
    clusters_counted : int
        Iterates whose C^Q was counted (all of them with ``trace=True``).
    engine, precision : str
        How the network was trained ("fused" or "autograd") and the precision of its hidden
        products ("float32" or "bfloat16").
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
    clusters_counted: int
    engine: str
    precision: str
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
            "engine": self.engine,
            "precision": self.precision,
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
        ``"auto"``: dense up to :data:`usnet_opt.gcn.layers.SPARSE_PROPAGATION_MIN_N` UAVs; beyond,
        the VRG and the matrix are built in CSR form (no n x n array in the graph code) and the
        matrix is then expanded to a dense float32 tensor when it is dense enough for BLAS to
        multiply it faster (:func:`usnet_opt.gcn.layers.for_dense_products`: I - H L_v at the
        paper's eta, not Kipf-Welling's). ``"sparse"`` keeps the CSR tensor.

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
    graph = None
    if kind == "gco":
        graph = virtual_graph(
            positions, eta, eta_reading=eta_reading, representation="sparse" if want_sparse else "auto"  # type: ignore[arg-type]
        )
        matrix = gco_propagation(graph, epsilon, dtype=dtype, representation=form)
    else:
        matrix = kipf_welling_propagation(positions, link_model=link_model, dtype=dtype, representation=form)
    return (for_dense_products(matrix) if representation == "auto" else matrix), graph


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


class _AutogradEngine:
    """Training through autograd and a torch optimiser (any model, dropout, sparse COO, ...)."""

    #: Precision of the hidden products (autograd: always float32).
    precision = "float32"

    def __init__(self, model: GCN, optimizer: torch.optim.Optimizer, x: torch.Tensor, matrix: torch.Tensor,
                 objective_options: dict[str, Any]) -> None:
        self.model, self.optimizer, self.x, self.matrix = model, optimizer, x, matrix
        self.objective_options = objective_options
        self._objective = None

    def evaluate(self) -> tuple[torch.Tensor, float, torch.Tensor, float]:
        """Forward pass: (kept targets, their J_s, training targets, their J_s), detached.

        The kept iterate is the deterministic network; with dropout the training output is a
        dropout sample of it.
        """
        out = self.model(self.x, self.matrix)
        self._objective = training_objective(out, self.x, **self.objective_options)
        sample = out.detach()
        if self.model.dropout <= 0:
            return sample, self._objective.max_displacement, sample, self._objective.max_displacement
        with torch.no_grad():
            self.model.eval()
            kept = self.model(self.x, self.matrix)
            self.model.train()
            displacement = float((kept - self.x).norm(dim=1).max())
        return kept, displacement, sample, self._objective.max_displacement

    def step(self) -> None:
        """One update on the objective of the last :meth:`evaluate`."""
        self.optimizer.zero_grad(set_to_none=True)
        self._objective.total.backward()
        self.optimizer.step()

    def set_learning_rate(self, rate: float) -> None:
        for group in self.optimizer.param_groups:
            group["lr"] = rate

    def finish(self) -> None:
        """Nothing to copy: the model and the optimiser were trained in place."""


class _FusedEngine(_AutogradEngine):
    """Training with :class:`usnet_opt.gcn.fused.FusedTrainer`; the model and the optimiser are
    brought up to date by :meth:`finish`."""

    def __init__(self, model: GCN, optimizer: torch.optim.Optimizer, x: torch.Tensor, matrix: torch.Tensor,
                 objective_options: dict[str, Any], *, settings: GCNSettings, continued: bool) -> None:
        super().__init__(model, optimizer, x, matrix, objective_options)
        self.trainer = FusedTrainer(
            model, matrix, x, optimizer="adam" if isinstance(optimizer, torch.optim.Adam) else "sgd",
            learning_rate=optimizer.param_groups[0]["lr"], precision=resolve_precision(settings.precision, x.shape[0]),
            optimizer_state=optimizer if continued else None,
        )
        self.precision = self.trainer.precision
        self._gradient: torch.Tensor | None = None

    def evaluate(self) -> tuple[torch.Tensor, float, torch.Tensor, float]:
        targets = self.trainer.forward()
        if self.objective_options["surrogate"] is None:
            displacement, self._gradient = max_displacement_gradient(targets, self.x)
        else:
            leaf = targets.clone().requires_grad_(True)
            objective = training_objective(leaf, self.x, **self.objective_options)
            (self._gradient,) = torch.autograd.grad(objective.total, leaf)
            displacement = objective.max_displacement
        return targets, displacement, targets, displacement

    def step(self) -> None:
        self.trainer.step(self._gradient)

    def set_learning_rate(self, rate: float) -> None:
        self.trainer.learning_rate = float(rate)

    def finish(self) -> None:
        self.trainer.write_back(self.optimizer)


@dataclass
class _Kept:
    """The best iterate seen: (faithful loss, episode, targets, C^Q, J_s)."""

    loss: float
    episode: int
    targets: np.ndarray
    clusters: int
    displacement: float


def _engine(kind: Engine, model: GCN, optimizer: torch.optim.Optimizer, x: torch.Tensor, matrix: torch.Tensor,
            settings: GCNSettings, continued: bool, link_model: LinkModel) -> _AutogradEngine:
    if kind not in ENGINES:
        raise InvalidParameterError(parameter_message("engine", "train_online", f"one of {list(ENGINES)}", kind))
    supported = fused_training_supported(model, matrix, optimizer)
    if kind == "fused" and not supported:
        raise InvalidParameterError(
            "The 'engine' parameter of train_online is 'fused', which needs a GCN without dropout, a dense or CSR "
            "propagation matrix and an Adam or SGD optimiser. Got another combination instead; use 'auto'."
        )
    options = dict(link_model=link_model, tau=settings.tau, surrogate=settings.surrogate,
                   surrogate_weight=settings.surrogate_weight)
    if kind == "autograd" or not supported:
        return _AutogradEngine(model, optimizer, x, matrix, options)
    return _FusedEngine(model, optimizer, x, matrix, options, settings=settings, continued=continued)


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
    trace: bool = True,
    engine: Engine = "auto",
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
    trace : bool
        Record the faithful loss of every iterate in ``losses`` (Fig. 10's curve). False counts
        the clusters C^Q only of the iterates that may be kept (those whose J_s alone is below
        the best loss so far, and those the code's early-stop rule looks at) and leaves
        ``losses`` empty; the kept iterate, and so the plan, is the same.
    engine : {"auto", "fused", "autograd"}
        ``"fused"``: :class:`usnet_opt.gcn.fused.FusedTrainer` (hand-written backward pass, one flat
        parameter buffer; also what ``"auto"`` picks whenever it applies, see
        :func:`usnet_opt.gcn.fused.fused_training_supported`); ``"autograd"``: torch's autograd
        and optimiser (dropout, any ``settings.precision`` ignored: float32).

    Returns
    -------
    OnlineResult

    Raises
    ------
    InvalidParameterError
        For an unknown ``engine``, or ``"fused"`` where it does not apply.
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
    continued = optimizer is not None
    if model is None:
        model = build_model(settings, seed=seed)
        if initial_state is not None:
            model.load_state_dict(dict(initial_state))
    elif seed is not None:
        model.generator.manual_seed(int(seed))
    if optimizer is None:
        optimizer = make_optimizer(model.parameters(), settings, rate)
    x = torch.from_numpy(positions).to(torch.float32)
    model.train()
    runner = _engine(engine, model, optimizer, x, matrix, settings, continued, link_model)
    loop = _train_loop(runner, settings, episodes, link_model=link_model, trace=trace)
    runner.finish()
    best = loop.pop("best")
    return OnlineResult(
        targets=best.targets,
        connected=best.clusters == 1,
        clusters=best.clusters,
        max_displacement=best.displacement,
        loss=best.loss,
        best_episode=best.episode,
        graph_time_s=graph_time + loop.pop("graph_time_s"),
        total_time_s=time.perf_counter() - start,
        graph=graph,
        model=model,
        optimizer=optimizer,
        engine="fused" if isinstance(runner, _FusedEngine) else "autograd",
        precision=runner.precision,
        **loop,
    )


def _train_loop(runner: _AutogradEngine, settings: GCNSettings, episodes: int, *, link_model: LinkModel,
                trace: bool) -> dict[str, Any]:
    """The M episodes of :func:`train_online`: evaluate, keep the best, stop, step."""
    tau = settings.tau
    losses: list[float] = []
    best: _Kept | None = None
    bad_steps = updates = counted = 0
    stopped_early = False
    graph_time = network_time = 0.0
    for episode in range(episodes + 1):
        tick = time.perf_counter()
        kept, displacement, sample, sample_displacement = runner.evaluate()
        network_time += time.perf_counter() - tick
        tick = time.perf_counter()
        judged = settings.early_stop and episode >= settings.warmup_steps
        faithful = None
        # An iterate whose J_s alone reaches the best loss cannot be kept: its count is skipped
        # unless the trace or the code's early-stop rule needs it.
        if trace or best is None or displacement < best.loss or (judged and sample is kept and displacement <= tau):
            targets = kept.double().numpy()
            clusters = count_clusters(targets, link_model)
            counted += 1
            faithful = tau * (clusters - 1) + displacement
            if trace:
                losses.append(faithful)
            if best is None or faithful < best.loss:
                best = _Kept(faithful, episode, targets.copy(), clusters, displacement)
        if judged and sample is not kept:
            faithful = tau * (count_clusters(sample.double().numpy(), link_model) - 1) + sample_displacement
        elif judged and faithful is None:
            faithful = displacement  # above tau, or it would have been counted
        graph_time += time.perf_counter() - tick
        if episode == episodes:
            break
        if settings.patience is not None and best.clusters == 1 and episode - best.episode >= settings.patience:
            stopped_early = True
            break
        if judged and faithful > tau:
            bad_steps += 1
            if settings.lr_drop_to is not None:
                runner.set_learning_rate(settings.lr_drop_to)
            if bad_steps > settings.max_bad_steps:
                stopped_early = True
                break
        tick = time.perf_counter()
        runner.step()
        network_time += time.perf_counter() - tick
        updates += 1
    return {"best": best, "episodes_run": updates, "stopped_early": stopped_early, "losses": losses,
            "clusters_counted": counted, "graph_time_s": graph_time, "network_time_s": network_time}
