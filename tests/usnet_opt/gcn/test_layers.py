import numpy as np
import pytest
import torch
from scipy import sparse

from usnet_opt.gcn.layers import GraphConvolution, gco_propagation, kipf_welling_propagation, to_torch_matrix
from usnet_opt.gco import gco_step, iterate_to_connected, propagation_matrix
from usnet_opt.graph import adjacency, virtual_graph


def test_torch_gco_layer_agrees_with_numpy_gco(split60):
    graph = virtual_graph(split60, 0.3)
    numpy_next = gco_step(split60, propagation_matrix(graph, 1.0))
    layer = GraphConvolution(3, 3, bias=False, dtype=torch.float64)
    with torch.no_grad():
        layer.weight.copy_(torch.eye(3, dtype=torch.float64))
    torch_next = layer(torch.from_numpy(split60), gco_propagation(graph, 1.0, dtype=torch.float64)).detach().numpy()
    np.testing.assert_allclose(torch_next, numpy_next, rtol=0, atol=1e-6)
    # Several applications still agree (the same operator, composed).
    x_np, x_t = split60, torch.from_numpy(split60)
    matrix = gco_propagation(graph, 0.7, dtype=torch.float64)
    for _ in range(5):
        x_np = gco_step(x_np, propagation_matrix(graph, 0.7))
        x_t = layer(x_t, matrix)
    np.testing.assert_allclose(x_t.detach().numpy(), x_np, atol=1e-6)


def test_float32_propagation_close_to_numpy(split60):
    graph = virtual_graph(split60, 0.3)
    np.testing.assert_allclose(gco_propagation(graph).numpy(), propagation_matrix(graph, 1.0), atol=1e-6)


def test_sparse_and_dense_propagation_give_the_same_layer(split60):
    graph = virtual_graph(split60, 0.75)
    dense = propagation_matrix(graph, 0.99, representation="dense")
    sp = propagation_matrix(graph, 0.99, representation="sparse")
    layer = GraphConvolution(3, 5, dtype=torch.float64)
    x = torch.from_numpy(split60)
    out_dense = layer(x, to_torch_matrix(dense, dtype=torch.float64))
    out_sparse = layer(x, to_torch_matrix(sp, dtype=torch.float64))
    assert to_torch_matrix(sp).layout == torch.sparse_csr
    torch.testing.assert_close(out_dense, out_sparse, atol=1e-9, rtol=0)


@pytest.mark.parametrize("sizes", [(3, 16), (16, 3), (8, 8)])
def test_association_order_does_not_change_the_result(sizes):
    gen = torch.Generator().manual_seed(0)
    layer = GraphConvolution(*sizes, dtype=torch.float64)
    x = torch.rand(7, sizes[0], generator=gen, dtype=torch.float64)
    p = torch.rand(7, 7, generator=gen, dtype=torch.float64)
    expected = p @ x @ layer.weight + layer.bias
    torch.testing.assert_close(layer(x, p), expected)


def test_reset_parameters_is_seeded_and_bounded():
    a, b = GraphConvolution(3, 100), GraphConvolution(3, 100)
    a.reset_parameters(torch.Generator().manual_seed(5))
    b.reset_parameters(torch.Generator().manual_seed(5))
    torch.testing.assert_close(a.weight, b.weight)
    assert float(a.weight.detach().abs().max()) <= 1 / np.sqrt(100)
    assert float(a.bias.detach().abs().max()) <= 1 / np.sqrt(100)
    assert GraphConvolution(3, 4, bias=False).bias is None


def test_kipf_welling_matrix(split60):
    matrix = kipf_welling_propagation(split60, dtype=torch.float64).numpy()
    a = adjacency(split60).astype(float) + np.eye(len(split60))
    d = a.sum(axis=1)
    np.testing.assert_allclose(matrix, a / np.sqrt(np.outer(d, d)), atol=1e-12)
    np.testing.assert_allclose(matrix, matrix.T)
    eig = np.linalg.eigvalsh(matrix)
    assert eig.max() == pytest.approx(1.0) and eig.min() > -1.0
    # Block-diagonal for a split swarm: no entry between UAVs of different clusters.
    from usnet_opt.graph import cluster_labels

    _, labels = cluster_labels(split60)
    assert np.all(matrix[labels[:, None] != labels[None, :]] == 0)


def test_kipf_welling_sparse_path_matches_dense(split60, monkeypatch):
    import usnet_opt.gcn.layers as layers

    dense = kipf_welling_propagation(split60, dtype=torch.float64)
    monkeypatch.setattr(layers, "adjacency", lambda x, lm, **_: sparse.csr_matrix(adjacency(x, lm)))
    sp = layers.kipf_welling_propagation(split60, dtype=torch.float64)
    assert sp.layout == torch.sparse_csr
    torch.testing.assert_close(sp.to_dense(), dense)


