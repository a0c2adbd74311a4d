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

:func:`meta_train` trains one n, or a shared initialisation for several n at once (each episode
then draws its n from the given list; the GCN's parameters do not depend on n).
:func:`meta_train_range` runs n = n_min..n_max into a :class:`~usnet_opt.gcn.store.MetaStore`,
resumable per n, saving loss curves (Fig. 9). :func:`online_curves` returns Fig. 10's curves.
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

__all__ = [
    "random_disconnected_topology",
    "MetaTrainingResult",
    "meta_train",
    "pretrain",
    "meta_train_range",
    "online_curves",
]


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
    time_s : float
    """

    state: dict[str, torch.Tensor]
    support_losses: list[float] = field(default_factory=list)
    query_losses: list[float] = field(default_factory=list)
    n_values: list[int] = field(default_factory=list)
    time_s: float = 0.0

    def curves(self) -> dict[str, list]:
        """JSON-ready curves."""
        return {"support_loss": self.support_losses, "query_loss": self.query_losses, "n": self.n_values}


def _loss(params, model, x, matrix, settings, link_model):
    out = functional_call(model, params, (x, matrix))
    return restoration_loss(
        out, x, link_model=link_model, tau=settings.tau, surrogate=settings.surrogate,
        surrogate_weight=settings.surrogate_weight,
    )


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
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    progress: Callable[[int], None] | None = None,
) -> MetaTrainingResult:
    """Meta-train the n-th mGCN (or one shared initialisation for a list of n).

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
    link_model : LinkModel
    progress : callable, optional
        Called with 1 after each episode (e.g. ``tqdm.update``).

    Returns
    -------
    MetaTrainingResult
    """
    start = time.perf_counter()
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
            meta = {k: (v - alpha * g if g is not None else v).detach() for (k, v), g in zip(meta.items(), grads)}
        else:
            assert temp is not None and optimizer is not None
            for group in optimizer.param_groups:
                group["lr"] = settings.meta_lr_at(u)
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
            meta = {name: meta[name] + (p.detach() - before[name]) for name, p in temp.named_parameters()}
        result.support_losses.append(support.faithful)
        result.query_losses.append(query.faithful)
        result.n_values.append(n_u)
        if progress is not None:
            progress(1)
    model.load_state_dict(meta, strict=False)
    result.state = {k: v.detach().clone() for k, v in model.state_dict().items()}
    result.time_s = time.perf_counter() - start
    return result


def pretrain(
    n: int | Sequence[int],
    *,
    settings: GCNSettings | None = None,
    preset: str = "fair",
    seed: int = 0,
    episodes: int | None = None,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
) -> MetaTrainingResult:
    """Conventional pre-training on the same data as :func:`meta_train` (Fig. 10's "pre-trained").

    One network, one optimiser (``settings.optimizer`` at ``settings.learning_rate``), two plain
    steps per episode: on Y^(u), then on Z^(u). No inner/outer split.
    """
    start = time.perf_counter()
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
        for x, matrix in (_instance(n_u, rng, settings, link_model), _instance(n_u, rng, settings, link_model)):
            terms = _loss(dict(model.named_parameters()), model, x, matrix, settings, link_model)
            optimizer.zero_grad(set_to_none=True)
            terms.total.backward()
            optimizer.step()
            values.append(terms.faithful)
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
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    progress: bool = True,
) -> dict[str, Any]:
    """Meta-train n = n_min..n_max into a store at ``directory``, resumable per entry.

    ``mode="per-n"`` trains one network per n (Algorithm 2); ``"shared"`` one initialisation for
    the whole range (n drawn per episode); ``"buckets"`` one per n-range of ``buckets``. Entries
    already in the store are skipped, so a stopped run continues where it stopped. Loss curves go
    to ``directory/curves/<key>.json`` and ``directory/curves.csv`` (Fig. 9).

    Returns
    -------
    dict
        ``{"trained": [...keys], "skipped": [...keys], "time_s": float, "store_bytes": int}``.
    """
    settings = settings if settings is not None else gcn_settings(preset)
    n_min = check_int(n_min, "n_min", "meta_train_range", minimum=2)
    n_max = check_int(n_max, "n_max", "meta_train_range", minimum=n_min)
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
    store = MetaStore.create(directory, settings=settings, seed=seed, mode=mode, buckets=store_buckets)  # type: ignore[arg-type]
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
                ns if len(ns) > 1 else ns[0], settings=settings, seed=seed, episodes=episodes,
                link_model=link_model, progress=bar.update if bar is not None else None,
            )
            # Curves first: an entry counts as done only once its parameters are in the manifest.
            (curves_dir / f"{key}.json").write_text(json.dumps({"key": key, **result.curves()}))
            store.save(ns[0], result.state, key=key, n_range=[ns[0], ns[-1]], meta_episodes=episodes, time_s=result.time_s)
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
        for episode, (s, q, n) in enumerate(zip(data["support_loss"], data["query_loss"], data["n"])):
            rows.append([data["key"], n, episode, s, q])
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["key", "n", "episode", "support_loss", "query_loss"])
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
