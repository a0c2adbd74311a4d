"""On-line training of the GCN with a hand-written backward pass and one flat parameter buffer.

CR-MGC's on-line part (Algorithm 2) repeats one small computation M times: the Q graph
convolutions X^q = ReLU(P X^{q-1} Theta^q + b^q) of Fig. GCN, the loss of Sec. III-B and one
optimiser step. Autograd records and replays that graph at every episode and the optimiser walks
2Q parameter tensors, fixed costs as large as the arithmetic at the paper's sizes. This module
computes the same forward pass, the gradient of the same objective and the same Adam (or plain
gradient) update without autograd on the layers:

forward   S^1 = (P X) Theta^1 + b^1                    X = ``GCN.input_map``: P X is a constant
          S^q = P (X^{q-1} Theta^q) + b^q,  X^q = ReLU(S^q)
          targets = ``GCN.output_map(S^Q, X)``
backward  G^Q = d objective / d S^Q                    autograd on the (n, 3) output map only
          for q = Q..2:  R = P G^q                     P is symmetric, so P^T G = P G
                         dTheta^q = X^{q-1 T} R,  db^q = sum over rows of G^q
                         G^{q-1} = (R Theta^{q T}) * 1[X^{q-1} > 0]
          dTheta^1 = (P X)^T G^1,  db^1 = sum over rows of G^1

The parameters live in one flat float32 buffer (views per layer), so an Adam step is torch's
fused Adam kernel over one tensor instead of a loop over 2Q tensors. The update is torch's Adam
(``torch.optim.Adam`` without weight decay or AMSGrad) or its plain gradient step, and
:meth:`FusedTrainer.write_back` leaves the model and a torch optimiser in the state that
autograd training would have left (up to floating-point rounding), so training can go on
either way.

Precision. ``"float32"`` does every product in float32. ``"bfloat16"`` does the products of the
hidden layers q = 2..Q-1 (where almost all of the arithmetic is) in bfloat16 with float32
accumulation, and keeps the weights, the optimiser, the first layer and the last layer in
float32, so the targets keep float32 resolution; on CPUs with bfloat16 dot products the hidden
products take about a third of their float32 time at n = 190 and a quarter at n = 1000.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Literal

import torch

from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.gcn.layers import propagate
from usnet_opt.gcn.model import GCN

__all__ = [
    "PRECISIONS",
    "BFLOAT16_MIN_ROWS",
    "FusedTrainer",
    "cpu_has_bfloat16_products",
    "fused_training_supported",
    "resolve_precision",
]

Precision = Literal["float32", "bfloat16"]
#: Precisions of the hidden layers' products; ``"auto"`` resolves to one (:func:`resolve_precision`).
PRECISIONS: tuple[str, ...] = ("float32", "bfloat16")
#: ``"auto"`` takes bfloat16 from this many UAVs on. Measured at width 128 on one thread (AMD EPYC
#: with AVX-512 BF16, busy machine): an episode at n = 50 takes 1.3 times its float32 time (the
#: casts cost more than the products save), at n = 110 0.8 times, at n = 190 0.65 times.
BFLOAT16_MIN_ROWS = 100


@lru_cache(maxsize=1)
def cpu_has_bfloat16_products() -> bool:
    """Whether the CPU multiplies bfloat16 in hardware (x86 AVX-512 BF16 or AMX; read from Linux's
    /proc/cpuinfo, False elsewhere): without it torch emulates the products, slower than float32."""
    try:
        text = Path("/proc/cpuinfo").read_text(errors="replace")
    except OSError:
        return False
    flags = next((line.split(":", 1)[1].split() for line in text.splitlines() if line.startswith("flags")), [])
    return "avx512_bf16" in flags or "amx_bf16" in flags


def resolve_precision(precision: str, rows: int) -> str:
    """The precision of the hidden products for ``rows`` UAVs: ``precision`` itself, or for
    ``"auto"`` bfloat16 from :data:`BFLOAT16_MIN_ROWS` UAVs on a CPU with bfloat16 products and
    float32 otherwise.

    Raises
    ------
    InvalidParameterError
        For a precision other than "auto", "float32" or "bfloat16".

    Examples
    --------
    >>> resolve_precision("float32", 1000), resolve_precision("auto", 10)
    ('float32', 'float32')
    """
    if precision not in (*PRECISIONS, "auto"):
        raise InvalidParameterError(parameter_message("precision", "resolve_precision", "'auto', 'float32' or 'bfloat16'", precision))
    if precision != "auto":
        return precision
    return "bfloat16" if rows >= BFLOAT16_MIN_ROWS and cpu_has_bfloat16_products() else "float32"


def fused_training_supported(model: GCN, propagation: torch.Tensor, optimizer: torch.optim.Optimizer | None) -> bool:
    """Whether :class:`FusedTrainer` computes exactly what autograd training of ``model`` would.

    It does for a :class:`~usnet_opt.gcn.model.GCN` without dropout (the dropout masks are drawn
    inside ``GCN.forward``), a float32 dense or CSR propagation matrix, and either no optimiser
    or a torch Adam (no weight decay, AMSGrad or maximisation) or plain SGD over exactly the
    model's parameters in one group.
    """
    if type(model).forward is not GCN.forward or model.dropout > 0:
        return False
    if propagation.dtype != torch.float32 or not (propagation.layout in (torch.strided, torch.sparse_csr)):
        return False
    parameters = list(model.parameters())
    if any(p.dtype != torch.float32 or p.device.type != "cpu" for p in parameters):
        return False
    if optimizer is None:
        return True
    if len(optimizer.param_groups) != 1:
        return False
    group = optimizer.param_groups[0]
    if [id(p) for p in group["params"]] != [id(p) for p in parameters]:
        return False
    if type(optimizer) is torch.optim.Adam:
        return not (group.get("weight_decay") or group.get("amsgrad") or group.get("maximize")) and not torch.is_tensor(group["lr"])
    if type(optimizer) is torch.optim.SGD:
        return not (group.get("momentum") or group.get("weight_decay") or group.get("nesterov") or group.get("maximize"))
    return False


class FusedTrainer:
    """Forward pass, hand-written backward pass and optimiser step of a GCN on one instance.

    Parameters
    ----------
    model : GCN
        The network; its parameters are copied into the trainer's flat buffer (the model is
        left untouched until :meth:`write_back`).
    propagation : tensor (n, n)
        The propagation matrix P (dense or symmetric CSR, float32), a constant of the instance.
    positions : tensor (n, 3)
        The input X, float32.
    optimizer : {"adam", "sgd"}
        The update rule.
    learning_rate : float
    betas, eps : Adam's coefficients (torch's defaults).
    precision : {"float32", "bfloat16"}
        Precision of the hidden layers' products (module docstring).
    optimizer_state : torch.optim.Optimizer, optional
        A torch optimiser over the model's parameters whose state (Adam's moments and step
        count) the trainer continues from.

    Examples
    --------
    >>> import numpy as np
    >>> from usnet_opt.gcn.online import prepare_propagation
    >>> x = np.array([[0.0, 0, 0], [100, 0, 0], [400, 0, 0]])
    >>> matrix, _ = prepare_propagation(x)
    >>> model = GCN(width=8, layers=3, seed=0)
    >>> trainer = FusedTrainer(model, matrix, torch.from_numpy(x).float(), learning_rate=1e-3)
    >>> targets = trainer.forward()
    >>> trainer.step(torch.ones_like(targets))  # d objective / d targets
    >>> trainer.steps
    1
    """

    def __init__(
        self,
        model: GCN,
        propagation: torch.Tensor,
        positions: torch.Tensor,
        *,
        optimizer: str = "adam",
        learning_rate: float,
        betas: tuple[float, float] = (0.9, 0.999),
        eps: float = 1e-8,
        precision: str = "float32",
        optimizer_state: torch.optim.Optimizer | None = None,
    ) -> None:
        if optimizer not in ("adam", "sgd"):
            raise InvalidParameterError(parameter_message("optimizer", "FusedTrainer", "'adam' or 'sgd'", optimizer))
        if precision not in PRECISIONS:
            raise InvalidParameterError(parameter_message("precision", "FusedTrainer", f"one of {list(PRECISIONS)}", precision))
        if not fused_training_supported(model, propagation, optimizer_state):
            raise InvalidParameterError(
                "FusedTrainer needs a GCN without dropout, a float32 dense or CSR propagation matrix and an Adam or "
                "SGD optimiser over the model's parameters. Got another combination instead."
            )
        self.model = model
        self.propagation = propagation
        self.positions = positions
        self.optimizer = optimizer
        self.learning_rate = float(learning_rate)
        self.betas = (float(betas[0]), float(betas[1]))
        self.eps = float(eps)
        self._parameters = list(model.parameters())
        with torch.no_grad():
            self.flat = torch.cat([p.detach().reshape(-1) for p in self._parameters])
        self.gradient = torch.zeros_like(self.flat)
        self.flat.grad = self.gradient
        self.weights, self.biases = self._layer_views(self.flat)
        self.weight_gradients, self.bias_gradients = self._layer_views(self.gradient)
        self.steps = 0
        # torch's own Adam on the one flat tensor: its fused CPU kernel makes one pass over the
        # buffer (0.06 ms per step at width 128 against 0.1 ms for the six vector operations).
        self._adam = (
            torch.optim.Adam([self.flat], lr=self.learning_rate, betas=self.betas, eps=self.eps, fused=True)
            if optimizer == "adam" else None
        )
        if optimizer_state is not None:
            self._load_optimizer_state(optimizer_state)
        # Hidden layers exist from three layers on; CSR products have no bfloat16 CPU kernel.
        dense = propagation.layout == torch.strided
        self._low = torch.bfloat16 if precision == "bfloat16" and model.n_layers > 2 and dense else None
        self._low_propagation = propagation.to(self._low) if self._low is not None else None
        #: The precision the hidden products run in ("float32" where bfloat16 does not apply).
        self.precision = "bfloat16" if self._low is not None else "float32"
        with torch.no_grad():
            self.propagated_input = propagate(propagation, model.input_map(positions))
        self._activations: list[torch.Tensor] = []
        self._last: torch.Tensor | None = None

    def _layer_views(self, buffer: torch.Tensor) -> tuple[list[torch.Tensor], list[torch.Tensor | None]]:
        weights, biases, offset = [], [], 0
        for layer in self.model.layers:
            size = layer.weight.numel()
            weights.append(buffer[offset:offset + size].view(layer.weight.shape))
            offset += size
            if layer.bias is not None:
                size = layer.bias.numel()
                biases.append(buffer[offset:offset + size].view(layer.bias.shape))
                offset += size
            else:
                biases.append(None)
        return weights, biases

    @property
    def learning_rate(self) -> float:
        """The step size of the next update (settable: the code's learning-rate drop)."""
        return self._rate

    @learning_rate.setter
    def learning_rate(self, rate: float) -> None:
        self._rate = float(rate)
        if getattr(self, "_adam", None) is not None:
            self._adam.param_groups[0]["lr"] = self._rate

    def _load_optimizer_state(self, optimizer: torch.optim.Optimizer) -> None:
        group = optimizer.param_groups[0]
        if self._adam is not None:
            self._adam.param_groups[0]["betas"] = (float(group["betas"][0]), float(group["betas"][1]))
            self._adam.param_groups[0]["eps"] = float(group["eps"])
        self.learning_rate = float(group["lr"])
        states = [optimizer.state.get(p, {}) for p in self._parameters]
        if self._adam is None or not all("exp_avg" in state for state in states):
            return
        self.steps = int(float(states[0]["step"]))
        self._adam.state[self.flat] = {
            "step": torch.tensor(float(self.steps), dtype=torch.float32),
            "exp_avg": torch.cat([state["exp_avg"].reshape(-1) for state in states]),
            "exp_avg_sq": torch.cat([state["exp_avg_sq"].reshape(-1) for state in states]),
        }

    # ------------------------------------------------------------------ forward
    @torch.no_grad()
    def _hidden(self) -> torch.Tensor:
        """S^Q, the last layer's output, keeping X^1..X^{Q-1} for the backward pass."""
        weights, biases, low = self.weights, self.biases, self._low
        activations: list[torch.Tensor] = []
        last = len(weights) - 1
        out = self._affine(self.propagated_input, weights[0], biases[0])
        for q in range(1, last + 1):
            hidden = out.relu_()
            if low is not None and q < last:
                hidden = hidden.to(low)
            activations.append(hidden)
            if q < last and low is not None:
                bias = biases[q].to(low) if biases[q] is not None else None
                out = self._propagate_affine(self._low_propagation, hidden @ weights[q].to(low), bias)
            else:
                source = hidden.float() if hidden.dtype != torch.float32 else hidden
                out = self._propagate_affine(self.propagation, source @ weights[q], biases[q])
        self._activations = activations
        return out

    @staticmethod
    def _affine(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None) -> torch.Tensor:
        return torch.addmm(bias, x, weight) if bias is not None else x @ weight

    @staticmethod
    def _propagate_affine(propagation: torch.Tensor, x: torch.Tensor, bias: torch.Tensor | None) -> torch.Tensor:
        if propagation.layout == torch.strided:
            return torch.addmm(bias, propagation, x) if bias is not None else propagation @ x
        out = torch.sparse.mm(propagation, x)
        return out + bias if bias is not None else out

    def forward(self) -> torch.Tensor:
        """The targets (n, 3) of the current parameters (no gradient attached).

        Returns
        -------
        tensor (n, 3)
            ``GCN.output_map`` of the last layer's output. Give :meth:`step` the gradient of the
            objective with respect to it.
        """
        self._last = self._hidden().requires_grad_(True)
        self._targets = self.model.output_map(self._last, self.positions)
        return self._targets.detach()

    # ------------------------------------------------------------------ backward and update
    def step(self, grad_targets: torch.Tensor) -> None:
        """One update from d objective / d targets (n, 3) of the last :meth:`forward`.

        The output map is differentiated by autograd; the layers by the hand-written pass.

        Raises
        ------
        InvalidParameterError
            When :meth:`forward` has not been called since the last step, or ``grad_targets``
            is not of the targets' shape.
        """
        if self._last is None:
            raise InvalidParameterError("FusedTrainer.step needs a forward pass first. Got none since the last step instead.")
        if tuple(grad_targets.shape) != tuple(self._targets.shape):
            raise InvalidParameterError(
                parameter_message("grad_targets", "FusedTrainer.step", f"shape {tuple(self._targets.shape)}",
                                  tuple(grad_targets.shape))
            )
        (grad,) = torch.autograd.grad(self._targets, self._last, grad_targets)
        self._last = self._targets = None
        with torch.no_grad():
            self._backward(grad)
            self._update()

    def _backward(self, grad: torch.Tensor) -> None:
        weights, activations = self.weights, self._activations
        for q in range(len(weights) - 1, 0, -1):
            hidden = activations[q - 1]
            if self.bias_gradients[q] is not None:
                torch.sum(grad, dim=0, keepdim=True, dtype=torch.float32, out=self.bias_gradients[q])
            low = grad.dtype != torch.float32
            spread = propagate(self._low_propagation if low else self.propagation, grad)
            if low:
                self.weight_gradients[q].copy_(hidden.t() @ spread)
                back = spread @ weights[q].to(grad.dtype).t()
            else:
                source = hidden.float() if hidden.dtype != torch.float32 else hidden
                torch.mm(source.t(), spread, out=self.weight_gradients[q])
                back = spread @ weights[q].t()
                if hidden.dtype != torch.float32:
                    back = back.to(hidden.dtype)
            # ReLU's derivative, one kernel (what autograd's ReLU backward calls).
            grad = torch.ops.aten.threshold_backward(back, hidden, 0)
        if self.bias_gradients[0] is not None:
            torch.sum(grad, dim=0, keepdim=True, dtype=torch.float32, out=self.bias_gradients[0])
        torch.mm(self.propagated_input.t(), grad.float() if grad.dtype != torch.float32 else grad,
                 out=self.weight_gradients[0])

    def _update(self) -> None:
        self.steps += 1
        if self._adam is None:
            self.flat.add_(self.gradient, alpha=-self.learning_rate)
            return
        self._adam.step()

    # ------------------------------------------------------------------ results
    def write_back(self, optimizer: torch.optim.Optimizer | None = None) -> None:
        """Copy the parameters into the model and, when given, the optimiser's state into
        ``optimizer`` (a torch optimiser over the model's parameters of this trainer's kind)."""
        with torch.no_grad():
            offset = 0
            for p in self._parameters:
                p.copy_(self.flat[offset:offset + p.numel()].view(p.shape))
                offset += p.numel()
        if optimizer is None:
            return
        for group in optimizer.param_groups:
            group["lr"] = self.learning_rate
        state = self._adam.state.get(self.flat) if self._adam is not None else None
        if not state:
            return
        offset = 0
        for p in self._parameters:
            size = p.numel()
            optimizer.state[p] = {
                "step": state["step"].clone(),
                "exp_avg": state["exp_avg"][offset:offset + size].view(p.shape).clone(),
                "exp_avg_sq": state["exp_avg_sq"][offset:offset + size].view(p.shape).clone(),
            }
            offset += size
