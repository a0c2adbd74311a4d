"""Off-line meta-learning of CR-MGC (Sec. III-B, Algorithm 2 off-line part) and Fig. 9 / 10 data.

For the n-th meta GCN, episode u draws a support topology Y_n^(u) and a query topology Z_n^(u)
(n points uniform in the box, redrawn until the link graph is NOT connected) and updates the meta
parameters Gamma_n in two steps:

* ``meta_update="gradient"`` (the ``paper`` preset), eqs. (support_set_update) and
  (query_set_update) as printed::

      Pi_ddagger = Gamma^{u-1} - alpha grad_Pi L(Pi, Y),   Pi = Gamma^{u-1}
      Gamma^u    = Gamma^{u-1} - alpha grad_{Pi_ddagger} L(Pi_ddagger, Z)

  (the outer gradient is taken at Pi_ddagger, i.e. a first-order update);
* ``meta_update="adam-delta"`` (``reference-code``): a temporary network copied from Gamma takes
  one Adam step on Y and one on Z; Gamma += the change made by the query step. The Adam state
  persists across the episodes of one n (an assumption: the published code does not make it
  unambiguous), with the learning-rate schedule 1e-3 / 1e-4 / 1e-5 at episodes 0 / 100 / 250.

The box of the topologies is the settings' ``box``, the network's frame: the paper's area. The
frame does not change with the swarm: on-line, a planner maps each swarm's area onto it
(:mod:`usnet_opt.area`), so meta parameters trained in the paper's area serve a swarm of any
size, and the shipped store (n = 2..200, drawn in the paper's area) stays as it is. For a swarm
inside the paper's area the map is the identity, exactly the setting the store was trained in.

:func:`meta_train` trains one n, or a shared initialisation for several n at once (each episode
then draws its n from the given list; the GCN's parameters do not depend on n).
:func:`meta_train_range` runs n = n_min..n_max into a :class:`~usnet_opt.gcn.store.MetaStore`,
resumable per n, saving loss curves (Fig. 9). :func:`online_curves` returns Fig. 10's curves.

Why plain meta-learning drifts, and the connectivity guard
----------------------------------------------------------
The loss of Sec. III-B has no gradient for its cluster term (:mod:`usnet_opt.gcn.loss`): both
steps of an episode only shrink the largest displacement, i.e. pull the outputs towards the
inputs. On-line, the cluster term still acts, through the choice of the lowest-loss iterate;
off-line nothing selects, so Gamma drifts until its outputs fall apart: the query loss of a
shared n = 2..200 initialisation grows from about 650 to 1300+ over 400 episodes (most query
outputs disconnected) and, with the code's update, its output on unseen swarms starts
disconnected on 17-50 % of them (three seeds).

``guard="connected"`` gives the cluster term the same role off-line that it has on-line:
the query step's change is applied to Gamma only when the temporary network's output on the
query topology Z^(u) *after* the query step is connected (C = 1, one forward pass, no
gradient); otherwise Gamma^u = Gamma^(u-1). The support step and the query step themselves are
unchanged (eqs. support_set_update / query_set_update, or the code's Adam steps), so this is a
selection of updates, not a new loss. With ``adam-delta`` the Adam moments of the temporary
network keep the rejected step (they belong to the temporary optimiser; only Gamma is guarded).
:attr:`MetaTrainingResult.accepted` records each decision.

What was measured before choosing the shipped configuration (dev set: 30 seeded one-off UEDs
from ``benchmarks/bench_meta.py``'s generator at seed 20000, neither the bench nor the held-out
set; one shared initialisation for n = 2..200 unless stated, width 128, on-line ``fair``
settings; mean best faithful loss at M = 0 / 50 / 200 on-line episodes, mean over the
meta-training seeds listed; a loss above tau = 1000 is a disconnected output):

======================================================  ======  ======  =======  =======
meta-training (U0 episodes)                             M = 0   M = 50  M = 200  seeds
======================================================  ======  ======  =======  =======
random initialisation (no meta-training)                890     534     310      -
``gradient`` (printed rule), alpha 1e-4, U0 = 1000      1017    447     319      0, 1
  same + ``guard="connected"``                          707     576     362      0
``adam-delta``, constant 3e-4, U0 = 1000                2763    387     320      0
  same + guard                                          2099    418     303      0
``adam-delta``, constant 1e-3, U0 = 100                 839     346     290      0, 1, 2
``adam-delta``, code's schedule, U0 = 400               1097    365     292      0, 1, 2
  **same + guard** (shipped, seed 0)                    801     363     278      0, 1, 2, 3
  same + guard, 4 buckets (2-50, ..., 151-200)          741     371     279      0, 1
  same, 4 buckets, no guard                             1464    380     320      0
pre-training (:func:`pretrain`), Adam 1e-3, U0 = 400    1834    769     749      0, 1
  same + guard                                          1570    654     640      0, 1
======================================================  ======  ======  =======  =======

Per seed the values spread by about +-30 at M = 50. Without the guard one meta-training seed in
three left a case disconnected after 200 on-line episodes; with it none of four did, and its
M = 200 spread was 274-283. Buckets cost four times the storage and training for no gain, so
the shipped store is one shared initialisation. Guard variants that judge the candidate Gamma^u
instead of the temporary network (on Z, or on Y and Z), or that keep a step only when the query
loss does not grow, did no better (M = 200: 297-308 at constant 3e-4). Picking the meta iterate
by a validation score on random topologies was tried too and rejected: the score did not track
the UED cases (one seed kept the last iterate, M = 50 412). The check on the bench and held-out
sets is ``benchmarks/bench_meta.py``.

The shipped store (``CRMGC(meta_store="shipped")``, :func:`usnet_opt.gcn.store.shipped_store_path`)
is the bold row at seed 0, made by::

    usnet-opt meta-train --mode shared --n-min 2 --n-max 200 --episodes 400 --seed 0 \
        --meta-update adam-delta --guard connected --threads 1 --out usnet_opt/gcn/data/meta

(about 10-15 s of training on one thread; the safetensors file is byte-identical from run to run).
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import torch
from torch.func import functional_call

from usnet_opt._validation import check_int
from usnet_opt.errors import DestructionNotFoundError, InvalidParameterError, parameter_message
from usnet_opt.gcn.loss import restoration_loss
from usnet_opt.gcn.model import build_model
from usnet_opt.gcn.online import make_optimizer, prepare_propagation, train_online
from usnet_opt.gcn.presets import GCNSettings, gcn_settings
from usnet_opt.gcn.store import MetaStore
from usnet_opt.graph import is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel
from usnet_opt.swarm import uniform_positions

#: Choices of the ``guard`` option of :func:`meta_train` (None: every step applied, as printed).
GUARDS = (None, "connected")

__all__ = [
    "GUARDS",
    "MAX_META_N",
    "random_disconnected_topology",
    "MetaTrainingResult",
    "meta_train",
    "pretrain",
    "meta_train_range",
    "online_curves",
]


#: The largest n meta-training accepts: the largest swarm the toolkit plans for (its scale
#: benchmark's 10,000 UAVs). Every n up to n_max is trained, so a typo such as 100000000 would
#: otherwise start a run that never ends in practice.
MAX_META_N = 10_000


def random_disconnected_topology(
    n: int,
    rng: np.random.Generator,
    *,
    box: tuple[float, float, float] = (1000.0, 1000.0, 100.0),
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    max_attempts: int = 10_000,
) -> np.ndarray:
    """n points uniform in ``box``, redrawn until their link graph is not connected (S_n, W_n).

    Raises
    ------
    DestructionNotFoundError
        When ``max_attempts`` draws were all connected.
    """
    n = check_int(n, "n", "random_disconnected_topology", minimum=2)
    for _ in range(max_attempts):
        positions = uniform_positions(n, box, rng)
        if not is_connected(positions, link_model):
            return positions
    raise DestructionNotFoundError(
        f"random_disconnected_topology drew {max_attempts} connected topologies of {n} UAVs; "
        "the box is too small for a disconnected one."
    )


@dataclass
class MetaTrainingResult:
    """Meta parameters and the loss curves of their training (Fig. 9).

    Attributes
    ----------
    state : dict of tensors
        Gamma* (the GCN's state dict).
    support_losses, query_losses : list of float
        Faithful loss of the temporary network on Y^(u) (before the support step) and on Z^(u)
        (before the query step), per episode.
    n_values : list of int
        n of each episode.
    accepted : list of bool
        Whether episode u changed Gamma (always True without a guard).
    time_s : float
    """

    state: dict[str, torch.Tensor]
    support_losses: list[float] = field(default_factory=list)
    query_losses: list[float] = field(default_factory=list)
    n_values: list[int] = field(default_factory=list)
    accepted: list[bool] = field(default_factory=list)
    time_s: float = 0.0

    def curves(self) -> dict[str, list]:
        """JSON-ready curves."""
        return {"support_loss": self.support_losses, "query_loss": self.query_losses, "n": self.n_values,
                "accepted": self.accepted}


def _loss(params, model, x, matrix, settings, link_model):
    out = functional_call(model, params, (x, matrix))
    return restoration_loss(
        out, x, link_model=link_model, tau=settings.tau, surrogate=settings.surrogate,
        surrogate_weight=settings.surrogate_weight,
    )


def _check_guard(guard, owner):
    if guard not in GUARDS:
        raise InvalidParameterError(parameter_message("guard", owner, f"one of {list(GUARDS)}", guard))
    return guard


def _query_output_connected(params, model, z, p_z, link_model) -> bool:
    """Whether the network with ``params`` maps the query topology to one cluster (no gradient)."""
    from usnet_opt.graph import number_of_clusters

    # The deterministic network is judged: no dropout sample, and the dropout stream is not consumed.
    was_training = model.training
    model.eval()
    try:
        with torch.no_grad():
            out = functional_call(model, params, (z, p_z))
    finally:
        model.train(was_training)
    return number_of_clusters(out.double().numpy(), link_model) == 1


def _instance(n, rng, settings, link_model):
    positions = random_disconnected_topology(n, rng, box=tuple(settings.box), link_model=link_model)
    matrix, _ = prepare_propagation(
        positions, eta=settings.eta, epsilon=settings.epsilon, eta_reading=settings.eta_reading, link_model=link_model
    )
    return torch.from_numpy(positions).to(torch.float32), matrix


def meta_train(
    n: int | Sequence[int],
    *,
    settings: GCNSettings | None = None,
    preset: str = "fair",
    seed: int = 0,
    episodes: int | None = None,
    initial_state: Mapping[str, torch.Tensor] | None = None,
    guard: str | None = None,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    progress: Callable[[int], None] | None = None,
) -> MetaTrainingResult:
    """Meta-train the n-th mGCN (or one shared initialisation for a list of n), Algorithm 2.

    Parameters
    ----------
    n : int or sequence of int
        Number of RUAVs; a sequence trains one shared initialisation (n drawn per episode).
    settings : GCNSettings, optional
        Defaults to ``gcn_settings(preset)``; ``meta_update`` picks the printed update or the code's.
    seed : int
        Seeds the initialisation (Gamma^0), the support/query topologies and dropout.
    episodes : int, optional
        U0 (defaults to ``settings.meta_episodes``).
    initial_state : mapping, optional
        Gamma^0 (random from ``seed`` otherwise).
    guard : {None, "connected"}
        None: every query step updates Gamma (eq. query_set_update). ``"connected"``: only when
        the temporary network's output on Z^(u) after its query step is connected (see the
        module docstring).
    link_model : LinkModel
    progress : callable, optional
        Called with 1 after each episode (e.g. ``tqdm.update``).

    Returns
    -------
    MetaTrainingResult

    Raises
    ------
    InvalidParameterError
        For n below 2, episodes below 1 or an unknown guard.
    """
    start = time.perf_counter()
    guard = _check_guard(guard, "meta_train")
    settings = settings if settings is not None else gcn_settings(preset)
    ns = [int(n)] if np.isscalar(n) else [int(v) for v in n]
    if not ns or min(ns) < 2:
        raise InvalidParameterError(parameter_message("n", "meta_train", "at least 2 (or a list of such)", n))
    episodes = settings.meta_episodes if episodes is None else check_int(episodes, "episodes", "meta_train", minimum=1)
    rng = np.random.default_rng([int(seed), *sorted(set(ns))[:1], len(ns)])
    model = build_model(settings, seed=seed)
    if initial_state is not None:
        model.load_state_dict(dict(initial_state))
    model.train()
    meta = {name: p.detach().clone() for name, p in model.named_parameters()}
    result = MetaTrainingResult(state={})
    optimizer = None
    temp = None
    if settings.meta_update == "adam-delta":
        temp = build_model(settings, seed=seed)
        temp.load_state_dict(meta, strict=False)
        temp.train()
        optimizer = torch.optim.Adam(temp.parameters(), lr=settings.meta_lr_at(0))
    for u in range(episodes):
        n_u = ns[0] if len(ns) == 1 else int(rng.choice(ns))
        y, p_y = _instance(n_u, rng, settings, link_model)
        z, p_z = _instance(n_u, rng, settings, link_model)
        if settings.meta_update == "gradient":
            meta, support, query, accept = _gradient_episode(meta, model, (y, p_y), (z, p_z), settings, link_model, guard)
        else:
            assert temp is not None and optimizer is not None
            meta, support, query, accept = _adam_delta_episode(
                meta, temp, optimizer, u, (y, p_y), (z, p_z), settings, link_model, guard
            )
        result.accepted.append(bool(accept))
        result.support_losses.append(support.faithful)
        result.query_losses.append(query.faithful)
        result.n_values.append(n_u)
        if progress is not None:
            progress(1)
    model.load_state_dict(meta, strict=False)
    result.state = {k: v.detach().clone() for k, v in model.state_dict().items()}
    result.time_s = time.perf_counter() - start
    return result


def _gradient_episode(meta, model, support_set, query_set, settings, link_model, guard):
    """One episode of the printed update (eqs. support_set_update and query_set_update).

    Returns the new Gamma, the support and query losses, and whether the episode was accepted
    (always, without a guard).
    """
    (y, p_y), (z, p_z) = support_set, query_set
    alpha = settings.meta_learning_rate
    pi = {k: v.clone().requires_grad_(True) for k, v in meta.items()}
    support = _loss(pi, model, y, p_y, settings, link_model)
    grads = torch.autograd.grad(support.total, list(pi.values()), allow_unused=True)
    pi_dd = {
        k: (v - alpha * g if g is not None else v).detach().requires_grad_(True)
        for (k, v), g in zip(pi.items(), grads)
    }
    query = _loss(pi_dd, model, z, p_z, settings, link_model)
    grads = torch.autograd.grad(query.total, list(pi_dd.values()), allow_unused=True)
    steps = {
        k: (alpha * g if g is not None else torch.zeros_like(v)) for (k, v), g in zip(pi_dd.items(), grads)
    }
    accept = guard is None or _query_output_connected(
        {k: (v - steps[k]).detach() for k, v in pi_dd.items()}, model, z, p_z, link_model
    )
    if accept:
        meta = {k: (v - steps[k]).detach() for k, v in meta.items()}
    return meta, support, query, accept


def _adam_delta_episode(meta, temp, optimizer, episode, support_set, query_set, settings, link_model, guard):
    """One episode of the code's update: Adam steps on a temporary network started at Gamma, the
    query step's change added to Gamma.

    Returns the new Gamma, the support and query losses, and whether the episode was accepted.
    """
    (y, p_y), (z, p_z) = support_set, query_set
    for group in optimizer.param_groups:
        group["lr"] = settings.meta_lr_at(episode)
    with torch.no_grad():
        for name, p in temp.named_parameters():
            p.copy_(meta[name])
    support = _loss(dict(temp.named_parameters()), temp, y, p_y, settings, link_model)
    optimizer.zero_grad(set_to_none=True)
    support.total.backward()
    optimizer.step()
    before = {name: p.detach().clone() for name, p in temp.named_parameters()}
    query = _loss(dict(temp.named_parameters()), temp, z, p_z, settings, link_model)
    optimizer.zero_grad(set_to_none=True)
    query.total.backward()
    optimizer.step()
    accept = guard is None or _query_output_connected(dict(temp.named_parameters()), temp, z, p_z, link_model)
    if accept:
        meta = {name: meta[name] + (p.detach() - before[name]) for name, p in temp.named_parameters()}
    return meta, support, query, accept


def pretrain(
    n: int | Sequence[int],
    *,
    settings: GCNSettings | None = None,
    preset: str = "fair",
    seed: int = 0,
    episodes: int | None = None,
    guard: str | None = None,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
) -> MetaTrainingResult:
    """Conventional pre-training on the same data as :func:`meta_train` (Fig. 10's "pre-trained").

    One network, one optimiser (``settings.optimizer`` at ``settings.learning_rate``), two plain
    steps per episode: on Y^(u), then on Z^(u). No inner/outer split. The same ``seed``, n and
    ``episodes`` draw the same topologies as :func:`meta_train`.

    ``guard="connected"`` (a control for the meta guard, not part of the paper): an episode's two
    steps are kept only when the network's output on Z^(u) after them is connected; otherwise the
    parameters return to their values before the episode (the optimiser's moments keep it).
    """
    start = time.perf_counter()
    guard = _check_guard(guard, "pretrain")
    settings = settings if settings is not None else gcn_settings(preset)
    ns = [int(n)] if np.isscalar(n) else [int(v) for v in n]
    episodes = settings.meta_episodes if episodes is None else check_int(episodes, "episodes", "pretrain", minimum=1)
    rng = np.random.default_rng([int(seed), *sorted(set(ns))[:1], len(ns)])
    model = build_model(settings, seed=seed)
    model.train()
    optimizer = make_optimizer(model.parameters(), settings, settings.learning_rate)
    result = MetaTrainingResult(state={})
    for _ in range(episodes):
        n_u = ns[0] if len(ns) == 1 else int(rng.choice(ns))
        values = []
        before = {name: p.detach().clone() for name, p in model.named_parameters()} if guard else None
        pair = (_instance(n_u, rng, settings, link_model), _instance(n_u, rng, settings, link_model))
        for x, matrix in pair:
            terms = _loss(dict(model.named_parameters()), model, x, matrix, settings, link_model)
            optimizer.zero_grad(set_to_none=True)
            terms.total.backward()
            optimizer.step()
            values.append(terms.faithful)
        accept = guard is None or _query_output_connected(dict(model.named_parameters()), model, *pair[1], link_model)
        if not accept:
            assert before is not None
            with torch.no_grad():
                for name, p in model.named_parameters():
                    p.copy_(before[name])
        result.accepted.append(bool(accept))
        result.support_losses.append(values[0])
        result.query_losses.append(values[1])
        result.n_values.append(n_u)
    result.state = {k: v.detach().clone() for k, v in model.state_dict().items()}
    result.time_s = time.perf_counter() - start
    return result


def _buckets_cover(n_min: int, n_max: int, buckets: list[tuple[int, int]]) -> list[tuple[int, int]]:
    chosen = [(max(lo, n_min), min(hi, n_max)) for lo, hi in buckets if hi >= n_min and lo <= n_max]
    return [b for b in chosen if b[0] <= b[1]]


def meta_train_range(
    directory: str | Path,
    *,
    n_min: int = 2,
    n_max: int = 200,
    settings: GCNSettings | None = None,
    preset: str = "fair",
    seed: int = 0,
    episodes: int | None = None,
    mode: str = "per-n",
    buckets: list[tuple[int, int]] | None = None,
    guard: str | None = None,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    progress: bool = True,
) -> dict[str, Any]:
    """Meta-train n = n_min..n_max into a store at ``directory``, resumable per entry.

    ``mode="per-n"`` trains one network per n (Algorithm 2); ``"shared"`` one initialisation for
    the whole range (n drawn per episode); ``"buckets"`` one per n-range of ``buckets``. Entries
    already in the store are skipped, so a stopped run continues where it stopped. Loss curves go
    to ``directory/curves/<key>.json`` and ``directory/curves.csv`` (Fig. 9). ``guard`` is
    :func:`meta_train`'s, recorded in the manifest (``"training"``, empty without a guard); a
    store is resumed only with the same one.

    Returns
    -------
    dict
        ``{"trained": [...keys], "skipped": [...keys], "time_s": float, "store_bytes": int}``.
    """
    settings = settings if settings is not None else gcn_settings(preset)
    guard = _check_guard(guard, "meta_train_range")
    n_min = check_int(n_min, "n_min", "meta_train_range", minimum=2)
    n_max = check_int(n_max, "n_max", "meta_train_range", minimum=n_min)
    if n_max > MAX_META_N:
        raise InvalidParameterError(parameter_message("n_max", "meta_train_range",
                                                      f"an integer in [{n_min}, {MAX_META_N:,}]", n_max))
    episodes = settings.meta_episodes if episodes is None else check_int(episodes, "episodes", "meta_train_range", minimum=1)
    if mode == "per-n":
        jobs = [(f"n{n:03d}", [n]) for n in range(n_min, n_max + 1)]
        store_buckets = None
    elif mode == "shared":
        jobs = [("shared", list(range(n_min, n_max + 1)))]
        store_buckets = None
    elif mode == "buckets":
        if not buckets:
            raise InvalidParameterError(parameter_message("buckets", "meta_train_range", "a list of (low, high)", buckets))
        store_buckets = _buckets_cover(n_min, n_max, [tuple(map(int, b)) for b in buckets])
        jobs = [(f"b{lo:03d}-{hi:03d}", list(range(lo, hi + 1))) for lo, hi in store_buckets]
    else:
        raise InvalidParameterError(parameter_message("mode", "meta_train_range", "'per-n', 'shared' or 'buckets'", mode))
    store = MetaStore.create(
        directory, settings=settings, seed=seed, mode=mode, buckets=store_buckets,  # type: ignore[arg-type]
        # Recorded only when set, so stores made before the option existed resume unchanged.
        training={"guard": guard} if guard is not None else {},
    )
    curves_dir = Path(directory) / "curves"
    curves_dir.mkdir(exist_ok=True)
    todo = [(key, ns) for key, ns in jobs if not store.has_key(key)]
    skipped = [key for key, _ in jobs if store.has_key(key)]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(todo) * episodes, desc="meta-train", unit="episode")
    start = time.perf_counter()
    trained = []
    try:
        for key, ns in todo:
            if bar is not None:
                bar.set_postfix_str(key)
            result = meta_train(
                ns if len(ns) > 1 else ns[0], settings=settings, seed=seed, episodes=episodes, guard=guard,
                link_model=link_model, progress=bar.update if bar is not None else None,
            )
            # Curves first: an entry counts as done only once its parameters are in the manifest.
            (curves_dir / f"{key}.json").write_text(json.dumps({"key": key, **result.curves()}))
            store.save(ns[0], result.state, key=key, n_range=[ns[0], ns[-1]], meta_episodes=episodes,
                       time_s=result.time_s, accepted_episodes=int(sum(result.accepted)))
            trained.append(key)
    finally:
        if bar is not None:
            bar.close()
        _write_curves_csv(curves_dir, Path(directory) / "curves.csv")
    return {"trained": trained, "skipped": skipped, "time_s": time.perf_counter() - start, "store_bytes": store.size_bytes}


def _write_curves_csv(curves_dir: Path, path: Path) -> None:
    rows = []
    for file in sorted(curves_dir.glob("*.json")):
        data = json.loads(file.read_text())
        accepted = data.get("accepted") or [True] * len(data["n"])
        for episode, (s, q, n, a) in enumerate(zip(data["support_loss"], data["query_loss"], data["n"], accepted)):
            rows.append([data["key"], n, episode, s, q, int(a)])
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["key", "n", "episode", "support_loss", "query_loss", "accepted"])
        writer.writerows(rows)


def online_curves(
    positions: np.ndarray,
    *,
    meta_state: Mapping[str, torch.Tensor] | None,
    pretrained_state: Mapping[str, torch.Tensor] | None,
    settings: GCNSettings | None = None,
    preset: str = "fair",
    seed: int = 0,
    episodes: int | None = None,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
) -> dict[str, list[float]]:
    """On-line loss per episode from meta, pre-trained and random parameters (Fig. 10).

    Returns
    -------
    dict
        ``{"meta": [...], "pretrained": [...], "random": [...], "episode": [0..M]}``; a start
        whose state is None is left out.
    """
    settings = settings if settings is not None else gcn_settings(preset)
    out: dict[str, list[float]] = {}
    for label, state in (("meta", meta_state), ("pretrained", pretrained_state), ("random", None)):
        if label != "random" and state is None:
            continue
        result = train_online(
            positions, settings=settings, initial_state=state, seed=seed, episodes=episodes, link_model=link_model
        )
        out[label] = [float(v) for v in result.losses]
    out["episode"] = list(range(len(out["random"])))
    return out
