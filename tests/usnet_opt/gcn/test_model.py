import numpy as np
import pytest
import torch

from usnet_opt.area import Area
from usnet_opt.errors import InvalidParameterError
from usnet_opt.gcn.layers import gco_propagation
from usnet_opt.gcn.model import GCN, build_model
from usnet_opt.gcn.presets import gcn_settings
from usnet_opt.graph import virtual_graph


@pytest.fixture
def inputs(split60):
    return torch.from_numpy(split60).float(), gco_propagation(virtual_graph(split60, 0.3))


def test_shapes_and_layer_count(inputs):
    x, p = inputs
    model = GCN(width=16, layers=4)
    assert len(model.layers) == 4
    assert [tuple(l.weight.shape) for l in model.layers] == [(3, 16), (16, 16), (16, 16), (16, 3)]
    assert model(x, p).shape == x.shape
    assert len(GCN(width=16, layers=1).layers) == 1


def test_box_output_stays_in_the_box(inputs):
    x, p = inputs
    out = GCN(width=8, layers=3, seed=1)(x * 50, p)  # large inputs saturate tanh
    box = torch.tensor([1000.0, 1000.0, 100.0])
    assert torch.all(out >= 0) and torch.all(out <= box)


def test_displacement_output_is_input_plus_scaled_last_layer(inputs):
    x, p = inputs
    model = GCN(width=8, layers=2, output="displacement", displacement_scale=10.0)
    with torch.no_grad():
        model.layers[-1].weight.zero_()
        model.layers[-1].bias.copy_(torch.tensor([[1.0, -2.0, 0.5]]))
    torch.testing.assert_close(model(x, p), x + 10.0 * torch.tensor([[1.0, -2.0, 0.5]]))


def test_last_layer_has_no_relu(inputs):
    x, p = inputs
    model = GCN(width=8, layers=2, output="displacement", displacement_scale=1.0)
    with torch.no_grad():
        model.layers[-1].weight.zero_()
        model.layers[-1].bias.fill_(-3.0)
    assert torch.allclose(model(x, p) - x, torch.full_like(x, -3.0))


def test_seeded_initialisation_and_dropout(inputs):
    x, p = inputs
    a, b = GCN(width=8, layers=3, seed=4, dropout=0.5), GCN(width=8, layers=3, seed=4, dropout=0.5)
    torch.testing.assert_close(a(x, p), b(x, p))  # same masks from the same seed
    c = GCN(width=8, layers=3, seed=5, dropout=0.5)
    assert not torch.allclose(a.layers[0].weight, c.layers[0].weight)
    a.eval()
    torch.testing.assert_close(a(x, p), a(x, p))


def test_build_model_follows_settings():
    model = build_model(gcn_settings(width=12, layers=3, bias=False, output="displacement"))
    assert model.width == 12 and model.n_layers == 3 and model.layers[0].bias is None
    assert model.output == "displacement"


def test_bad_options_raise():
    with pytest.raises(InvalidParameterError):
        GCN(output="sphere")
    with pytest.raises(InvalidParameterError):
        GCN(layers=0)
    with pytest.raises(InvalidParameterError):
        GCN(dropout=1.0)


def test_an_area_is_mapped_onto_the_frame(inputs):
    x, p = inputs
    big = Area((-500.0, 0.0, 0.0), (2500.0, 3000.0, 100.0))
    mapped, plain = GCN(width=8, layers=3, seed=2, area=big), GCN(width=8, layers=3, seed=2)
    lower, sides = torch.tensor(big.lower), torch.tensor(big.sides)
    # The network reads the swarm as if in the paper's area ...
    frame_x = (x * 3 - lower) * torch.tensor([1000.0, 1000.0, 100.0]) / sides
    # ... and writes the same point of the area that the plain network writes of the frame.
    expected = lower + plain(frame_x, p) / torch.tensor([1000.0, 1000.0, 100.0]) * sides
    torch.testing.assert_close(mapped(x * 3, p), expected, rtol=1e-5, atol=1e-3)
    out = GCN(width=8, layers=3, seed=1, area=big)(x * 50, p)  # saturated: on the area's faces
    assert torch.all(out >= lower) and torch.all(out <= lower + sides)


def test_the_frame_as_area_is_no_map_at_all(inputs):
    x, p = inputs
    model = GCN(width=8, layers=3, seed=2, area=Area((0.0, 0.0, 0.0), (1000.0, 1000.0, 100.0)))
    assert model.area is None
    assert torch.equal(model(x, p), GCN(width=8, layers=3, seed=2)(x, p))
    model.set_area(Area((0.0, 0.0, 0.0), (2000.0, 1000.0, 100.0)))
    assert model.area is not None and not torch.equal(model(x, p), GCN(width=8, layers=3, seed=2)(x, p))


def test_a_mapped_displacement_is_scaled_back_to_metres(inputs):
    x, p = inputs
    model = GCN(width=8, layers=2, output="displacement", displacement_scale=10.0,
                area=Area((0.0, 0.0, 0.0), (2000.0, 4000.0, 100.0)))
    with torch.no_grad():
        model.layers[-1].weight.zero_()
        model.layers[-1].bias.copy_(torch.tensor([[1.0, -2.0, 0.5]]))
    torch.testing.assert_close(model(x, p), x + 10.0 * torch.tensor([[2.0, -8.0, 0.5]]))


def test_build_model_maps_the_settings_area():
    assert build_model(gcn_settings(width=4, layers=2)).area is None
    model = build_model(gcn_settings(width=4, layers=2, area=(2250, 2250, 100)))
    assert model.area == Area((0.0, 0.0, 0.0), (2250.0, 2250.0, 100.0))
