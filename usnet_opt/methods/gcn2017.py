"""GCN-2017 baseline (Kipf and Welling, ICLR 2017) as the ``gcn2017`` planner.

The network and the training loop of CR-MGC, but each layer propagates with the renormalised
adjacency D~^{-1/2} (A + I) D~^{-1/2} of the actual link graph of the remaining UAVs instead of
I - H L_v of the virtual graph; the matrix is block-diagonal when the swarm is split, so clusters
do not see each other. Always randomly initialised (no meta-learning).

Defaults per preset: ``reference-code`` follows the published comparison (Adam 1e-5, a fixed
1000 steps, no early stop); ``fair`` (the default) and ``paper`` use CR-MGC's loop of the same
preset (:mod:`usnet_opt.gcn.presets`), the paper giving no settings for this baseline, so that
both networks are trained on an equal footing. ``persistent=True`` keeps training the same network (and
its optimiser) across replans, as the published general-UED runs do.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from usnet_opt.links import LinkModel
from usnet_opt.methods.crmgc import CRMGC

__all__ = ["GCN2017"]

_PRESET_DEFAULTS = {
    "fair": {},
    "paper": {},
    "reference-code": {"learning_rate": 1e-5, "episodes": 1000, "early_stop": False, "lr_drop_to": None},
}


class GCN2017(CRMGC):
    """Kipf-Welling propagation in CR-MGC's network and loop.

    Parameters
    ----------
    preset : {"fair", "paper", "reference-code"}
    persistent : bool
        Keep one network and optimiser across :meth:`plan` calls (call :meth:`reset` to forget).
    fallback : {None, "gco"}
        None by default (the baseline as published); "gco" adds CR-MGC's safety net.
    **options
        As for :class:`~usnet_opt.methods.crmgc.CRMGC` (width, layers, episodes, seed, ``area``,
        ...); ``meta_store`` is not accepted.
    """

    name: ClassVar[str] = "gcn2017"
    label = "GCN-2017"
    colour = "#1f77b4"
    display_order = 40
    propagation: ClassVar[str] = "kipf-welling"

    def __init__(self, *, preset: str = "fair", persistent: bool = False, fallback: str | None = None, **options: Any):
        if "meta_store" in options:
            from usnet_opt.errors import InvalidParameterError

            raise InvalidParameterError("The 'meta_store' option is not accepted by GCN2017: the baseline is not meta-learned.")
        merged = {**_PRESET_DEFAULTS.get(preset, {}), **{k: v for k, v in options.items() if v is not None}}
        super().__init__(preset=preset, fallback=fallback, **merged)
        self.persistent = bool(persistent)
        self._model = None
        self._optimizer = None

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "persistent": self.persistent, "propagation": self.propagation}

    def reset(self) -> None:
        """Forget the persistent network."""
        self._model = None
        self._optimizer = None

    def _train(self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None):
        from usnet_opt.gcn.online import train_online

        settings = self.settings.for_positions(positions)
        if not self.persistent:
            result = train_online(positions, settings=settings, propagation="kipf-welling", link_model=link_model, seed=seed)
            return result, "random"
        how = "random" if self._model is None else "persistent"
        if self._model is not None:
            # The kept network maps this replan's area (the swarm may have moved beyond the last one).
            self._model.set_area(settings.output_area())
        result = train_online(
            positions, settings=settings, model=self._model, optimizer=self._optimizer,
            propagation="kipf-welling", link_model=link_model, seed=seed if self._model is None else None,
        )
        self._model, self._optimizer = result.model, result.optimizer
        return result, how
