import numpy as np
import pytest
import torch

from usnet_opt.errors import InvalidParameterError
from usnet_opt.gcn.loss import algebraic_surrogate, faithful_loss_value, mst_surrogate, restoration_loss
from usnet_opt.graph import number_of_clusters
from usnet_opt.links import DistanceThreshold


def test_faithful_value_matches_definition(split60):
    x = torch.from_numpy(split60).float()
    targets = x + torch.tensor([5.0, 0.0, 0.0])
    terms = restoration_loss(targets, x)
    clusters = number_of_clusters(split60 + [5.0, 0.0, 0.0])
    assert clusters > 1 and terms.clusters == clusters and not terms.connected
    assert terms.max_displacement == pytest.approx(5.0, abs=1e-3)
    assert terms.faithful == pytest.approx(1000 * (clusters - 1) + 5.0, abs=1e-3)
    assert float(terms.total) == pytest.approx(terms.faithful, rel=1e-6)
    assert faithful_loss_value(split60 + [5.0, 0, 0], split60, link_model=DistanceThreshold(120), tau=1000) == pytest.approx(
        terms.faithful, abs=1e-3
    )


def test_cluster_term_has_no_gradient(split60):
    x = torch.from_numpy(split60).float()
    targets = (x * 1.01).requires_grad_(True)
    total = restoration_loss(targets, x, tau=1000.0).total
    (grad_total,) = torch.autograd.grad(total, targets)
    (grad_disp,) = torch.autograd.grad(restoration_loss(targets, x, tau=0.0).total, targets)
    torch.testing.assert_close(grad_total, grad_disp)
    # Only the farthest-moved UAV carries gradient.
    assert int((grad_total.abs().sum(dim=1) > 0).sum()) == 1


def test_link_model_decides_the_clusters(split60):
    x = torch.from_numpy(split60).float()
    assert restoration_loss(x, x, link_model=DistanceThreshold(2000.0)).clusters == 1


def test_mst_surrogate_is_zero_iff_connected_within_margin(split60):
    x = torch.from_numpy(split60).double()
    assert float(mst_surrogate(x, 120.0)) > 0
    assert float(mst_surrogate(x * 0.01, 120.0)) == 0.0  # shrunk: every edge below 1.2 m x ...
    y = x.clone().requires_grad_(True)
    value = mst_surrogate(y, 120.0)
    (grad,) = torch.autograd.grad(value, y)
    assert grad.abs().sum() > 0
    # A small step against the gradient lowers the penalty.
    assert float(mst_surrogate(y.detach() - 1e-2 * grad, 120.0)) < float(value.detach())


def test_algebraic_surrogate_rewards_connection():
    two_groups = torch.tensor([[0.0, 0, 0], [50, 0, 0], [400, 0, 0], [450, 0, 0]], dtype=torch.float64)
    joined = torch.tensor([[0.0, 0, 0], [50, 0, 0], [100, 0, 0], [150, 0, 0]], dtype=torch.float64)
    split_value = float(algebraic_surrogate(two_groups, 120.0))
    assert split_value > 0.009  # lambda_2 of the soft graph is ~0
    assert float(algebraic_surrogate(joined, 120.0)) < split_value
    y = two_groups.clone().requires_grad_(True)
    (grad,) = torch.autograd.grad(algebraic_surrogate(y, 120.0), y)
    # The gradient pulls the two groups together (descent moves node 2 towards node 1).
    assert grad[2, 0] > 0 and grad[1, 0] < 0


@pytest.mark.parametrize("name", ["mst", "algebraic"])
def test_surrogate_adds_to_total(split60, name):
    x = torch.from_numpy(split60).float()
    terms = restoration_loss(x, x, surrogate=name, surrogate_weight=1.0)
    assert terms.surrogate > 0
    assert float(terms.total) > terms.faithful


def test_unknown_surrogate_raises(split60):
    x = torch.from_numpy(split60).float()
    with pytest.raises(InvalidParameterError, match="surrogate"):
        restoration_loss(x, x, surrogate="magic")


def test_max_displacement_gradient_equals_autograd(split60):
    from usnet_opt.gcn.loss import max_displacement_gradient, training_objective

    x = torch.from_numpy(split60).float()
    targets = (x * 1.01 + 3.0).requires_grad_(True)
    value, grad = max_displacement_gradient(targets.detach(), x)
    objective = training_objective(targets, x)
    (expected,) = torch.autograd.grad(objective.total, targets)
    assert value == pytest.approx(objective.max_displacement, rel=1e-7)
    torch.testing.assert_close(grad, expected)
    # Ties share the gradient as torch's max does.
    tied = torch.tensor([[3.0, 4.0, 0.0], [0.0, 0.0, 5.0], [1.0, 0.0, 0.0]], requires_grad=True)
    value, grad = max_displacement_gradient(tied.detach(), torch.zeros(3, 3))
    (expected,) = torch.autograd.grad(training_objective(tied, torch.zeros(3, 3)).total, tied)
    torch.testing.assert_close(grad, expected)
    assert value == pytest.approx(5.0) and float(grad[2].abs().sum()) == 0.0
