"""MORPHICA: retraction, polarization and spreading of every component (the ``morphica`` method).

Source: lytxzt/morphica-swarm-repair at commit b151586, ``DIRA_Algorithm/MORPHICA.py`` (the same
file as ``controllers/MORPHICA.py`` of the later layout), called once per step by ``Swarm.py``
(algorithm mode 14, ``take_actions`` and its ``solve()`` loop), settings in ``Configurations.py``.
The repository does not hold the paper's text (``PROVENANCE.md``: ``Paper/sn-article.tex`` is not
released), so the reference here is the code, its docstrings and the README.

At every step at which the remaining UAVs are disconnected, each UAV computes, on the link graph
of the remaining UAVs (range R, 120 m in the benchmark), with anchor a (the area's centre):

R, retraction (every component k, every member, the largest component included)
    F_R = min(D_k, R) (a - c_k) / (D_k + 1e-4), with c_k the component's centroid and
    D_k = ||a - c_k||, weighted by w_R = clip(median_i ||a - p_i|| / (D_k + 1e-4), 0, 1)
    (the median over the component's members).
P, polarization (one "tip" or bearer UAV per component)
    The member closest to a (``multi-bearer``: the three closest) adds
    F_P = (|k| / N) min(r_i, R) (a - p_i) / r_i, r_i = ||a - p_i|| (nothing when r_i < 1e-4),
    with |k| the component's size and N the swarm's size before the damage (destroyed included).
S, spreading (the angular void)
    For a UAV with at least two linked neighbours: its contacts are the neighbours at distance
    d with clearance s = clip((R - d - m) / (R - m), 0, 1) > 1e-4, m = 20 m the contact margin
    (so only neighbours closer than R - m count). With at least two contacts, their azimuths
    atan2(dy, dx) are sorted and the largest gap G between consecutive ones (the wrap-around gap
    included) is found; with the gate g = clip((G - pi) / pi, 0, 1) >= 0.01 the UAV adds
    F_S = R g mean(s of its three closest contacts) (cos phi, sin phi, 0), phi the gap's middle.

The velocity is v_0 (F_R w_R + F_P + F_S) / ||F_R w_R + F_P + F_S|| (a sum shorter than 1e-4 is
flown as it is, times v_0, as the code does), so every UAV that has a force flies at full speed.
Every UAV stops as soon as the remaining UAVs are connected on their true positions (the oracle
stop of ``take_actions``, which returns zeros once connected, as the toolkit's simulator tells
the controller).

Settings (constructor options; the published values are the defaults)
---------------------------------------------------------------------
``contact_margin = 20`` m, ``gap_gate = 0.01``, ``clearance_neighbours = 3``; R is the link
model's range. ``ablation``: ``"full"`` (R + P + S), ``"no-S"``, ``"no-P"``, ``"no-R"`` (drop
that term), ``"vector-scout"`` (S replaced by R times the unit sum of the unit vectors from the
UAV's linked neighbours, for a UAV with at least two) and ``"multi-bearer"`` (three bearers per
component), as ``Configurations.py --ablation`` switches them.

The anchor a: ``area=(W, L, H)`` gives a = (W/2, L/2, H/2), the code's ``config_central_point``
(the benchmark's area is 2,250 x 2,250 x 100 m at N = 1,000:
``usnet_opt.sim.instance_sets.instance_set("morphica-n1000").area_m``); ``anchor=(x, y, z)``
gives the point itself; by default (neither given) a is the centre of the bounding box of the
swarm handed to :meth:`MORPHICA.reset` (the whole layout before the damage, destroyed UAVs
included), which for the benchmark's swarm is (1125.5, 1119.5, 50.5) against the area's
(1125, 1125, 50). ``anchor="centroid"`` uses the mean of that layout instead.

Non-ideal observation (the code's ``--position-noise``, ``--delay``, ``--packet-loss``; all off by
default): ``position_noise`` sigma in metres adds N(0, sigma^2) to every sensed coordinate at
every step, ``delay_steps`` tau senses the positions of tau steps before (the oldest kept until
tau steps have passed), ``packet_loss`` p drops each link of the sensed graph with probability p
at every step. The random draws come from the run's seeded generator (``Observation.rng``, which
the simulator seeds with its ``seed``), so the same seed gives the same run, and they are the
code's draws in the code's order: per step, N(0, sigma^2) of shape (N, 3) for all UAVs, then a
uniform (n, n) matrix over the remaining ones whose upper triangle drops the links below p. A run
seeded with the code's observation seed (seed index + 1725) therefore draws the code's stream.

Where the published code differs from its own description
---------------------------------------------------------
* The docstring of ``F_scout`` says the gap must exceed a half circle and that the rule has "no
  tunable parameters"; the code gates at (G - pi) / pi >= 0.01, i.e. G >= 1.01 pi, and has the
  20 m margin and the three clearance neighbours (the class docstring lists them).
* Spreading is planar: azimuths in x-y and a force with no z component, while retraction and
  polarization are 3-D (``config_dimension = 3``).
* Neighbours farther than R - m (100 m) count towards the "at least two neighbours" test but are
  not contacts: they are invisible to the angular void.
* The README speaks of "component-confined positional summaries" computed "without global
  information"; the anchor is one global point every UAV knows (the area's centre), and the
  polarization boost divides by the swarm's size before the damage, which no UAV of a component
  can count locally. The toolkit follows the code in all of these.
* The retraction weight w_R stays close to 1: the median distance to a differs from the
  centroid's only by the component's spread along the direction to a (at the first step of the
  first 5 benchmark cases at 50, 500 and 900 destroyed, w_R < 1 for 25-76% of the components but
  above 0.99 for at least 90% of them, smallest 0.83), so the "collective gradient
  renormalisation" of its docstring acts little; the unit normalisation makes the force
  magnitudes matter only relative to each other.

Reproduction of the published benchmark
---------------------------------------
Flown by :func:`usnet_opt.sim.simulator.simulate` with ``area`` set to the benchmark's area and a
horizon of 1,800 steps, the published step of a case is ``steps_to_connect - 1``: ``Swarm.solve()``
logs the 0-based index of the loop iteration after whose move the swarm was connected, while
``steps_to_connect`` counts the moves; a run that never reconnects is logged at 1,799. In this
convention the toolkit gives exactly the published step on each of the 50 cases at 500 destroyed
whose steps are published (full controller, ``no-P`` and ``no-S``), and the published RMST,
median and quartiles of every one of the 19 destroyed counts; seeded with the code's observation
seed (seed index + 1725), also the RMST, median and quartiles of the published non-ideal rows at
500 destroyed (delays of 1, 3 and 5 steps, noise of 2 and 10 m, 5% lost links)
(``benchmarks/bench_morphica.py``; its table is in ``benchmarks/RESULTS.md``).

Differences of this implementation: neighbours come from a KD-tree and components from
``scipy.sparse.csgraph`` instead of an N x N Gram matrix; distances are differences' norms, not
sqrt(|p|^2 + |q|^2 - 2 p.q) (which errs by about 1e-11 m at these coordinates). Tie-breaks
between equally close bearers or equally large gaps take the first in the sorted order (the code's
``np.argmax``; ``np.argpartition`` leaves bearer ties unspecified).

Information used: the positions of the UAVs of its own component (centroid, median distance to
the anchor, which member is the bearer; shared by broadcasting, exact also under the monitoring
mechanism, whose databases MORPHICA does not read), its linked neighbours' positions, the
anchor, and the swarm's size before the damage.

Examples
--------
>>> import numpy as np
>>> from usnet_opt.sim.simulator import simulate
>>> swarm = np.array([[0, 0, 50], [100, 0, 50], [200, 0, 50], [300, 0, 50], [400, 0, 50.0]])
>>> result = simulate(swarm, MORPHICA(), destroyed=[2], horizon=200)
>>> result.healed, result.steps_to_connect
(True, 40)
"""