def _random_swarm(seed: int, n: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(0.0, 1.0, size=(n, 3)) * np.array([600.0, 600.0, 100.0])


def _forward_and_gradient(propagation: torch.Tensor, x: np.ndarray):
    from usnet_opt.gcn.model import GCN

    model = GCN(width=6, layers=3, seed=3, dtype=torch.float64)
    inputs = torch.from_numpy(x).requires_grad_(True)
    out = model(inputs, propagation)
    (out * torch.linspace(-1.0, 1.0, out.numel(), dtype=torch.float64).reshape(out.shape)).sum().backward()
    return out.detach(), inputs.grad.detach(), [p.grad.detach().clone() for p in model.parameters()]


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("kind", ["gco", "kipf-welling"])
def test_sparse_propagation_equals_dense_forward_and_gradients(seed, kind):
    from usnet_opt.gcn.online import prepare_propagation

    x = _random_swarm(seed, 40 + 7 * seed)
    dense, _ = prepare_propagation(x, kind=kind, eta=0.3, dtype=torch.float64, representation="dense")
    sp, _ = prepare_propagation(x, kind=kind, eta=0.3, dtype=torch.float64, representation="sparse")
    assert dense.layout == torch.strided and sp.layout == torch.sparse_csr
    torch.testing.assert_close(sp.to_dense(), dense, atol=1e-14, rtol=0)
    out_d, grad_d, params_d = _forward_and_gradient(dense, x)
    out_s, grad_s, params_s = _forward_and_gradient(sp, x)
    torch.testing.assert_close(out_s, out_d, atol=1e-9, rtol=1e-9)
    torch.testing.assert_close(grad_s, grad_d, atol=1e-9, rtol=1e-7)
    for a, b in zip(params_s, params_d):
        torch.testing.assert_close(a, b, atol=1e-9, rtol=1e-7)


def test_a_non_symmetric_sparse_matrix_keeps_torch_s_own_gradient():
    matrix = sparse.csr_matrix(np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.5, 0.0, 1.0]]))
    p = to_torch_matrix(matrix, dtype=torch.float64)
    assert p.layout == torch.sparse_coo  # the symmetric CSR product would give P G, not P^T G
    x = torch.arange(6, dtype=torch.float64).reshape(3, 2).requires_grad_(True)
    from usnet_opt.gcn.layers import propagate

    propagate(p, x).sum().backward()
    expected = torch.from_numpy(matrix.toarray()).T @ torch.ones(3, 2, dtype=torch.float64)
    torch.testing.assert_close(x.grad, expected)


def test_representation_threshold_keeps_the_paper_sizes_dense():
    from usnet_opt.gcn.layers import SPARSE_PROPAGATION_MIN_N, use_sparse_propagation
    from usnet_opt.gcn.online import prepare_propagation

    x = _random_swarm(5, 200)
    for kind in ("gco", "kipf-welling"):
        assert prepare_propagation(x, kind=kind)[0].layout == torch.strided
    assert not use_sparse_propagation(SPARSE_PROPAGATION_MIN_N)
    assert use_sparse_propagation(SPARSE_PROPAGATION_MIN_N + 1)
    with pytest.raises(ValueError, match="'representation' parameter of gco_propagation"):
        gco_propagation(virtual_graph(x, 0.3), representation="csr")


def test_large_swarm_propagation_is_csr_without_dense_arrays():
    from usnet_opt.gcn.online import prepare_propagation

    x = _random_swarm(6, 800) * np.array([2.0, 2.0, 1.0])
    for kind in ("gco", "kipf-welling"):
        matrix, graph = prepare_propagation(x, kind=kind, representation="sparse")
        assert matrix.layout == torch.sparse_csr and matrix.shape == (800, 800)
        if graph is not None:
            assert sparse.issparse(graph.adjacency) and sparse.issparse(graph.laplacian)


def test_dense_vrg_is_multiplied_dense_and_sparse_link_graph_stays_csr(monkeypatch):
    from usnet_opt.gcn import layers
    from usnet_opt.gcn.online import prepare_propagation

    x = _random_swarm(6, 800) * np.array([2.0, 2.0, 1.0])
    csr, graph = prepare_propagation(x, representation="sparse")
    dense, _ = prepare_propagation(x)
    # The VRG at eta = 0.3 holds a large share of all pairs: the product form is dense, built
    # from the CSR arrays (the graph code's VRG stays sparse), with the CSR matrix's entries.
    assert sparse.issparse(graph.adjacency)
    assert csr.values().numel() > layers.DENSE_PRODUCT_MIN_SHARE * 800 * 800
    assert dense.layout == torch.strided
    torch.testing.assert_close(dense, csr.to_dense(), rtol=0, atol=0)
    assert prepare_propagation(x, kind="kipf-welling")[0].layout == torch.sparse_csr
    # Past the memory bound the CSR tensor is kept.
    monkeypatch.setattr(layers, "DENSE_PRODUCT_MAX_BYTES", 800 * 800 * 4 - 1)
    assert prepare_propagation(x)[0].layout == torch.sparse_csr
