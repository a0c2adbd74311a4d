"""Tests of the hand-fused on-line trainer (usnet_opt.gcn.fused) against autograd and torch's Adam."""

from __future__ import annotations

import copy
import warnings

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from usnet_opt.area import Area
from usnet_opt.errors import InvalidParameterError
from usnet_opt.gcn import fused
from usnet_opt.gcn.fused import BFLOAT16_MIN_ROWS, FusedTrainer, fused_training_supported, resolve_precision
from usnet_opt.gcn.loss import max_displacement_gradient, training_objective
from usnet_opt.gcn.model import GCN
from usnet_opt.gcn.online import prepare_propagation


def _case(points: np.ndarray, representation: str = "auto"):
    matrix, _ = prepare_propagation(points, representation=representation)
    return matrix, torch.from_numpy(points).float()


def _autograd_gradient(model: GCN, matrix: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    model.zero_grad()
    training_objective(model(x, matrix), x).total.backward()
    return torch.cat([p.grad.reshape(-1) for p in model.parameters()])


def _fused_gradient(model: GCN, matrix: torch.Tensor, x: torch.Tensor, **options) -> torch.Tensor:
    # One plain gradient step of size 1 moves the flat buffer by exactly minus the gradient.
    trainer = FusedTrainer(model, matrix, x, optimizer="sgd", learning_rate=1.0, **options)
    before = trainer.flat.clone()
    _, grad = max_displacement_gradient(trainer.forward(), x)
    trainer.step(grad)
    return before - trainer.flat


@settings(max_examples=12, deadline=None)
@given(layers=st.integers(1, 5), bias=st.booleans(), output=st.sampled_from(["box", "displacement"]),
       mapped=st.booleans(), seed=st.integers(0, 2**16))
def test_gradient_equals_autograd(split60, layers, bias, output, mapped, seed):
    area = Area((-200.0, 100.0, 0.0), (1800.0, 1300.0, 150.0)) if mapped else None
    model = GCN(width=12, layers=layers, bias=bias, output=output, area=area, displacement_scale=5.0, seed=seed)
    matrix, x = _case(split60)
    expected = _autograd_gradient(copy.deepcopy(model), matrix, x)
    got = _fused_gradient(model, matrix, x)
    torch.testing.assert_close(got, expected, rtol=2e-4, atol=1e-6 * float(expected.abs().max()))


def test_gradient_with_a_csr_matrix_equals_the_dense_one(split60):
    model = GCN(width=10, layers=4, seed=3)
    dense, x = _case(split60)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Sparse CSR tensor support is in beta state")
        csr = dense.to_sparse_csr()
    torch.testing.assert_close(_fused_gradient(copy.deepcopy(model), csr, x), _fused_gradient(model, dense, x),
                               rtol=1e-4, atol=1e-7)


def test_adam_steps_follow_torch_adam(split60):
    model = GCN(width=16, layers=4, seed=5)
    reference = copy.deepcopy(model)
    matrix, x = _case(split60)
    optimizer = torch.optim.Adam(reference.parameters(), lr=1e-3, fused=True)
    trainer = FusedTrainer(model, matrix, x, learning_rate=1e-3)
    for _ in range(3):
        optimizer.zero_grad()
        training_objective(reference(x, matrix), x).total.backward()
        optimizer.step()
        _, grad = max_displacement_gradient(trainer.forward(), x)
        trainer.step(grad)
    trainer.write_back()
    for mine, theirs in zip(model.parameters(), reference.parameters()):
        torch.testing.assert_close(mine, theirs, rtol=1e-4, atol=1e-6)
    # The model's own forward pass now gives the trainer's targets.
    torch.testing.assert_close(model(x, matrix), trainer.forward(), rtol=1e-5, atol=1e-4)


def test_write_back_hands_the_optimiser_state_over(split60):
    # Three fused steps, then two more through a torch Adam that received the state, equal five
    # fused steps: the moments and the step count travel with write_back.
    matrix, x = _case(split60)
    start = GCN(width=8, layers=3, seed=9)
    five = FusedTrainer(copy.deepcopy(start), matrix, x, learning_rate=1e-3)
    for _ in range(5):
        five.step(max_displacement_gradient(five.forward(), x)[1])
    model = copy.deepcopy(start)
    trainer = FusedTrainer(model, matrix, x, learning_rate=1e-3)
    for _ in range(3):
        trainer.step(max_displacement_gradient(trainer.forward(), x)[1])
    optimizer = torch.optim.Adam(model.parameters(), lr=5.0, fused=True)
    trainer.write_back(optimizer)
    assert optimizer.param_groups[0]["lr"] == 1e-3
    resumed = FusedTrainer(model, matrix, x, learning_rate=7.0, optimizer_state=optimizer)
    assert resumed.steps == 3 and resumed.learning_rate == 1e-3
    for _ in range(2):
        resumed.step(max_displacement_gradient(resumed.forward(), x)[1])
    torch.testing.assert_close(resumed.flat, five.flat, rtol=1e-5, atol=1e-7)


def test_bfloat16_hidden_products_stay_close_and_keep_float32_targets(split150):
    model = GCN(width=32, layers=6, seed=2)
    matrix, x = _case(split150)
    exact = FusedTrainer(copy.deepcopy(model), matrix, x, learning_rate=1e-3)
    low = FusedTrainer(model, matrix, x, learning_rate=1e-3, precision="bfloat16")
    targets, low_targets = exact.forward(), low.forward()
    assert low_targets.dtype == torch.float32
    # bfloat16 keeps 8 significant bits: about 0.4% per product.
    assert float((low_targets - targets).abs().max()) < 0.02 * float(targets.abs().max())
    assert not torch.equal(low_targets, targets)
    exact.step(max_displacement_gradient(targets, x)[1])
    low.step(max_displacement_gradient(low_targets, x)[1])
    cosine = torch.nn.functional.cosine_similarity(exact.gradient, low.gradient, dim=0)
    assert float(cosine) > 0.99


def test_unsupported_models_and_bad_calls_are_refused(split60):
    matrix, x = _case(split60)
    assert not fused_training_supported(GCN(width=8, layers=3, dropout=0.2), matrix, None)
    assert not fused_training_supported(GCN(width=8, layers=3), matrix.double(), None)
    model = GCN(width=8, layers=3)
    weighted = torch.optim.Adam(model.parameters(), weight_decay=0.1)
    assert not fused_training_supported(model, matrix, weighted)
    assert not fused_training_supported(model, matrix, torch.optim.Adam(list(model.parameters())[:2]))
    assert fused_training_supported(model, matrix, torch.optim.SGD(model.parameters(), lr=0.1))
    with pytest.raises(InvalidParameterError, match="dropout"):
        FusedTrainer(GCN(width=8, layers=3, dropout=0.2), matrix, x, learning_rate=1e-3)
    with pytest.raises(InvalidParameterError, match="precision"):
        FusedTrainer(model, matrix, x, learning_rate=1e-3, precision="float16")
    with pytest.raises(InvalidParameterError, match="optimizer"):
        FusedTrainer(model, matrix, x, learning_rate=1e-3, optimizer="rmsprop")
    trainer = FusedTrainer(model, matrix, x, learning_rate=1e-3)
    with pytest.raises(InvalidParameterError, match="forward pass first"):
        trainer.step(torch.zeros_like(x))
    trainer.forward()
    with pytest.raises(InvalidParameterError, match="grad_targets"):
        trainer.step(torch.zeros(3, 3))


def test_auto_precision_follows_the_size_and_the_cpu(monkeypatch):
    monkeypatch.setattr(fused, "cpu_has_bfloat16_products", lambda: True)
    assert resolve_precision("auto", BFLOAT16_MIN_ROWS) == "bfloat16"
    assert resolve_precision("auto", BFLOAT16_MIN_ROWS - 1) == "float32"
    monkeypatch.setattr(fused, "cpu_has_bfloat16_products", lambda: False)
    assert resolve_precision("auto", 10 * BFLOAT16_MIN_ROWS) == "float32"
    assert resolve_precision("bfloat16", 2) == "bfloat16"
    with pytest.raises(InvalidParameterError, match="precision"):
        resolve_precision("half", 100)