from __future__ import annotations

from collections import deque
from typing import Any, ClassVar, Sequence

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

from usnet_opt._validation import as_positions, check_in_range, check_int, check_positive
from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import Controller, Observation

__all__ = [
    "MORPHICA",
    "ABLATIONS",
    "CONTACT_MARGIN_M",
    "GAP_GATE",
    "CLEARANCE_NEIGHBOURS",
    "FORCE_EPSILON",
    "morphica_directions",
]

#: The ablation switches of ``Configurations.py --ablation``.
ABLATIONS: tuple[str, ...] = ("full", "no-S", "no-P", "no-R", "vector-scout", "multi-bearer")
#: The published contact margin m [m]: contacts are neighbours closer than R - m.
CONTACT_MARGIN_M = 20.0
#: The published gate on (G - pi) / pi below which a UAV does not spread.
GAP_GATE = 0.01
#: The published number of closest contacts whose mean clearance scales the spreading force.
CLEARANCE_NEIGHBOURS = 3
#: The code's ``EPS``: distances, clearances and force lengths at or below it count as zero.
FORCE_EPSILON = 1e-4
_BEARERS = {"multi-bearer": 3}


def _segment_starts(sorted_keys: np.ndarray) -> np.ndarray:
    """Start index of each run of equal values in ``sorted_keys`` (non-empty)."""
    return np.flatnonzero(np.concatenate(([True], sorted_keys[1:] != sorted_keys[:-1])))


