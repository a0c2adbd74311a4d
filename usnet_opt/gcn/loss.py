"""The loss of Sec. III-B and optional differentiable connectivity surrogates.

L(Theta, X) = tau (C^Q - 1) + max_i ||p^Q_i - p_i||  (tau = 1000),

the Lagrange function of problem (P1-dagger). C^Q, the number of clusters of the output under the
link model, is counted by the core graph code (:func:`usnet_opt.graph.number_of_clusters`) on a
detached copy: it is piecewise constant in the output, so **the cluster term has no gradient**;
only the largest-displacement term trains the network, and the cluster term acts through the
choice of the best iterate (the lowest loss seen). This is the faithful default.

Optional surrogates add a differentiable term that does push towards connectivity:

``"mst"``
    sum over the edges of a minimum spanning tree of the output of relu(length - 0.99 R): zero
    exactly when every MST edge is within range, i.e. when the output is connected (cut
    property); the tree is chosen on the detached output, its edge lengths carry the gradient.
``"algebraic"``
    relu(lambda_target - lambda_2(L_soft)) for the Laplacian of the soft adjacency
    a_ij = sigmoid((0.99 R - l_ij) / (0.05 R)): the algebraic connectivity of a soft graph.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.graph import minimum_spanning_tree_edges, number_of_clusters
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

__all__ = [
    "LossTerms",
    "TrainingObjective",
    "restoration_loss",
    "training_objective",
    "max_displacement_gradient",
    "count_clusters",
    "faithful_loss_value",
    "mst_surrogate",
    "algebraic_surrogate",
    "SURROGATES",
]

#: Surrogates aim slightly inside the link range so that outputs do not sit on its boundary.
RANGE_MARGIN = 0.99
#: Target algebraic connectivity of the soft graph for the ``algebraic`` surrogate.
ALGEBRAIC_TARGET = 1e-2


@dataclass
class LossTerms:
    """One evaluation of the loss.

    Attributes
    ----------
    total : torch.Tensor
        The differentiable objective (faithful loss, plus surrogate when chosen).
    faithful : float
        tau (C^Q - 1) + max displacement: the value used to pick the best iterate.
    clusters : int
        C^Q of the output under the link model.
    max_displacement : float
        J_s of the output, metres.
    surrogate : float
        Value of the surrogate term (0 when none).
    """

    total: torch.Tensor
    faithful: float
    clusters: int
    max_displacement: float
    surrogate: float = 0.0

    @property
    def connected(self) -> bool:
        return self.clusters == 1


def _safe_norm(v: torch.Tensor) -> torch.Tensor:
    # The gradient of ||v|| is undefined at 0 (coincident points); the offset keeps it finite.
    return torch.sqrt((v * v).sum(dim=-1) + 1e-12)


def mst_surrogate(targets: torch.Tensor, link_range: float) -> torch.Tensor:
    """Sum of relu(l_e - 0.99 R) over a minimum spanning tree of ``targets`` (differentiable in l_e)."""
    if targets.shape[0] < 2:
        return targets.sum() * 0.0
    edges, _ = minimum_spanning_tree_edges(targets.detach().cpu().double().numpy())
    index = torch.from_numpy(edges)
    lengths = _safe_norm(targets[index[:, 0]] - targets[index[:, 1]])
    return torch.relu(lengths - RANGE_MARGIN * link_range).sum()


def algebraic_surrogate(targets: torch.Tensor, link_range: float) -> torch.Tensor:
    """relu(1e-2 - lambda_2) of the soft-adjacency Laplacian of ``targets`` (float64 eigensolver)."""
    if targets.shape[0] < 2:
        return targets.sum() * 0.0
    t = targets.double()
    distances = _safe_norm(t[:, None, :] - t[None, :, :])
    weights = torch.sigmoid((RANGE_MARGIN * link_range - distances) / (0.05 * link_range))
    weights = weights * (1.0 - torch.eye(t.shape[0], dtype=t.dtype))
    lap = torch.diag(weights.sum(dim=1)) - weights
    lambda_2 = torch.linalg.eigvalsh(lap)[1]
    return torch.relu(ALGEBRAIC_TARGET - lambda_2).to(targets.dtype)


SURROGATES = {"mst": mst_surrogate, "algebraic": algebraic_surrogate}

#: Up to this many UAVs C^Q is counted from condensed ``pdist`` distances, beyond it from KD-tree
#: pairs. The GCN's outputs are often clumped (the ``box`` output gathers whole swarms within a
#: few link ranges), where the KD-tree returns nearly all n^2 / 2 pairs as int64 index pairs:
#: measured at n = 1000 on a clumped output, 89 ms against 12 ms for the condensed distances
#: (on the spread input swarm the KD-tree takes 1 ms against 3 ms). Both give the same count:
#: the graph code decides every pair on pdist-identical distances.
CONDENSED_COUNT_LIMIT = 3000


def count_clusters(targets: np.ndarray, link_model: LinkModel = DEFAULT_LINK_MODEL) -> int:
    """C^Q of an output (n, 3) under ``link_model``, from condensed distances up to
    :data:`CONDENSED_COUNT_LIMIT` UAVs and KD-tree pairs beyond (the same count either way)."""
    if targets.shape[0] == 0:
        return 0
    representation = "dense" if targets.shape[0] <= CONDENSED_COUNT_LIMIT else "sparse"
    return number_of_clusters(targets, link_model, representation=representation)


@dataclass
class TrainingObjective:
    """The differentiable part of the loss of Sec. III-B, without the cluster count.

    Attributes
    ----------
    total : torch.Tensor
        max_i ||p^Q_i - p_i|| plus the weighted surrogate: what the gradient step descends
        (tau (C^Q - 1) is a constant for autograd, so it is left out).
    max_displacement : float
        J_s of the output, metres.
    surrogate : float
        Value of the surrogate term (0 when none).
    """

    total: torch.Tensor
    max_displacement: float
    surrogate: float = 0.0


def _check_surrogate(surrogate: str | None, owner: str) -> None:
    if surrogate not in (None, *SURROGATES):
        raise InvalidParameterError(parameter_message("surrogate", owner, f"one of {[None, *SURROGATES]}", surrogate))


def training_objective(
    targets: torch.Tensor,
    positions: torch.Tensor,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    tau: float = 1000.0,
    surrogate: str | None = None,
    surrogate_weight: float = 10.0,
) -> TrainingObjective:
    """max_i ||p^Q_i - p_i|| (Sec. III-B), optionally plus a surrogate, with no cluster count.

    The gradient of :func:`restoration_loss` is this objective's: its cluster term is constant.
    On-line training descends it at every episode and counts C^Q only for the iterates that
    may be kept (:func:`usnet_opt.gcn.online.train_online`).

    Parameters
    ----------
    targets, positions : tensor (n, 3)
        The GCN output X^Q and its input X_t.
    link_model : LinkModel
        Its range scales the surrogates.
    tau : float
        Scales the ``algebraic`` surrogate (see :func:`restoration_loss`).
    surrogate : {None, "mst", "algebraic"}
    surrogate_weight : float

    Returns
    -------
    TrainingObjective
    """
    _check_surrogate(surrogate, "training_objective")
    displacement = _safe_norm(targets - positions).max()
    total = displacement
    value = 0.0
    if surrogate is not None:
        term = SURROGATES[surrogate](targets, link_model.range)
        scale = surrogate_weight if surrogate == "mst" else surrogate_weight * tau / ALGEBRAIC_TARGET
        total = total + scale * term
        value = float(term.detach())
    return TrainingObjective(total=total, max_displacement=float(displacement.detach()), surrogate=value)


def max_displacement_gradient(targets: torch.Tensor, positions: torch.Tensor) -> tuple[float, torch.Tensor]:
    """J_s = max_i ||p^Q_i - p_i|| and its gradient with respect to ``targets``, without autograd.

    The same value and gradient as autograd gives for :func:`training_objective` without a
    surrogate: (p^Q_i - p_i) / ||p^Q_i - p_i|| (with the same 1e-12 offset) on the farthest-moved
    row, shared equally by tied rows as torch's ``max`` shares it.

    Parameters
    ----------
    targets, positions : tensor (n, 3), n >= 1

    Returns
    -------
    (float, tensor (n, 3))

    Examples
    --------
    >>> value, grad = max_displacement_gradient(torch.tensor([[3.0, 4, 0], [1, 0, 0]]), torch.zeros(2, 3))
    >>> round(value, 3), grad[0].tolist(), grad[1].tolist()
    (5.0, [0.6000000238418579, 0.800000011920929, 0.0], [0.0, 0.0, 0.0])
    """
    with torch.no_grad():
        difference = targets - positions
        norms = _safe_norm(difference)
        top, row = norms.max(dim=0)
        grad = torch.zeros_like(difference)
        ties = int((norms == top).sum())
        if ties == 1:
            grad[row] = difference[row] / top
        else:
            rows = norms == top
            grad[rows] = difference[rows] / (top * ties)
        return float(top), grad


def restoration_loss(
    targets: torch.Tensor,
    positions: torch.Tensor,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    tau: float = 1000.0,
    surrogate: str | None = None,
    surrogate_weight: float = 10.0,
) -> LossTerms:
    """tau (C^Q - 1) + max_i ||p^Q_i - p_i|| (Sec. III-B), optionally plus a surrogate.

    Parameters
    ----------
    targets : tensor (n, 3)
        The GCN output X^Q.
    positions : tensor (n, 3)
        Its input X_t.
    link_model : LinkModel
        Decides the clusters of the output.
    tau : float
        Lagrange multiplier (1000 in the paper and the code).
    surrogate : {None, "mst", "algebraic"}
    surrogate_weight : float
        Multiplies the surrogate (metres of loss per metre of excess for ``mst``; for
        ``algebraic`` it is scaled by tau / ALGEBRAIC_TARGET, so a fully split soft graph costs
        about surrogate_weight * tau).

    Returns
    -------
    LossTerms
        ``total`` carries gradient only through the displacement term (and the surrogate): the
        cluster count tau (C^Q - 1) is a constant for autograd.

    Raises
    ------
    InvalidParameterError
        For an unknown ``surrogate``.
    """
    _check_surrogate(surrogate, "restoration_loss")
    objective = training_objective(
        targets, positions, link_model=link_model, tau=tau, surrogate=surrogate, surrogate_weight=surrogate_weight
    )
    clusters = count_clusters(targets.detach().cpu().double().numpy(), link_model) if len(targets) else 0
    d = objective.max_displacement
    return LossTerms(
        total=objective.total + tau * (clusters - 1), faithful=tau * (clusters - 1) + d, clusters=int(clusters),
        max_displacement=d, surrogate=objective.surrogate,
    )


def faithful_loss_value(targets: np.ndarray, positions: np.ndarray, *, link_model: LinkModel, tau: float) -> float:
    """NumPy value of tau (C - 1) + max displacement (no autograd)."""
    clusters = count_clusters(np.asarray(targets, dtype=float), link_model)
    return float(tau * (clusters - 1) + np.linalg.norm(targets - positions, axis=1).max())
