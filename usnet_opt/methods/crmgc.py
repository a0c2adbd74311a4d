"""CR-MGC (Sec. III, Algorithm 2) as the ``crmgc`` planner of the method registry.

On-line part: VRG with eta and epsilon, meta parameters for the n remaining UAVs from a
:class:`~usnet_opt.gcn.store.MetaStore` (random initialisation when no store is given or it has
none for n; ``info["initialisation"]`` says which), M episodes of training, the best iterate as
targets. The plan's ``info`` says whether the GCN's own output is connected
(``gcn_connected``). When it is not, the default ``fallback="gco"`` returns the GCO's X^{k*}
instead (connected by construction when the GCO converges) and records ``fallback_used``;
``fallback=None`` reproduces the paper without that safety net. ``Planner.plan`` re-checks the
connectivity of whatever is returned, so a disconnected plan is never reported as healed.

A measured caveat (benchmarks/bench_crmgc.py): at the paper's eta = 0.3 the VRG is nearly
complete, so I - H L_v is nearly the averaging matrix and after the first layer every UAV has
the same features: the network sends all UAVs to one point (a connected but poor plan, J_s
around 600 m). A sparser VRG (eta = 0.75 as in the authors' code, or 1.0) lets the output differ
per UAV; with ``output="displacement", surrogate="mst"`` it then finds much shorter connected
plans on many instances.

CR-MGCM (or any caller) can run the on-line part on an arbitrary subset of positions, reusing
stored meta parameters::

    planner = CRMGC(meta_store="meta/")          # loads Gamma*_n per n on demand, cached
    plan = planner.plan(subset, seed=7)          # plan.targets, plan.info["gcn_connected"], ...
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.gco import iterate_to_connected
from usnet_opt.graph import is_connected
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import Planner

__all__ = ["CRMGC"]


class CRMGC(Planner):
    """Communication-relaxed meta graph convolution (the planner of problem P1).

    Parameters
    ----------
    preset : {"fair", "paper", "reference-code"}
        GCN settings (:mod:`usnet_opt.gcn.presets`): eta, epsilon, width, M, early stop, ...
    width, layers, episodes : int, optional
        Override the preset's hidden width, Q and M.
    meta_store : str or Path, optional
        Directory of stored meta parameters; absent or lacking n: random initialisation.
    fallback : {"gco", None}
        What to return when the GCN output is disconnected.
    surrogate : {None, "mst", "algebraic"}
        Differentiable connectivity term added to the loss (see :mod:`usnet_opt.gcn.loss`).
    seed : int, optional
        Fixes the initialisation / dropout seed; otherwise the ``seed`` of :meth:`plan` is used.
    threads : int, optional
        torch intra-op threads while training (restored afterwards); None leaves torch's setting.
        On a busy 2-core machine one thread was faster than two (benchmarks/bench_crmgc.py).
    **overrides
        Any other :class:`~usnet_opt.gcn.presets.GCNSettings` field (output, learning_rate,
        eta, epsilon, dropout, surrogate_weight, ...).

    Examples
    --------
    >>> planner = CRMGC(width=8, layers=2, episodes=3)
    >>> planner.describe()["preset"]
    'fair'
    """

    name: ClassVar[str] = "crmgc"
    information_used: ClassVar[str] = "global positions of the remaining UAVs"
    propagation: ClassVar[str] = "gco"

    def __init__(
        self,
        *,
        preset: str = "fair",
        width: int | None = None,
        layers: int | None = None,
        episodes: int | None = None,
        meta_store: str | Path | None = None,
        fallback: str | None = "gco",
        surrogate: str | None = None,
        seed: int | None = None,
        threads: int | None = None,
        **overrides: Any,
    ) -> None:
        from usnet_opt.gcn.presets import gcn_settings

        if fallback not in ("gco", None):
            raise InvalidParameterError(parameter_message("fallback", type(self).__name__, "'gco' or None", fallback))
        self.preset = preset
        self.settings = gcn_settings(
            preset, width=width, layers=layers, episodes=episodes, surrogate=surrogate, **overrides
        )
        self.meta_store = Path(meta_store) if meta_store is not None else None
        self.fallback = fallback
        self.seed = seed
        self.threads = threads
        self._store = None
        self._states: dict[int, Any] = {}

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "kind": self.kind,
            "preset": self.preset,
            "settings": self.settings.to_dict(),
            "meta_store": str(self.meta_store) if self.meta_store is not None else None,
            "fallback": self.fallback,
            "seed": self.seed,
            "threads": self.threads,
        }

    def initial_state(self, n: int):
        """(state dict or None, "meta" | "random") for n remaining UAVs."""
        if self.meta_store is None:
            return None, "random"
        if self._store is None:
            from usnet_opt.gcn.store import MetaStore

            self._store = MetaStore.open(self.meta_store)
        if n not in self._states:
            # Loaded (and its sha256 verified) once per n; replans of the same size reuse it.
            self._states[n] = self._store.load(n, settings=self.settings)
        state = self._states[n]
        return (state, "meta") if state is not None else (None, "random")

    def _with_threads(self, work):
        if self.threads is None:
            return work()
        import torch

        previous = torch.get_num_threads()
        torch.set_num_threads(int(self.threads))
        try:
            return work()
        finally:
            torch.set_num_threads(previous)

    def _train(self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None):
        from usnet_opt.gcn.online import train_online

        state, how = self.initial_state(len(positions))
        result = train_online(
            positions, settings=self.settings, initial_state=state, propagation=self.propagation,  # type: ignore[arg-type]
            link_model=link_model, seed=seed,
        )
        return result, how

    def _targets(
        self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        seed = self.seed if self.seed is not None else seed
        base = {"preset": self.preset, "width": self.settings.width, "layers": self.settings.layers,
                "surrogate": self.settings.surrogate, "fallback": self.fallback}
        if len(positions) < 2 or is_connected(positions, link_model):
            return positions.copy(), {**base, "already_connected": True, "gcn_connected": True,
                                      "fallback_used": False, "episodes": 0, "initialisation": None}
        result, how = self._with_threads(lambda: self._train(positions, link_model=link_model, seed=seed))
        info: dict[str, Any] = {**base, "already_connected": False, "initialisation": how, **result.summary(),
                                "fallback_used": False, "k_star": None}
        targets = result.targets
        if not result.connected and self.fallback == "gco":
            gco = iterate_to_connected(
                positions, eta=self.settings.eta, epsilon=self.settings.epsilon,
                eta_reading=self.settings.eta_reading, link_model=link_model,  # type: ignore[arg-type]
                graph=result.graph,
            )
            info["k_star"] = gco.k_star
            info["fallback_reason"] = gco.reason
            if gco.converged:
                targets = gco.positions
                info["fallback_used"] = True
        return targets, info
