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
    assert to_torch_matrix(sp).is_sparse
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
    monkeypatch.setattr(layers, "adjacency", lambda x, lm: sparse.csr_matrix(adjacency(x, lm)))
    sp = layers.kipf_welling_propagation(split60, dtype=torch.float64)
    torch.testing.assert_close(sp.to_dense(), dense)
