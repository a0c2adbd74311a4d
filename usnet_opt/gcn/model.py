"""The GCN of CR-MGC (Fig. GCN): Q graph-convolution layers mapped to positions.

X^q = ReLU(P X^{q-1} Theta^q) for q < Q, the last layer without ReLU, then an output map:
``box`` (the authors' code): 0.5 box (tanh(z) + 1), a point inside the box;
``displacement``: p + z (the input position plus a learned offset).
Dropout between layers is optional and drawn from the model's seeded generator.

The network works in its frame, the box [0, box] (the paper's area). An ``area`` other than the
frame (:mod:`usnet_opt.area`) is mapped onto it: the inputs are (p - lower) box / sides, a box
output is lower + 0.5 sides (tanh(z) + 1) and a displacement output is scaled back by
sides / box, so the targets are metres of the area. When the area is the frame itself (None, or
a swarm inside the paper's area) no map is applied and the outputs are bit for bit those of the
unmapped network.
"""

from __future__ import annotations

from typing import Literal

import torch
from torch import nn

from usnet_opt._validation import check_in_range, check_int
from usnet_opt.area import PAPER_AREA_M, Area
from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.gcn.layers import GraphConvolution

__all__ = ["GCN", "build_model"]


class GCN(nn.Module):
    """Q stacked :class:`GraphConvolution` layers 3 -> width -> ... -> width -> 3.

    Parameters
    ----------
    width : int
        Hidden columns (the authors use 500).
    layers : int
        Q >= 1 (Q = 1 is a single 3 -> 3 layer).
    bias : bool
    dropout : float
        Drop probability between layers while training; 0 disables it.
    output : {"box", "displacement"}
    box : tuple of 3 floats
        The frame [0, box]: where the ``box`` output lies when no area is mapped onto it.
    area : Area, optional
        The swarm's area, mapped onto the frame (see the module docstring); None: the frame.
    displacement_scale : float
        Metres per output unit for the ``displacement`` output (p + scale z).
    seed : int or None
        Seeds the initialisation and the dropout masks (a private ``torch.Generator``).
    dtype : torch.dtype

    Notes
    -----
    ``forward(positions (n, 3), propagation (n, n)) -> targets (n, 3)``. Inputs are raw metres
    (not normalised), as in the authors' code.
    """

    def __init__(
        self,
        *,
        width: int = 500,
        layers: int = 8,
        bias: bool = True,
        dropout: float = 0.0,
        output: Literal["box", "displacement"] = "box",
        box: tuple[float, float, float] = PAPER_AREA_M,
        area: Area | None = None,
        displacement_scale: float = 500.0,
        seed: int | None = 0,
        dtype: torch.dtype = torch.float32,
    ) -> None:
        super().__init__()
        width = check_int(width, "width", "GCN", minimum=1)
        layers = check_int(layers, "layers", "GCN", minimum=1)
        self.dropout = check_in_range(dropout, "dropout", "GCN", 0.0, 1.0, high_open=True)
        if output not in ("box", "displacement"):
            raise InvalidParameterError(parameter_message("output", "GCN", "'box' or 'displacement'", output))
        self.output = output
        self.displacement_scale = float(displacement_scale)
        self.width, self.n_layers, self.use_bias = width, layers, bool(bias)
        sizes = [3] + [width] * (layers - 1) + [3]
        self.layers = nn.ModuleList(
            GraphConvolution(a, b, bias=bias, dtype=dtype) for a, b in zip(sizes[:-1], sizes[1:])
        )
        self.box = tuple(float(side) for side in box)
        self.register_buffer("half_box", 0.5 * torch.tensor(self.box, dtype=dtype), persistent=False)
        self.set_area(area)
        self.generator = torch.Generator()
        self.reset_parameters(seed)

    def set_area(self, area: Area | None) -> None:
        """Map ``area`` onto the frame from now on (None, or the frame itself: no map)."""
        self.area = None if area is None or area.is_frame(self.box) else area
        dtype = self.half_box.dtype
        lower = (0.0, 0.0, 0.0) if self.area is None else self.area.lower
        sides = self.box if self.area is None else self.area.sides
        # Not parameters: the map is part of the instance, not of the learned state.
        self.register_buffer("area_lower", torch.tensor(lower, dtype=dtype), persistent=False)
        self.register_buffer("half_area", 0.5 * torch.tensor(sides, dtype=dtype), persistent=False)
        self.register_buffer("frame_scale", torch.tensor(self.box, dtype=dtype) / torch.tensor(sides, dtype=dtype),
                             persistent=False)

    def reset_parameters(self, seed: int | None = 0) -> None:
        """Re-initialise every layer from ``seed`` (which also restarts the dropout stream)."""
        if seed is None:
            self.generator.seed()
        else:
            self.generator.manual_seed(int(seed))
        for layer in self.layers:
            layer.reset_parameters(self.generator)

    def forward(self, positions: torch.Tensor, propagation: torch.Tensor) -> torch.Tensor:
        x = self.input_map(positions)
        last = len(self.layers) - 1
        for q, layer in enumerate(self.layers):
            x = layer(x, propagation)
            if q < last:
                x = torch.relu(x)
                if self.training and self.dropout > 0:
                    keep = 1.0 - self.dropout
                    mask = torch.rand(x.shape, generator=self.generator, dtype=x.dtype) < keep
                    x = x * mask / keep
        return self.output_map(x, positions)

    def input_map(self, positions: torch.Tensor) -> torch.Tensor:
        """The first layer's input: ``positions`` (n, 3) in the frame (the area's map, if any).

        With :meth:`output_map`, the one place that defines how positions enter and leave the
        network; :mod:`usnet_opt.gcn.fused` trains through both, so a new map needs no change there.
        """
        return (positions - self.area_lower) * self.frame_scale if self.area is not None else positions

    def output_map(self, last: torch.Tensor, positions: torch.Tensor) -> torch.Tensor:
        """Targets (n, 3) in metres of the area from the last layer's output ``last`` (n, 3) and
        the input ``positions`` (differentiable in ``last``)."""
        mapped = self.area is not None
        if self.output == "box":
            if mapped:
                return self.area_lower + self.half_area * (torch.tanh(last) + 1.0)
            return self.half_box * (torch.tanh(last) + 1.0)
        if mapped:
            return positions + self.displacement_scale * last / self.frame_scale
        return positions + self.displacement_scale * last


def build_model(settings, *, seed: int | None = 0, dtype: torch.dtype = torch.float32) -> GCN:
    """A :class:`GCN` from :class:`usnet_opt.gcn.presets.GCNSettings` (its box, and its area when set)."""
    return GCN(
        width=settings.width,
        layers=settings.layers,
        bias=settings.bias,
        dropout=settings.dropout,
        output=settings.output,
        box=tuple(settings.box),
        area=settings.output_area(),
        displacement_scale=settings.displacement_scale,
        seed=seed,
        dtype=dtype,
    )
