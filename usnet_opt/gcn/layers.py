"""Graph-convolution layer of CR-MGC (Sec. III-B, "Backbones of the GCN").

One layer computes ``X_out = P (X_in Theta) + b`` where P is a propagation matrix: for CR-MGC the
GCO matrix I - H L_v of the virtual graph, taken from :func:`usnet_opt.gco.propagation_matrix`
(the one implementation), for GCN-2017 Kipf and Welling's D~^{-1/2} (A + I) D~^{-1/2}.
The ReLU, the dropout and the output map live in :mod:`usnet_opt.gcn.model`.

Dense or sparse. Up to :data:`SPARSE_PROPAGATION_MIN_N` UAVs both matrices are dense tensors
(the paper's sizes; every stored result was computed so, and BLAS is fastest there). Beyond it
they are sparse CSR tensors built without any n x n array, and a layer multiplies with
``torch.sparse.mm``. Both operators are symmetric, so the gradient P^T G of the product is P G:
:class:`_SymmetricSparseMM` computes it with the same CSR product instead of torch's generic
sparse backward (measured at n = 1000, width 128, 41% dense VRG: 6 ms against 27 ms per
forward and backward; dense BLAS takes 4 ms). What the sparse form saves depends on the graph:
the Kipf-Welling matrix of the link graph has a few entries per row, I - H L_v of the VRG at the
paper's eta = 0.3 has about 40% of n^2 (pairs within d_v), so it costs about as much memory as
the dense matrix (8 bytes per entry with int32 indices against 4 per float32 entry) and is
about 1.5 times slower per product; what it avoids is the dense n x n intermediate arrays of
the graph code (boolean adjacency, float64 Laplacian, identity). So on-line training
(:func:`usnet_opt.gcn.online.prepare_propagation`) expands a CSR matrix that dense into one float32
tensor straight from its CSR arrays (:func:`for_dense_products`, up to
:data:`DENSE_PRODUCT_MAX_BYTES`), where BLAS and its bfloat16 kernels apply; the graph code still
builds no n x n array, and the Kipf-Welling matrix stays CSR.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import torch
from scipy import sparse
from torch import nn

from usnet_opt._validation import check_int
from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.gco import SPARSE_GCO_MIN_N, propagation_matrix
from usnet_opt.graph import VirtualGraph, adjacency
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

__all__ = [
    "SPARSE_PROPAGATION_MIN_N",
    "DENSE_PRODUCT_MIN_SHARE",
    "DENSE_PRODUCT_MAX_BYTES",
    "for_dense_products",
    "GraphConvolution",
    "gco_propagation",
    "kipf_welling_propagation",
    "propagate",
    "to_torch_matrix",
    "use_sparse_propagation",
]

#: Above this many UAVs the propagation matrices are sparse CSR tensors (no n x n array); up to it
#: dense tensors, so that the paper's sizes keep their stored results bit for bit (a sparse
#: product sums in another order and changes the last bits).
SPARSE_PROPAGATION_MIN_N = SPARSE_GCO_MIN_N


#: A CSR propagation matrix with at least this share of non-zero entries is multiplied as a dense
#: tensor (:func:`for_dense_products`). The VRG at the paper's eta = 0.3 holds about 40% of all
#: pairs at every n, where BLAS on the dense matrix beats the CSR kernel (measured at n = 1000,
#: width 128, one thread: 2.8 ms against 13 ms per product in float32, 0.6 ms in bfloat16, which
#: has no CSR kernel); Kipf-Welling's matrix of the link graph has a few entries per row and stays CSR.
DENSE_PRODUCT_MIN_SHARE = 0.05
#: ... as long as the dense float32 matrix takes at most this many bytes (n = 8192 UAVs).
DENSE_PRODUCT_MAX_BYTES = 256 * 2**20


def for_dense_products(matrix: torch.Tensor) -> torch.Tensor:
    """``matrix`` as a dense tensor when it is a CSR tensor dense enough for BLAS to win.

    A CSR tensor with at least :data:`DENSE_PRODUCT_MIN_SHARE` of its n^2 entries non-zero, and
    whose dense form fits in :data:`DENSE_PRODUCT_MAX_BYTES`, is expanded by torch straight from
    its CSR arrays (no float64 or boolean n x n array of the graph code is made); any other
    tensor is returned as it is. The products are the same up to the order of the sums.

    Examples
    --------
    >>> csr = torch.eye(3).to_sparse_csr()
    >>> for_dense_products(csr).layout
    torch.strided
    """
    if matrix.layout != torch.sparse_csr:
        return matrix
    n_rows, n_cols = matrix.shape
    dense_bytes = n_rows * n_cols * matrix.element_size()
    if matrix.values().numel() < DENSE_PRODUCT_MIN_SHARE * n_rows * n_cols or dense_bytes > DENSE_PRODUCT_MAX_BYTES:
        return matrix
    return matrix.to_dense()


def use_sparse_propagation(n: int, representation: str = "auto", *, owner: str = "use_sparse_propagation") -> bool:
    """Whether a propagation matrix of ``n`` UAVs is built sparse.

    Parameters
    ----------
    n : int
        Number of UAVs.
    representation : {"auto", "dense", "sparse"}
        ``"auto"``: sparse above :data:`SPARSE_PROPAGATION_MIN_N` UAVs.
    owner : str
        The function named in the error message.

    Examples
    --------
    >>> use_sparse_propagation(200), use_sparse_propagation(2000), use_sparse_propagation(10, "sparse")
    (False, True, True)
    """
    if representation not in ("auto", "dense", "sparse"):
        raise InvalidParameterError(parameter_message("representation", owner, "'auto', 'dense' or 'sparse'", representation))
    check_int(n, "n", owner, minimum=0)
    return representation == "sparse" or (representation == "auto" and n > SPARSE_PROPAGATION_MIN_N)


def to_torch_matrix(matrix: np.ndarray | sparse.spmatrix, *, dtype: torch.dtype = torch.float32) -> torch.Tensor:
    """A NumPy or SciPy matrix as a torch tensor.

    SciPy sparse input gives a sparse CSR tensor (int32 indices when they fit, which torch's CPU
    kernel multiplies faster) when the matrix is symmetric, as both propagation operators are,
    and a coalesced COO tensor otherwise: :func:`propagate` takes P^T = P for a CSR tensor.
    """
    if sparse.issparse(matrix):
        csr = sparse.csr_matrix(matrix)
        csr.sum_duplicates()
        csr.sort_indices()
        if csr.shape[0] == csr.shape[1] and (csr != csr.T).nnz == 0:
            index_dtype = torch.int32 if max(csr.shape[0], csr.nnz) < np.iinfo(np.int32).max else torch.int64
            with warnings.catch_warnings():
                # torch flags CSR support as beta; the product and its symmetric gradient are
                # checked against the dense path in the tests.
                warnings.filterwarnings("ignore", message="Sparse CSR tensor support is in beta state")
                return torch.sparse_csr_tensor(
                    torch.from_numpy(csr.indptr.astype(np.int64)).to(index_dtype),
                    torch.from_numpy(csr.indices.astype(np.int64)).to(index_dtype),
                    torch.from_numpy(csr.data).to(dtype),
                    csr.shape,
                    check_invariants=True,
                )
        coo = csr.tocoo()
        indices = torch.from_numpy(np.vstack([coo.row, coo.col]).astype(np.int64))
        return torch.sparse_coo_tensor(
            indices, torch.from_numpy(coo.data).to(dtype), coo.shape, check_invariants=True
        ).coalesce()
    return torch.from_numpy(np.ascontiguousarray(matrix, dtype=float)).to(dtype)


def gco_propagation(
    graph: VirtualGraph,
    epsilon: float = 1.0,
    *,
    dtype: torch.dtype = torch.float32,
    representation: str = "auto",
) -> torch.Tensor:
    """I - H L_v (H = epsilon / ||A_v||_inf) of eq. (virtual_gcn_equ) as a torch matrix.

    Built by :func:`usnet_opt.gco.propagation_matrix`, so the NumPy GCO and the GCN layers use the
    same operator. Compute it once per instance: every layer and every episode reuses it.

    Parameters
    ----------
    graph : VirtualGraph
    epsilon : float
    dtype : torch.dtype
    representation : {"auto", "dense", "sparse"}
        ``"auto"``: a CSR tensor above :data:`SPARSE_PROPAGATION_MIN_N` UAVs (see
        :func:`use_sparse_propagation`), a dense one up to it.

    Returns
    -------
    torch.Tensor (n, n), strided or sparse CSR
    """
    want_sparse = use_sparse_propagation(graph.n, representation, owner="gco_propagation")
    return to_torch_matrix(
        propagation_matrix(graph, epsilon, representation="sparse" if want_sparse else "dense"), dtype=dtype
    )


def kipf_welling_propagation(
    positions: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    dtype: torch.dtype = torch.float32,
    representation: str = "auto",
) -> torch.Tensor:
    """D~^{-1/2} (A + I) D~^{-1/2} of the actual link graph (Kipf and Welling, ICLR 2017).

    Block-diagonal when the swarm is split: clusters do not see each other (GCN-2017 baseline).
    Above :data:`SPARSE_PROPAGATION_MIN_N` UAVs (``representation="auto"``) the adjacency comes
    from the KD-tree radius query of :func:`usnet_opt.graph.adjacency` and the result is a CSR
    tensor with a few entries per row: no n x n array is built.
    """
    n = int(np.asarray(positions).shape[0])
    want_sparse = use_sparse_propagation(n, representation, owner="kipf_welling_propagation")
    matrix = adjacency(positions, link_model, representation="sparse" if want_sparse else "auto")
    if sparse.issparse(matrix):
        a_tilde = (sparse.csr_matrix(matrix, dtype=float) + sparse.identity(matrix.shape[0], format="csr")).tocoo()
        inv_sqrt = 1.0 / np.sqrt(np.asarray(a_tilde.sum(axis=1)).ravel())
        # Entry (i, j) is s_i s_j (A~ is 0/1): one product of two floats, so (i, j) and (j, i)
        # are bit for bit equal and the CSR tensor keeps the symmetric product of propagate.
        values = a_tilde.data * (inv_sqrt[a_tilde.row] * inv_sqrt[a_tilde.col])
        normalised = sparse.csr_matrix((values, (a_tilde.row, a_tilde.col)), shape=a_tilde.shape)
        if representation == "dense":
            return to_torch_matrix(normalised.toarray(), dtype=dtype)
        return to_torch_matrix(normalised, dtype=dtype)
    a_tilde = np.asarray(matrix, dtype=float) + np.eye(matrix.shape[0])
    inv_sqrt = 1.0 / np.sqrt(a_tilde.sum(axis=1))
    return to_torch_matrix(inv_sqrt[:, None] * a_tilde * inv_sqrt[None, :], dtype=dtype)


class _SymmetricSparseMM(torch.autograd.Function):
    """P X for a constant symmetric sparse P; the gradient with respect to X is P^T G = P G."""

    @staticmethod
    def forward(ctx, propagation: torch.Tensor, x: torch.Tensor) -> torch.Tensor:  # type: ignore[override]
        ctx.propagation = propagation
        return torch.sparse.mm(propagation, x)

    @staticmethod
    def backward(ctx, grad: torch.Tensor):  # type: ignore[override]
        return None, torch.sparse.mm(ctx.propagation, grad.contiguous())


def propagate(propagation: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """P X for a dense, CSR or COO propagation matrix P (n, n) and features X (n, c).

    A CSR matrix is taken to be symmetric (:func:`to_torch_matrix` makes CSR tensors only of
    symmetric matrices, and both operators are symmetric): its gradient is one more CSR product.
    No gradient flows into P, which is a constant of the instance.
    """
    if propagation.layout == torch.sparse_csr:
        return _SymmetricSparseMM.apply(propagation, x)
    if propagation.is_sparse:
        return torch.sparse.mm(propagation, x)
    return propagation @ x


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
    Shapes: ``x`` (n, in_channels), ``propagation`` (n, n) dense, CSR (symmetric, see
    :func:`propagate`) or COO, output (n, out_channels). The product is associated as
    (P X) Theta when in_channels < out_channels (cheaper for the 3-column input) and as
    P (X Theta) otherwise; the result is the same.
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
            out = propagate(propagation, x) @ self.weight
        else:
            out = propagate(propagation, x @ self.weight)
        return out + self.bias if self.bias is not None else out

    def extra_repr(self) -> str:
        return f"{self.in_channels}, {self.out_channels}, bias={self.bias is not None}"
