"""GCO planner: the target of each RUAV is its row of X^{k*}, the first GCO iterate that is
connected under the link model (Sec. III-A, eq. q*). This is also CR-MGC's fallback.

Information used: global positions of the remaining UAVs.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from usnet_opt.errors import ConvergenceError
from usnet_opt.gco import GCOResult, iterate_to_connected
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import Planner
from usnet_opt.params import GCOParameters, get_preset

__all__ = ["GCOPlanner", "contracting_gco"]

#: The authors' code's epsilon (the ``reference-code`` preset): the GCO again at it when the
#: printed epsilon = 1 oscillates (class Notes).
_CONTRACTING_EPSILON = get_preset("reference-code").gco.epsilon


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

    Notes
    -----
    Where the paper and the authors' code differ: at the paper's epsilon = 1 the GCO has no k*
    on a VRG with a bipartite component of the largest degree (two UAVs, always): I - H L_v has
    the eigenvalue -1 and the UAVs swap places for ever (:func:`usnet_opt.gco.iterate_to_connected`,
    reason ``"oscillates"``). The planner then runs the GCO again at the authors' code's
    epsilon = 0.99 (the ``reference-code`` preset), which contracts, and says so in the plan's
    info (``gco_oscillated``, ``epsilon_used``). Every other outcome is the printed GCO's; one
    that diverges (epsilon beyond the range of Proposition 1) raises
    :class:`usnet_opt.errors.ConvergenceError`, since its iterates are no plan.

    Examples
    --------
    >>> import numpy as np
    >>> plan = GCOPlanner().plan(np.array([[0.0, 0, 0], [5000.0, 0, 0]]))
    >>> plan.connected, plan.info["gco_oscillated"], plan.info["epsilon_used"]
    (True, True, 0.99)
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
        result, epsilon, oscillated = contracting_gco(
            positions,
            eta=self.parameters.eta,
            epsilon=self.parameters.epsilon,
            eta_reading=self.parameters.eta_reading,
            link_model=link_model,
            max_iterations=self.parameters.max_iterations,
        )
        if result.reason == "diverged":
            # Its iterates are no plan: they fly off beyond any coordinate range.
            raise ConvergenceError(
                f"The GCO diverged at epsilon = {epsilon:g} on these {positions.shape[0]} UAVs (its iterates left "
                f"every bound after {result.iterations} steps): epsilon must be in (0, 1], where Proposition 1's "
                f"contraction holds, or below 2 ||A_v||_inf / lambda_max(L_v) of the swarm's virtual graph."
            )
        return result.positions, {
            "k_star": result.k_star,
            "gco_converged": result.converged,
            "gco_reason": result.reason,
            "gco_oscillated": oscillated,
            "epsilon_used": epsilon,
            "L_max_m": result.L_max,
            "d_v_m": result.graph.d_v,
        }


def contracting_gco(
    positions: np.ndarray,
    *,
    eta: float,
    epsilon: float,
    eta_reading: str,
    link_model: LinkModel,
    max_iterations: int,
    graph: Any = None,
) -> tuple[GCOResult, float, bool]:
    """The GCO to k* (:func:`usnet_opt.gco.iterate_to_connected`), again at the authors' code's
    epsilon = 0.99 when the given one oscillates (:class:`GCOPlanner`'s Notes).

    Returns
    -------
    result : GCOResult
    epsilon_used : float
    oscillated : bool
        Whether the given epsilon oscillated (and ``result`` is the second run's).
    """
    def run(value: float, vrg: Any) -> GCOResult:
        return iterate_to_connected(positions, eta=eta, epsilon=value, eta_reading=eta_reading,  # type: ignore[arg-type]
                                    link_model=link_model, max_iterations=max_iterations, graph=vrg)

    result = run(epsilon, graph)
    if result.reason != "oscillates":
        return result, epsilon, False
    return run(_CONTRACTING_EPSILON, result.graph), _CONTRACTING_EPSILON, True
