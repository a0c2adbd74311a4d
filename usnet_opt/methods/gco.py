"""GCO planner: the target of each RUAV is its row of X^{k*}, the first GCO iterate that is
connected under the link model (Sec. III-A, eq. q*). This is also CR-MGC's fallback.

Information used: global positions of the remaining UAVs.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from usnet_opt.gco import iterate_to_connected
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import Planner
from usnet_opt.params import GCOParameters, get_preset

__all__ = ["GCOPlanner"]


class GCOPlanner(Planner):
    """Targets X^{k*} of the GCO with H = epsilon / ||A_v||_inf on the VRG of eta.

    Parameters
    ----------
    preset : {"paper", "reference-code"}
        Supplies eta, epsilon, the reading of eq. (d_range) and the iteration bound unless given
        explicitly.
    eta, epsilon, max_iterations : optional overrides.
    eta_reading : {"printed", "swapped"}, optional
        Override of the reading of eq. (d_range) (:func:`usnet_opt.graph.virtual_distance`).
    """

    name = "gco"
    label = "GCO"
    colour = "#17becf"
    display_order = 90

    def __init__(
        self,
        *,
        preset: str = "paper",
        eta: float | None = None,
        epsilon: float | None = None,
        max_iterations: int | None = None,
        eta_reading: str | None = None,
    ) -> None:
        base = get_preset(preset).gco
        self.preset = preset
        self.parameters = GCOParameters(
            eta=base.eta if eta is None else eta,
            epsilon=base.epsilon if epsilon is None else epsilon,
            max_iterations=base.max_iterations if max_iterations is None else max_iterations,
            eta_reading=base.eta_reading if eta_reading is None else eta_reading,
        )

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "kind": self.kind,
            "preset": self.preset,
            "eta": self.parameters.eta,
            "epsilon": self.parameters.epsilon,
            "eta_reading": self.parameters.eta_reading,
        }

    def _targets(self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> tuple[np.ndarray, dict]:
        if positions.shape[0] < 2:
            return positions.copy(), {"k_star": 0, "gco_reason": "fewer than two UAVs"}
        result = iterate_to_connected(
            positions,
            eta=self.parameters.eta,
            epsilon=self.parameters.epsilon,
            eta_reading=self.parameters.eta_reading,  # type: ignore[arg-type]
            link_model=link_model,
            max_iterations=self.parameters.max_iterations,
        )
        return result.positions, {
            "k_star": result.k_star,
            "gco_converged": result.converged,
            "gco_reason": result.reason,
            "L_max_m": result.L_max,
            "d_v_m": result.graph.d_v,
        }