def _linked_pairs(positions: np.ndarray, link_model: LinkModel) -> tuple[np.ndarray, np.ndarray]:
    """The linked pairs (i < j) of ``positions`` and their distances (KD-tree candidates within
    the range, decided by the link model on the differences' norms)."""
    tree = cKDTree(positions)
    pairs = tree.query_pairs(link_model.range * (1.0 + 1e-9) + 1e-12, output_type="ndarray").reshape(-1, 2)
    distances = np.linalg.norm(positions[pairs[:, 0]] - positions[pairs[:, 1]], axis=1)
    linked = np.asarray(link_model.linked(distances), dtype=bool)
    return pairs[linked], distances[linked]


def _retraction(positions: np.ndarray, labels: np.ndarray, count: int, anchor: np.ndarray,
                reach: float) -> np.ndarray:
    """w_R F_R for every UAV: its component's centroid pulled towards the anchor."""
    sizes = np.bincount(labels, minlength=count).astype(float)
    # bincount sums each component's members in index order, as the code's np.mean does.
    sums = np.stack([np.bincount(labels, weights=positions[:, axis], minlength=count) for axis in range(3)], axis=1)
    towards = anchor[None, :] - sums / sizes[:, None]
    centroid_distance = np.linalg.norm(towards, axis=1)
    force = (np.minimum(centroid_distance, reach) / (centroid_distance + FORCE_EPSILON))[:, None] * towards
    member_distance = np.linalg.norm(anchor[None, :] - positions, axis=1)
    order = np.lexsort((member_distance, labels))
    starts = np.searchsorted(labels[order], np.arange(count))
    ranked = member_distance[order]
    median = 0.5 * (ranked[starts + (sizes.astype(int) - 1) // 2] + ranked[starts + sizes.astype(int) // 2])
    weight = np.clip(median / (centroid_distance + FORCE_EPSILON), 0.0, 1.0)
    return (weight[:, None] * force)[labels]


def _polarization(positions: np.ndarray, labels: np.ndarray, count: int, anchor: np.ndarray, reach: float,
                  n_total: int, bearers: int) -> np.ndarray:
    """F_P for every UAV: zero except for each component's ``bearers`` members closest to the anchor."""
    distance = np.linalg.norm(positions - anchor[None, :], axis=1)
    order = np.lexsort((distance, labels))
    starts = np.searchsorted(labels[order], np.arange(count))
    rank = np.empty(len(labels), dtype=int)
    rank[order] = np.arange(len(labels)) - starts[labels[order]]
    boost = np.bincount(labels, minlength=count)[labels] / float(n_total)
    chosen = (rank < bearers) & (distance >= FORCE_EPSILON)
    safe = np.where(chosen, distance, 1.0)
    scale = np.where(chosen, boost * np.minimum(distance, reach) / safe, 0.0)
    return scale[:, None] * (anchor[None, :] - positions)


def _angular_void(positions: np.ndarray, pairs: np.ndarray, distances: np.ndarray, reach: float, *,
                  contact_margin: float, gap_gate: float, clearance_neighbours: int) -> np.ndarray:
    """F_S for every UAV: a planar push towards the middle of the largest gap between contacts."""
    n = len(positions)
    force = np.zeros((n, 3))
    source = np.concatenate([pairs[:, 0], pairs[:, 1]])
    target = np.concatenate([pairs[:, 1], pairs[:, 0]])
    distance = np.concatenate([distances, distances])
    degree = np.bincount(source, minlength=n)
    clearance = np.clip((reach - distance - contact_margin) / (reach - contact_margin), 0.0, 1.0)
    contact = (clearance > FORCE_EPSILON) & (degree[source] >= 2)
    source, target, distance, clearance = source[contact], target[contact], distance[contact], clearance[contact]
    contacts = np.bincount(source, minlength=n)
    enough = contacts[source] >= 2
    source, target, distance, clearance = source[enough], target[enough], distance[enough], clearance[enough]
    if source.size == 0:
        return force
    offset = positions[target] - positions[source]
    azimuth = np.arctan2(offset[:, 1], offset[:, 0])

    order = np.lexsort((azimuth, source))
    owner, angle = source[order], azimuth[order]
    starts = _segment_starts(owner)
    lasts = np.concatenate((starts[1:], [len(owner)])) - 1
    # Element e's gap is to the next azimuth; the last one of a UAV holds the wrap-around gap, so
    # each UAV's gaps appear in the code's order (consecutive ones, then the wrap).
    gap = np.empty(len(angle))
    gap[:-1] = angle[1:] - angle[:-1]
    gap[lasts] = 2.0 * np.pi - (angle[lasts] - angle[starts])
    largest = np.maximum.reduceat(gap, starts)
    group = np.repeat(np.arange(len(starts)), lasts - starts + 1)
    first_largest = np.minimum.reduceat(np.where(gap == largest[group], np.arange(len(gap)), len(gap)), starts)
    gate = np.clip((largest - np.pi) / np.pi, 0.0, 1.0)
    middle = angle[first_largest] + 0.5 * largest
    wrapped = (first_largest == lasts) & (middle > np.pi)
    middle = np.where(wrapped, middle - 2.0 * np.pi, middle)

    # Mean clearance of the closest contacts (clearance falls with distance: the closest first).
    nearest = np.lexsort((distance, source))
    near_owner = source[nearest]
    near_rank = np.arange(len(near_owner)) - np.searchsorted(near_owner, near_owner)
    kept = near_rank < clearance_neighbours
    totals = np.bincount(near_owner[kept], weights=clearance[nearest][kept], minlength=n)
    mean_clearance = totals[owner[starts]] / np.minimum(contacts[owner[starts]], clearance_neighbours)

    pushing = gate >= gap_gate
    amplitude = reach * gate * mean_clearance
    uavs = owner[starts][pushing]
    force[uavs, 0] = amplitude[pushing] * np.cos(middle[pushing])
    force[uavs, 1] = amplitude[pushing] * np.sin(middle[pushing])
    return force


def _vector_scout(positions: np.ndarray, pairs: np.ndarray, distances: np.ndarray, reach: float) -> np.ndarray:
    """The ``vector-scout`` ablation: R times the unit sum of the unit vectors from the neighbours."""
    n = len(positions)
    useful = distances > FORCE_EPSILON
    pairs, distances = pairs[useful], distances[useful]
    away = (positions[pairs[:, 0]] - positions[pairs[:, 1]]) / distances[:, None]
    total = np.zeros((n, 3))
    np.add.at(total, pairs[:, 0], away)
    np.add.at(total, pairs[:, 1], -away)
    counts = np.bincount(pairs.ravel(), minlength=n)
    length = np.linalg.norm(total, axis=1)
    pushing = (counts >= 2) & (length >= FORCE_EPSILON)
    return np.where(pushing[:, None], reach * total / np.where(pushing, length, 1.0)[:, None], 0.0)


def morphica_directions(
    positions: np.ndarray,
    anchor: Sequence[float] | np.ndarray,
    *,
    n_total: int,
    link_model: LinkModel,
    ablation: str = "full",
    contact_margin: float = CONTACT_MARGIN_M,
    gap_gate: float = GAP_GATE,
    clearance_neighbours: int = CLEARANCE_NEIGHBOURS,
    packet_loss: float = 0.0,
    rng: np.random.Generator | None = None,
) -> np.ndarray:
    """MORPHICA's move of one step for the sensed ``positions`` of the remaining UAVs.

    Parameters
    ----------
    positions : array (n, 3)
        The remaining UAVs as sensed.
    anchor : 3 floats
        The point components retract towards (the area's centre in the code).
    n_total : int
        N, the swarm's size before the damage (the polarization boost's denominator).
    link_model : LinkModel
        Its range is R; it decides the sensed links.
    ablation : str
        One of :data:`ABLATIONS`.
    contact_margin, gap_gate, clearance_neighbours
        m, the gate and the number of closest contacts of the spreading term.
    packet_loss : float
        Probability that a sensed link is dropped (uses ``rng``).
    rng : numpy.random.Generator, optional
        Needed when ``packet_loss > 0``.

    Returns
    -------
    ndarray (n, 3)
        Unit directions (rows whose force sum is not longer than :data:`FORCE_EPSILON` as they
        are), to be multiplied by v_0.

    Examples
    --------
    >>> from usnet_opt.links import DistanceThreshold
    >>> line = np.array([[0.0, 0, 0], [100, 0, 0], [300, 0, 0]])
    >>> morphica_directions(line, [150, 0, 0], n_total=3, link_model=DistanceThreshold(120)).round(3).tolist()
    [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]
    """
    positions = np.asarray(positions, dtype=float)
    anchor = np.asarray(anchor, dtype=float)
    n = len(positions)
    if n == 0:
        return np.zeros((0, 3))
    reach = float(link_model.range)
    pairs, distances = _linked_pairs(positions, link_model)
    if packet_loss > 0.0:
        if rng is None:
            raise InvalidParameterError(parameter_message("rng", "morphica_directions", "a Generator when packet_loss > 0", rng))
        # The code draws an (n, n) uniform matrix and drops link (i, j), i < j, where its upper
        # triangle is below p: the same draw keeps a run seeded like theirs on their stream.
        kept = rng.random((n, n))[pairs[:, 0], pairs[:, 1]] >= packet_loss
        pairs, distances = pairs[kept], distances[kept]
    graph = sparse.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    count, labels = csgraph.connected_components(graph, directed=False)
    total = np.zeros((n, 3))
    if ablation != "no-R":
        total += _retraction(positions, labels, count, anchor, reach)
    if ablation != "no-P":
        total += _polarization(positions, labels, count, anchor, reach, n_total, _BEARERS.get(ablation, 1))
    if ablation == "vector-scout":
        total += _vector_scout(positions, pairs, distances, reach)
    elif ablation != "no-S":
        total += _angular_void(positions, pairs, distances, reach, contact_margin=contact_margin,
                               gap_gate=gap_gate, clearance_neighbours=clearance_neighbours)
    length = np.linalg.norm(total, axis=1)
    return np.where((length > FORCE_EPSILON)[:, None], total / np.where(length > FORCE_EPSILON, length, 1.0)[:, None], total)


def _point(value: Any, name: str) -> np.ndarray:
    try:
        point = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        point = np.zeros(0)
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        raise InvalidParameterError(parameter_message(name, "MORPHICA", "3 finite numbers", value))
    return point


class MORPHICA(Controller):
    """MORPHICA's retraction / polarization / spreading controller (see the module docstring).

    Parameters
    ----------
    anchor : None, "box-centre", "centroid" or 3 floats
        The point components retract towards. None (with no ``area``) is ``"box-centre"``: the
        centre of the bounding box of the layout given to :meth:`reset`.
    area : 3 floats, optional
        The area's sides (W, L, H) [m]; the anchor is its centre, as in the code. Not together
        with ``anchor``.
    ablation : str
        One of :data:`ABLATIONS` (``"full"`` by default).
    contact_margin : float
        m [m], at least 0 and below the link range (checked at the first step).
    gap_gate : float
        In [0, 1].
    clearance_neighbours : int
        At least 1.
    position_noise : float
        sigma [m] of the sensed positions' Gaussian error (0: exact).
    delay_steps : int
        Steps by which the sensed positions lag (0: current).
    packet_loss : float
        In [0, 1): probability that a sensed link is dropped at a step.

    Raises
    ------
    InvalidParameterError
        For an option outside its range, an unknown anchor or ablation, or both ``anchor`` and
        ``area``.
    """

    name: ClassVar[str] = "morphica"
    label = "MORPHICA"
    colour = "#1b9e77"
    display_order = 77
    information_used: ClassVar[str] = (
        "positions of the UAVs of its own component (centroid, median distance to the anchor, its "
        "closest member), its linked neighbours' positions, the anchor (the area's centre) and the "
        "swarm's size before the damage; true positions, or sensed with noise, delay or lost links"
    )

    def __init__(
        self,
        *,
        anchor: str | Sequence[float] | None = None,
        area: Sequence[float] | None = None,
        ablation: str = "full",
        contact_margin: float = CONTACT_MARGIN_M,
        gap_gate: float = GAP_GATE,
        clearance_neighbours: int = CLEARANCE_NEIGHBOURS,
        position_noise: float = 0.0,
        delay_steps: int = 0,
        packet_loss: float = 0.0,
    ) -> None:
        if area is not None and anchor is not None:
            raise InvalidParameterError(parameter_message(
                "anchor", "MORPHICA", "left out when 'area' is given (the anchor is the area's centre)", anchor))
        if area is not None:
            sides = _point(area, "area")
            if np.any(sides <= 0):
                raise InvalidParameterError(parameter_message("area", "MORPHICA", "3 side lengths > 0", area))
            self.area: np.ndarray | None = sides
            anchor = (0.5 * sides).tolist()
        else:
            self.area = None
        if anchor is None:
            anchor = "box-centre"
        if isinstance(anchor, str):
            if anchor not in ("box-centre", "centroid"):
                raise InvalidParameterError(parameter_message(
                    "anchor", "MORPHICA", "'box-centre', 'centroid' or 3 finite numbers", anchor))
            self.anchor: str | np.ndarray = anchor
        else:
            self.anchor = _point(anchor, "anchor")
        if ablation not in ABLATIONS:
            raise InvalidParameterError(parameter_message("ablation", "MORPHICA", f"one of {list(ABLATIONS)}", ablation))
        self.ablation = ablation
        self.contact_margin = check_positive(contact_margin, "contact_margin", "MORPHICA", allow_zero=True)
        self.gap_gate = check_in_range(gap_gate, "gap_gate", "MORPHICA", 0.0, 1.0)
        self.clearance_neighbours = check_int(clearance_neighbours, "clearance_neighbours", "MORPHICA", minimum=1)
        self.position_noise = check_positive(position_noise, "position_noise", "MORPHICA", allow_zero=True)
        self.delay_steps = check_int(delay_steps, "delay_steps", "MORPHICA", minimum=0)
        self.packet_loss = check_in_range(packet_loss, "packet_loss", "MORPHICA", 0.0, 1.0, high_open=True)
        self._anchor_point: np.ndarray | None = None
        self._history: deque[np.ndarray] = deque(maxlen=self.delay_steps + 1)
        self._steps = 0

    def describe(self) -> dict[str, Any]:
        anchor = self.anchor if isinstance(self.anchor, str) else self.anchor.tolist()
        return {"name": self.name, "kind": self.kind, "anchor": anchor,
                "area": None if self.area is None else self.area.tolist(), "ablation": self.ablation,
                "contact_margin": self.contact_margin, "gap_gate": self.gap_gate,
                "clearance_neighbours": self.clearance_neighbours, "position_noise": self.position_noise,
                "delay_steps": self.delay_steps, "packet_loss": self.packet_loss}

    def reset(self, initial_positions: np.ndarray, *, link_model: LinkModel, seed: int | None) -> None:
        initial = as_positions(initial_positions, "MORPHICA.reset", name="initial_positions", min_count=1)
        if isinstance(self.anchor, np.ndarray):
            self._anchor_point = self.anchor.copy()
        elif self.anchor == "centroid":
            self._anchor_point = initial.mean(axis=0)
        else:
            self._anchor_point = 0.5 * (initial.min(axis=0) + initial.max(axis=0))
        self._history = deque(maxlen=self.delay_steps + 1)
        self._steps = 0

    def run_info(self) -> dict[str, Any]:
        """The anchor flown to and the number of steps at which MORPHICA moved the swarm."""
        anchor = None if self._anchor_point is None else self._anchor_point.tolist()
        return {"anchor_m": anchor, "ablation": self.ablation, "steps_moved": self._steps}

    def _sensed(self, observation: Observation) -> np.ndarray:
        sensed = observation.positions
        if self.delay_steps:
            self._history.append(observation.positions.copy())
            sensed = self._history[0]
        if self.position_noise > 0.0:
            sensed = sensed + observation.rng.normal(0.0, self.position_noise, size=sensed.shape)
        return sensed

    def velocities(self, observation: Observation) -> np.ndarray:
        positions, alive = observation.positions, observation.alive
        velocity = np.zeros_like(positions)
        if observation.connected or not alive.any():
            return velocity
        if self._anchor_point is None:
            self.reset(positions, link_model=observation.link_model, seed=None)
        reach = float(observation.link_model.range)
        if self.contact_margin >= reach:
            raise InvalidParameterError(parameter_message(
                "contact_margin", "MORPHICA", f"below the link range {reach} m", self.contact_margin))
        remaining = np.flatnonzero(alive)
        sensed = self._sensed(observation)[remaining]
        directions = morphica_directions(
            sensed, self._anchor_point, n_total=positions.shape[0], link_model=observation.link_model,
            ablation=self.ablation, contact_margin=self.contact_margin, gap_gate=self.gap_gate,
            clearance_neighbours=self.clearance_neighbours, packet_loss=self.packet_loss, rng=observation.rng,
        )
        velocity[remaining] = directions * observation.speed
        self._steps += 1
        return velocity
