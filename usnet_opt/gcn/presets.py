"""GCN settings of CR-MGC: the fair default, the paper's printed settings and the authors' code.

Three presets (``gcn_settings(name)``; ``CRMGC(preset=name)``):

=====================  ======================  ======================  ===============================
setting                ``fair`` (the default)  ``paper``               ``reference-code``
=====================  ======================  ======================  ===============================
eta, epsilon           0.3, 1.0                0.3, 1.0 (Sec. V-B)     0.25, 0.99 (d_v = d_min +
                                                                       0.25 (d_max - d_min))
reading of eq. d_range swapped                 swapped                 swapped (the code's formula)
layers Q, width        8, 128                  8, 128                  8, 500
on-line optimiser      Adam, 1e-3              Adam, 1e-3              Adam, 1e-4; 1e-5 once the loss
                                                                       exceeds tau after step 50
on-line episodes M     200                     50 (Sec. V-C)           up to 1000; stops after 5
                                                                       steps above tau past step 50
meta episodes U0       400                     400                     500
meta update            as ``paper``            eqs. (support_set_      Adam step on support, Adam step
                                               update), (query_set_    on query, meta += change of the
                                               update): first-order    query step, lr 1e-3/1e-4/1e-5
=====================  ======================  ======================  ===============================

Why ``fair`` is the default. The paper's text and figures fix eta*, epsilon*, Q and M; it leaves
open the optimiser and its step, the width, the initialisation and the output map. Two of its
printed settings, read literally, make CR-MGC degenerate or idle, and a verdict on the paper must
not rest on them:

* eq. (d_range) as printed, d_v = eta d_min + (1 - eta) d_max with eta* = 0.3, makes the VRG nearly
  complete, every layer then averages the node features and the GCN sends every UAV to one point
  (J_s around 600 m). Sec. V-B's trends (k* drops as eta grows) hold only for the swapped reading
  d_v = (1 - eta) d_min + eta d_max, under which the authors' code is eta = 0.25, next to 0.3
  (claims ledger ``eta-reading``). All presets use the swapped reading; ``eta_reading="printed"``
  keeps the literal one as an option.
* eq. (update_rule) is a plain gradient step at alpha_meta = 0.01 (Table II); on raw metre inputs
  it never improved the initial output (6 of 6 seeded cases, 200 episodes; at 1e-3 neither, at
  1e-4 by 3-7%), while Adam at 1e-3 more than halved it.
  Adam at 1e-4 (the code's) needs about 1000 episodes; at 1e-3 it reaches the same quality in
  about 200 (``benchmarks/bench_crmgc.py --section presets``), and 3e-3 is unstable.

``fair`` keeps every setting the paper states except M: with the paper's M = 50 the network has
not converged from a random start (the meta initialisation is what the paper relies on, see
:mod:`usnet_opt.gcn.meta`), so ``fair`` trains 200 episodes. ``paper`` keeps M = 50.

Speed at the same quality (issue 30). ``fair`` also stops once its kept iterate is connected and
has not improved for 100 episodes (``patience``: late improvements after plateaus of 60-100
episodes are common, a patience of 60 lost 8 to 15 m of mean J_s), and multiplies its hidden
layers in bfloat16 from 100 UAVs on where the CPU does so in hardware (``precision="auto"``,
:mod:`usnet_opt.gcn.fused`); CR-MGC starts it from the shipped meta initialisation wherever that
applies (``CRMGC(meta_store="auto")``). Measured by ``benchmarks/bench_crmgc.py --section default``
on its 30 seeded one-off cases: a mean J_s of 322.3 m in 169.5 episodes on average, against
325.6 m in 200 before (random start, float32, no patience). With the meta start, 150 episodes
gave 325.9 m, hence M stays 200. ``paper`` and ``reference-code`` keep float32 and no patience.

Settings neither source fixes take the code's values in every preset: weights and biases uniform in
+-1/sqrt(fan_out), output 0.5 box (tanh + 1), dropout 0, tau = 1000.

The box and the area. ``box`` is the network's frame, the paper's area 1000 x 1000 x 100 m (the
code's ``config_width``, ``config_length``, ``config_height``), where meta-training draws its
topologies. ``area`` is the swarm's area, which the network's inputs and outputs are mapped onto
that frame from (:mod:`usnet_opt.area`); None, the default, derives it from the positions of each
plan (:meth:`GCNSettings.for_positions`): for a swarm inside the paper's area the map is the
identity and the plans are the published setting's.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any, Literal

from usnet_opt._validation import check_in_range, check_int, check_positive
from usnet_opt.area import PAPER_AREA_M, Area, check_area, swarm_area
from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.params import DEFAULT_ETA_READING, check_eta_reading

__all__ = ["DEFAULT_WIDTH", "REFERENCE_WIDTH", "GCNSettings", "GCN_PRESETS", "gcn_settings"]

#: Width of the hidden layers in the authors' code.
REFERENCE_WIDTH = 500
#: The width of the ``fair`` and ``paper`` presets (``benchmarks/bench_crmgc.py --section widths``
#: measures the trade-off; the paper does not give one).
DEFAULT_WIDTH = 128

Output = Literal["box", "displacement"]
Surrogate = Literal["mst", "algebraic"]


@dataclass(frozen=True)
class GCNSettings:
    """Every knob of the CR-MGC network, its on-line training and its meta-learning.

    Attributes
    ----------
    name : str
        Preset the settings came from.
    eta, epsilon : float
        VRG weight (eq. d_range) and step factor H = epsilon / ||A_v||_inf.
    eta_reading : {"printed", "swapped"}
        Reading of eq. (d_range) (:func:`usnet_opt.graph.virtual_distance`).
    width, layers : int
        Hidden width and number Q of graph-convolution layers.
    bias : bool
    dropout : float
        Probability of dropping a hidden unit between layers (0 disables).
    output : {"box", "displacement"}
        ``box``: 0.5 box (tanh(z) + 1), a position inside the box (the code's);
        ``displacement``: p + displacement_scale z.
    box : tuple of 3 floats
        The network's frame [0, box] (the paper's area): the ``box`` output covers it, and
        meta-training draws its topologies in it.
    area : None or ((3 floats), (3 floats))
        The swarm's area as corners (lower, upper), mapped onto the frame (:mod:`usnet_opt.area`;
        three side lengths are read as [0, sides]). None: derived from each plan's positions by
        :meth:`for_positions`; a network built straight from settings with None works in the
        frame itself.
    displacement_scale : float
        Metres per unit of the last layer for the ``displacement`` output (the hidden
        activations of a freshly initialised network are far below 1).
    tau : float
        Lagrange multiplier of the cluster term in the loss of Sec. III-B.
    optimizer : {"adam", "sgd"}
        On-line optimiser (eq. update_rule is a plain gradient step; its step size is not given).
    learning_rate : float
    episodes : int
        On-line training episodes M (the largest number when ``early_stop``).
    early_stop : bool
        The code's rule: after ``warmup_steps`` steps, a loss above ``tau`` drops the learning
        rate to ``lr_drop_to``; more than ``max_bad_steps`` such steps stop training.
    lr_drop_to : float or None
    warmup_steps, max_bad_steps : int
    patience : int or None
        Stop once the kept iterate is connected and has not improved for this many episodes
        (None: never).
    precision : {"auto", "float32", "bfloat16"}
        Precision of the hidden layers' products in on-line training
        (:mod:`usnet_opt.gcn.fused`); weights, optimiser, first and last layer stay float32.
        ``"auto"``: bfloat16 from :data:`usnet_opt.gcn.fused.BFLOAT16_MIN_ROWS` UAVs on CPUs that
        multiply bfloat16 in hardware, float32 otherwise.
    meta_episodes : int
        U0, support/query pairs per n.
    meta_update : {"gradient", "adam-delta"}
        ``gradient``: eqs. (support_set_update) and (query_set_update) as printed;
        ``adam-delta``: the code's Adam steps on a temporary copy, meta += query-step change.
    meta_learning_rate : float
        alpha_meta of the printed update (``gradient``).
    meta_lr_schedule : tuple of (first episode, learning rate)
        Adam learning rates of the code's temporary network (``adam-delta``).
    surrogate : {None, "mst", "algebraic"}
        Optional differentiable connectivity term (see ``usnet_opt.gcn.loss``).
    surrogate_weight : float
    """

    name: str = "fair"
    eta: float = 0.3
    epsilon: float = 1.0
    eta_reading: str = DEFAULT_ETA_READING
    width: int = DEFAULT_WIDTH
    layers: int = 8
    bias: bool = True
    dropout: float = 0.0
    output: Output = "box"
    box: tuple[float, float, float] = PAPER_AREA_M
    area: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    displacement_scale: float = 500.0
    tau: float = 1000.0
    optimizer: Literal["adam", "sgd"] = "adam"
    learning_rate: float = 1e-3
    episodes: int = 200
    early_stop: bool = False
    lr_drop_to: float | None = None
    warmup_steps: int = 50
    max_bad_steps: int = 4
    patience: int | None = None
    precision: Literal["auto", "float32", "bfloat16"] = "float32"
    meta_episodes: int = 400
    meta_update: Literal["gradient", "adam-delta"] = "gradient"
    meta_learning_rate: float = 1e-4
    meta_lr_schedule: tuple[tuple[int, float], ...] = field(default=((0, 1e-3), (100, 1e-4), (250, 1e-5)))
    surrogate: Surrogate | None = None
    surrogate_weight: float = 10.0

    def __post_init__(self) -> None:
        owner = "GCNSettings"
        check_in_range(self.eta, "eta", owner, 0.0, 1.0)
        check_eta_reading(self.eta_reading, owner)
        check_positive(self.epsilon, "epsilon", owner)
        check_int(self.width, "width", owner, minimum=1)
        check_int(self.layers, "layers", owner, minimum=1)
        check_in_range(self.dropout, "dropout", owner, 0.0, 1.0, high_open=True)
        check_positive(self.displacement_scale, "displacement_scale", owner)
        check_positive(self.tau, "tau", owner, allow_zero=True)
        check_positive(self.learning_rate, "learning_rate", owner)
        check_int(self.episodes, "episodes", owner, minimum=0)
        if self.patience is not None:
            check_int(self.patience, "patience", owner, minimum=1)
        check_int(self.meta_episodes, "meta_episodes", owner, minimum=1)
        check_positive(self.meta_learning_rate, "meta_learning_rate", owner)
        check_positive(self.surrogate_weight, "surrogate_weight", owner, allow_zero=True)
        choices = {
            "output": (self.output, ("box", "displacement")),
            "optimizer": (self.optimizer, ("adam", "sgd")),
            "meta_update": (self.meta_update, ("gradient", "adam-delta")),
            "surrogate": (self.surrogate, (None, "mst", "algebraic")),
            "precision": (self.precision, ("auto", "float32", "bfloat16")),
        }
        for key, (value, allowed) in choices.items():
            if value not in allowed:
                raise InvalidParameterError(parameter_message(key, owner, f"one of {list(allowed)}", value))
        if len(self.box) != 3 or any(float(b) <= 0 for b in self.box):
            raise InvalidParameterError(parameter_message("box", owner, "three positive lengths", self.box))
        # Stored as corners whatever form was given, so equal areas compare equal.
        object.__setattr__(self, "area", check_area(self.area, owner))

    def with_changes(self, **changes: Any) -> "GCNSettings":
        """Copy with some fields replaced (unknown names raise InvalidParameterError)."""
        unknown = sorted(set(changes) - set(asdict(self)))
        if unknown:
            raise InvalidParameterError(
                parameter_message("option", "GCNSettings.with_changes", f"one of {sorted(asdict(self))}", unknown[0])
            )
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready copy (tuples become lists)."""
        out = asdict(self)
        out["box"] = list(self.box)
        out["area"] = None if self.area is None else [list(corner) for corner in self.area]
        out["meta_lr_schedule"] = [list(item) for item in self.meta_lr_schedule]
        return out

    def output_area(self) -> Area | None:
        """The area the network maps onto its frame (None: the frame itself)."""
        return None if self.area is None else Area(*self.area)

    def for_positions(self, positions) -> "GCNSettings":
        """These settings with ``area`` fixed for one plan of ``positions`` (n, 3).

        An explicit ``area`` is kept; None becomes :func:`usnet_opt.area.swarm_area` of the
        positions (the paper's area for every swarm inside it).

        Examples
        --------
        >>> import numpy as np
        >>> GCNSettings().for_positions(np.array([[0.0, 0, 0], [2500, 10, 50]])).area
        ((0.0, 0.0, 0.0), (2500.0, 1000.0, 100.0))
        """
        if self.area is not None:
            return self
        derived = swarm_area(positions, owner="GCNSettings.for_positions")
        return replace(self, area=(derived.lower, derived.upper))

    def meta_lr_at(self, episode: int) -> float:
        """Learning rate of the ``adam-delta`` schedule at 0-based ``episode``."""
        rate = self.meta_lr_schedule[0][1]
        for start, value in self.meta_lr_schedule:
            if episode >= start:
                rate = value
        return rate


