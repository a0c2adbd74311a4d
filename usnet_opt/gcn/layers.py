"""Graph-convolution layer of CR-MGC (Sec. III-B, "Backbones of the GCN").

One layer computes ``X_out = P (X_in Theta) + b`` where P is a propagation matrix: for CR-MGC the
GCO matrix I - H L_v of the virtual graph, taken from :func:`usnet_opt.gco.propagation_matrix`
(the one implementation), for GCN-2017 Kipf and Welling's D~^{-1/2} (A + I) D~^{-1/2}.
The ReLU, the dropout and the output map live in :mod:`usnet_opt.gcn.model`.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from scipy import sparse
from torch import nn

from usnet_opt.gco import propagation_matrix
from usnet_opt.graph import VirtualGraph, adjacency
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

__all__ = ["GraphConvolution", "gco_propagation", "kipf_welling_propagation", "to_torch_matrix"]


def to_torch_matrix(matrix: np.ndarray | sparse.spmatrix, *, dtype: torch.dtype = torch.float32) -> torch.Tensor:
    """A NumPy or SciPy matrix as a torch tensor (sparse COO for SciPy sparse input)."""
    if sparse.issparse(matrix):
        coo = sparse.coo_matrix(matrix)
        indices = torch.from_numpy(np.vstack([coo.row, coo.col]).astype(np.int64))
        return torch.sparse_coo_tensor(
            indices, torch.from_numpy(coo.data).to(dtype), coo.shape, check_invariants=True
        ).coalesce()
    return torch.from_numpy(np.ascontiguousarray(matrix, dtype=float)).to(dtype)


def gco_propagation(
    graph: VirtualGraph, epsilon: float = 1.0, *, dtype: torch.dtype = torch.float32
) -> torch.Tensor:
    """I - H L_v (H = epsilon / ||A_v||_inf) of eq. (virtual_gcn_equ) as a torch matrix.

    Built by :func:`usnet_opt.gco.propagation_matrix`, so the NumPy GCO and the GCN layers use the
    same operator. Compute it once per instance: every layer and every episode reuses it.
    """
    return to_torch_matrix(propagation_matrix(graph, epsilon), dtype=dtype)


def kipf_welling_propagation(
    positions: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    dtype: torch.dtype = torch.float32,
) -> torch.Tensor:
    """D~^{-1/2} (A + I) D~^{-1/2} of the actual link graph (Kipf and Welling, ICLR 2017).

    Block-diagonal when the swarm is split: clusters do not see each other (GCN-2017 baseline).
    """
    matrix = adjacency(positions, link_model)
    if sparse.issparse(matrix):
        a_tilde = sparse.csr_matrix(matrix, dtype=float) + sparse.identity(matrix.shape[0], format="csr")
        inv_sqrt = 1.0 / np.sqrt(np.asarray(a_tilde.sum(axis=1)).ravel())
        scale = sparse.diags(inv_sqrt)
        return to_torch_matrix((scale @ a_tilde @ scale).tocsr(), dtype=dtype)
    a_tilde = np.asarray(matrix, dtype=float) + np.eye(matrix.shape[0])
    inv_sqrt = 1.0 / np.sqrt(a_tilde.sum(axis=1))
    return to_torch_matrix(inv_sqrt[:, None] * a_tilde * inv_sqrt[None, :], dtype=dtype)


class GraphConvolution(nn.Module):
    """``X_out = P (X_in Theta) + b`` (one GCL of Fig. GCN, before its ReLU).

    Parameters
    ----------
    in_channels, out_channels : int
        Columns of X_in (n, in_channels) and of X_out (n, out_channels).
    bias : bool
        Add a learnable row vector b (1, out_channels).
    dtype : torch.dtype

    Notes
    -----
    Shapes: ``x`` (n, in_channels), ``propagation`` (n, n) dense or sparse, output
    (n, out_channels). The product is associated as (P X) Theta when in_channels < out_channels
    (cheaper for the 3-column input) and as P (X Theta) otherwise; the result is the same.
    Initialisation (:meth:`reset_parameters`): weights and bias uniform in +-1/sqrt(out_channels),
    as in the authors' code.
    """

    def __init__(self, in_channels: int, out_channels: int, *, bias: bool = True, dtype: torch.dtype = torch.float32):
        super().__init__()
        self.in_channels = int(in_channels)
        self.out_channels = int(out_channels)
        self.weight = nn.Parameter(torch.empty(self.in_channels, self.out_channels, dtype=dtype))
        self.bias = nn.Parameter(torch.empty(1, self.out_channels, dtype=dtype)) if bias else None
        self.reset_parameters()

    def reset_parameters(self, generator: torch.Generator | None = None) -> None:
        """Uniform(-1/sqrt(out), 1/sqrt(out)) for weight and bias, from ``generator`` when given."""
        bound = 1.0 / math.sqrt(self.out_channels)
        with torch.no_grad():
            self.weight.uniform_(-bound, bound, generator=generator)
            if self.bias is not None:
                self.bias.uniform_(-bound, bound, generator=generator)

    def forward(self, x: torch.Tensor, propagation: torch.Tensor) -> torch.Tensor:
        if self.in_channels < self.out_channels:
            out = _apply(propagation, x) @ self.weight
        else:
            out = _apply(propagation, x @ self.weight)
        return out + self.bias if self.bias is not None else out

    def extra_repr(self) -> str:
        return f"{self.in_channels}, {self.out_channels}, bias={self.bias is not None}"


def _apply(propagation: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    return torch.sparse.mm(propagation, x) if propagation.is_sparse else propagation @ x