GCN_PRESETS: dict[str, GCNSettings] = {
    "fair": GCNSettings(patience=100, precision="auto"),
    "paper": GCNSettings(name="paper", episodes=50),
    "reference-code": GCNSettings(
        name="reference-code",
        eta=0.25,
        epsilon=0.99,
        width=REFERENCE_WIDTH,
        learning_rate=1e-4,
        episodes=1000,
        early_stop=True,
        lr_drop_to=1e-5,
        meta_episodes=500,
        meta_update="adam-delta",
    ),
}


def gcn_settings(preset: str = "fair", **overrides: Any) -> GCNSettings:
    """Settings of ``preset`` ("fair", "paper" or "reference-code") with keyword ``overrides``.

    Overrides whose value is None are ignored, so callers can pass optional options through.

    Examples
    --------
    >>> gcn_settings("reference-code").width
    500
    >>> gcn_settings("paper", episodes=10).episodes
    10
    >>> gcn_settings().name, gcn_settings().episodes
    ('fair', 200)
    """
    try:
        base = GCN_PRESETS[preset]
    except KeyError:
        raise InvalidParameterError(
            parameter_message("preset", "gcn_settings", f"one of {sorted(GCN_PRESETS)}", preset)
        ) from None
    changes = {key: value for key, value in overrides.items() if value is not None}
    return base.with_changes(**changes) if changes else base
