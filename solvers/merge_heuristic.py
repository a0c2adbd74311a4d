"""Randomized greedy merging of components, and ruins of a plan's tree: incumbents for problem P1.

A spanning tree is built by merging components one link at a time, as Kruskal's algorithm does,
but a link (i, j) between the components C and D is priced by the tree SOCP of the merged
component, f(F_C + F_D + (i, j)) (:class:`solvers.tree_search.ForestOracle`), not by its length:
the cost of a merge is the J_s that the merged group needs on its own. Each step picks one of the
``choices`` cheapest merges at random (a GRASP construction); merges priced at or above the
incumbent's J_s are never taken (every tree through them is worse), so a construction that runs
out of merges is abandoned. Each finished tree is planned at the shrunk range and re-planned on
the minimum spanning tree of its own plan while that helps.

Why. The tree-SOCP local search (:func:`solvers.tree_socp.improved_tree_socp`) swaps one link
at a time and stops in a local optimum; on the hard instances of ``benchmarks/bench_exact.py``
the optimum's tree differs from it in about half of its links (n = 30, seed 90: 13 of 29, the
local optimum 131.06 m against 118.51 m), and neither the tree search's completions nor SCIP's
rounds improved on it within 60 s. Measured there with a first version of this function (15 s
of constructions, choices 3, seed 0, without the re-planning on the MST): seed 90 131.06 ->
119.18 m, n = 20 seed 94 153.07 -> 150.52 m; on n = 30 seeds 28 and 29 nothing better than the
local optimum. Plain greedy merging (choices 1) was no better than the local search on any of
them. Inside :func:`solvers.misocp.solve_misocp` (where it runs when the tree search stalls), seed
90's better plans came after 0.5, 2.6 and 3.5 s (129.80, 123.39, 119.18 m).

Ruins (:func:`ruin_and_recreate`, a large-neighbourhood search). From the best plan, a few
links of its tree are removed and the forest left is merged again as above (merges priced at or
above the incumbent are never taken); the first better plan replaces it, and plans better by a
rounding error move the search along a plateau. Each step draws one ruin of :data:`RUINS`:
``binding`` removes links drawn with weight exp((d - d_max) / (0.02 d_max)), d the larger
displacement of the link's two UAVs in the plan (the UAVs that set J_s); ``random`` removes
links uniformly; ``spatial`` removes the links whose planned midpoints are closest to one UAV
drawn with the binding weights. Why: the merges build every tree from nothing, and the optimum
of the hard instances is a few links away from their best plan, a neighbourhood they rarely
sample. Measured (issue 12; seconds after 12 s of constructions, 3 s of patience, to the
proven optimum; 4 seeds; > 25: not within 25 s): n = 30 seed 90 from 119.179 m 0.4, > 25, 6.8,
10.2 (one ruin at a time: binding 11.4, 8.0; random > 25, 18.4; spatial 1.2, 1.2, 7.3, 2.0);
seed 28, where the constructions find nothing below the local search's 137.305 m, 0.3-0.8 s to
121.360; seed 29 (84.894 to 84.288 m; the two trees differ in 7 of 29 links) > 25, 6.7, 15.5,
5.6 (spatial: > 25 in all four); n = 20 seed 9 4.9, 1.8, 7.1, > 25 (146.979 to 144.661); n = 20
seed 11 0.4-2.5 s (172.7 to 166.638); the gap study's n = 50 (150 destroyed, seed 9) 0.2-1.9 s
(71.204 to 67.937), where the constructions found nothing better in 7 of them. No ruin alone
was fast on all; the mixture was.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from scipy.spatial import cKDTree

from usnet_opt._validation import check_int, check_positive
from usnet_opt.errors import InvalidParameterError, parameter_message
from solvers.tree_search import ForestOracle, forest_components, improve_on_mst

__all__ = ["MergeOutcome", "randomized_merges", "ruin_and_recreate", "RUINS", "LOCAL_REGION"]


@dataclass
class MergeOutcome:
    """The best plan the constructions found below ``upper`` (None when none was), and counts."""

    objective: float | None
    positions: np.ndarray | None
    tree: list[tuple[int, int]] | None
    constructions: int
    abandoned: int
    improvements: list[tuple[float, float]]


class _Components:
    """Union-find over the UAVs with the forced links of each component, for one construction.

    Each merge gives the merged component a new identity, so a price stamped with the two
    identities it was computed for is known to be current exactly while both are still roots.
    """

    def __init__(self, n: int, forced: tuple[tuple[int, int], ...]) -> None:
        labels, edges_of = forest_components(n, forced)
        self.parent = np.asarray(labels, dtype=int).copy()
        self.edges: dict[int, list[tuple[int, int]]] = {int(label): [] for label in np.unique(labels)}
        for label, edges in edges_of.items():
            self.edges[int(label)] = list(edges)
        self.next_label = int(labels.max()) + 1 if n else 0

    def root(self, uav: int) -> int:
        # The labels are flat after every merge (each UAV points at its component), so one lookup.
        return int(self.parent[uav])

    def merge(self, pair: tuple[int, int]) -> int:
        """Join the components of ``pair``'s ends with that link; the new component's label."""
        a, b = self.root(pair[0]), self.root(pair[1])
        label = self.next_label
        self.next_label += 1
        self.parent[(self.parent == a) | (self.parent == b)] = label
        self.edges[label] = self.edges.pop(a) + self.edges.pop(b) + [pair]
        return label


def _construct(
    oracle: ForestOracle,
    pairs: list[tuple[int, int]],
    keys: np.ndarray,
    cap: float,
    rng: np.random.Generator,
    choices: int,
    kept: list[tuple[int, int]] | None = None,
    deadline: float = math.inf,
) -> list[tuple[int, int]] | None:
    """One randomized construction from the forest ``kept`` (none: single UAVs): a spanning tree,
    or None when no merge below ``cap`` was left or the ``deadline`` (perf_counter) passed.

    Prices are computed lazily. A merge's price only grows as its components grow (f is
    monotone), and it is at least max(f(C), f(D), key), the pair's ``keys`` entry a lower bound
    on its price alone ((d - R) / 2 for two free UAVs d apart: they need d - R of motion between
    them; :func:`_pair_keys`). So every pair enters a heap with that key,
    and a pair's SOCP is solved only when it reaches the top with a key that is not its price
    for the current components; the ``choices`` cheapest current prices are then the top of
    the heap, and a pick among them is the pick of pricing every pair after every merge (up to
    ties). A pair priced at or above ``cap`` is dropped for good.
    """
    n = oracle.positions.shape[0]
    components = _Components(n, tuple(sorted(kept or ())))
    own = {label: oracle.bound(tuple(sorted(edges)))[0] if edges else 0.0 for label, edges in components.edges.items()}
    heap: list[tuple[float, tuple[int, int], tuple[int, int] | None]] = []
    for pair, gap in zip(pairs, np.asarray(keys, dtype=float).tolist()):
        a, b = components.root(pair[0]), components.root(pair[1])
        if a != b:
            key = max(gap, own[a], own[b])
            if key < cap:
                heap.append((key, pair, None))
    heapq.heapify(heap)
    merges = 0
    while merges < n - 1 - len(kept or ()):
        if time.perf_counter() >= deadline:
            return None
        offers: list[tuple[float, tuple[int, int], tuple[int, int]]] = []
        while heap and len(offers) < choices:
            key, pair, stamp = heapq.heappop(heap)
            a, b = components.root(pair[0]), components.root(pair[1])
            if a == b:
                continue
            if stamp == (a, b):
                offers.append((key, pair, stamp))
                continue
            edges = components.edges
            value = oracle.bound(tuple(sorted(edges[a] + edges[b] + [pair])))[0]
            if value < cap:
                heapq.heappush(heap, (value, pair, (a, b)))
        if not offers:
            return None
        pick = int(rng.integers(len(offers)))
        for index, offer in enumerate(offers):
            if index != pick:
                heapq.heappush(heap, offer)
        pair = offers[pick][1]
        label = components.merge(pair)
        own[label] = offers[pick][0]
        merges += 1
    return sorted(edge for edges in components.edges.values() for edge in edges)


def _candidate_pairs(
    positions: np.ndarray, link_range: float, upper: float
) -> tuple[list[tuple[int, int]], list[tuple[float, tuple[int, int]]]]:
    """The pairs a plan below ``upper`` may link, shortest first, and as ``improve_on_mst``'s (value, pair) list."""
    # A link longer than R + 2 J_s needs a larger J_s: the pairs shrink as the incumbent falls.
    found = cKDTree(positions).query_pairs((link_range + 2.0 * upper) * (1.0 + 1e-9), output_type="ndarray")
    found = np.sort(found.reshape(-1, 2), axis=1)
    lengths = np.linalg.norm(positions[found[:, 0]] - positions[found[:, 1]], axis=1)
    order = np.lexsort((found[:, 1], found[:, 0], lengths))
    pairs = [(int(i), int(j)) for i, j in found[order].tolist()]
    return pairs, [(0.0, pair) for pair in pairs]


def _pair_keys(oracle: ForestOracle, pairs: list[tuple[int, int]]) -> np.ndarray:
    """A lower bound on each pair's price alone: (d - R) / 2 between two free UAVs, ||p_i - a_j|| - R
    from a free UAV i to a held one j (i alone closes the gap), 0 or infinity between two held
    ones (linked at their anchors or never)."""
    if not pairs:
        return np.zeros(0)
    ends = np.asarray(pairs, dtype=int)
    if oracle.fixed is None:
        lengths = np.linalg.norm(oracle.positions[ends[:, 0]] - oracle.positions[ends[:, 1]], axis=1)
        return np.maximum((lengths - oracle.link_range) / 2.0, 0.0)
    held = oracle.fixed[ends]
    start = np.where(held[..., None], oracle.anchors[ends], oracle.positions[ends])
    gap = np.linalg.norm(start[:, 0] - start[:, 1], axis=1) - oracle.link_range
    free = (~held).sum(axis=1)
    keys = np.where(free == 2, gap / 2.0, np.where(free == 1, gap, np.where(gap <= oracle.plan_range - oracle.link_range,
                                                                              0.0, np.inf)))
    return np.maximum(keys, 0.0)


def _checked_budget(
    owner: str, oracle: Any, seconds: float, seed: int, choices: int, patience: float | None, limit: int | None,
    limit_name: str,
) -> tuple[float, int, int, float | None, int | None]:
    """The budget and choice parameters shared by the constructions and the ruins, checked."""
    if not isinstance(oracle, ForestOracle):
        raise InvalidParameterError(parameter_message("oracle", owner, "a ForestOracle", type(oracle).__name__))
    seconds = check_positive(seconds, "seconds", owner)
    if patience is not None:
        patience = check_positive(patience, "patience", owner)
    if limit is not None:
        limit = check_int(limit, limit_name, owner, minimum=1)
    return (seconds, check_int(seed, "seed", owner, minimum=0), check_int(choices, "choices", owner, minimum=1),
            patience, limit)


def _go_on(start: float, seconds: float, should_stop: Callable[[], bool] | None, patience: float | None,
           last_found: float, limit: int | None, count: int) -> bool:
    """Whether another step fits: time, ``should_stop``, patience and the step limit."""
    now = time.perf_counter()
    if now - start >= seconds or (should_stop is not None and should_stop()):
        return False
    if patience is not None and now - last_found >= patience:
        return False
    return limit is None or count < limit


def randomized_merges(
    oracle: ForestOracle,
    *,
    upper: float,
    seconds: float,
    seed: int = 0,
    choices: int = 3,
    patience: float | None = None,
    max_constructions: int | None = None,
    should_stop: Callable[[], bool] | None = None,
    on_improvement: Callable[[float, np.ndarray, list[tuple[int, int]]], None] | None = None,
) -> MergeOutcome:
    """Randomized greedy merges (module doc) for ``seconds``; the best plan below ``upper``.

    Parameters
    ----------
    oracle : ForestOracle
        The positions, the range R and the cache of tree SOCPs (shared with a tree search).
    upper : float
        The incumbent's J_s: only plans below it are kept, and merges at or above it pruned.
    seconds : float
        Time for constructions (checked between them).
    seed : int
        Seed of the random choices (the same seed and cache give the same constructions).
    choices : int
        Each step picks uniformly among this many cheapest merges (1: plain greedy).
    patience : float, optional
        Stop after this many seconds without a better plan (the better plans of the hard
        instances came within 0.2-5 s of each other).
    max_constructions : int, optional
        Stop after this many constructions (with it, the outcome depends on ``seed`` alone).
    should_stop : callable, optional
        Polled between constructions; True ends them.
    on_improvement : callable, optional
        Called with (J_s, positions, tree) of each better plan, as it is found.

    Returns
    -------
    MergeOutcome

    Examples
    --------
    >>> from solvers.tree_search import ForestOracle
    >>> points = np.array([[0, 0, 0], [200, 0, 0], [400, 0, 0.0]])
    >>> found = randomized_merges(ForestOracle(points, 120.0), upper=1000.0, seconds=0.5)
    >>> round(found.objective, 1)
    80.0
    """
    owner = "randomized_merges"
    upper = check_positive(upper, "upper", owner)
    seconds, seed, choices, patience, max_constructions = _checked_budget(
        owner, oracle, seconds, seed, choices, patience, max_constructions, "max_constructions")
    start = time.perf_counter()
    rng = np.random.default_rng(seed)
    positions = oracle.positions
    best, best_positions, best_tree = float(upper), None, None
    constructions = abandoned = 0
    improvements: list[tuple[float, float]] = []
    last_found = start
    pairs_for = math.nan
    while _go_on(start, seconds, should_stop, patience, last_found, max_constructions, constructions):
        if best != pairs_for:
            pairs, crossing = _candidate_pairs(positions, oracle.link_range, best)
            keys, pairs_for = _pair_keys(oracle, pairs), best
        constructions += 1
        tree = _construct(oracle, pairs, keys, best, rng, choices, deadline=start + seconds)
        if tree is None:
            abandoned += 1
            continue
        objective, targets, tree = improve_on_mst(oracle, positions, (), tree, crossing)
        if objective < best:
            best, best_positions, best_tree = objective, targets, tree
            last_found = time.perf_counter()
            improvements.append((time.perf_counter() - start, best))
            if on_improvement is not None:
                on_improvement(best, best_positions, best_tree)
    found = best if best_positions is not None else None
    return MergeOutcome(found, best_positions, best_tree, constructions, abandoned, improvements)


#: The ruins of :func:`ruin_and_recreate`, one drawn uniformly per step, with the range of the
#: number of links removed (capped at the tree's size).
RUINS = {"binding": (3, 8), "random": (4, 12), "spatial": (3, 12)}

# The temperature of the binding weights, as a share of the largest displacement: a UAV 2% less
# displaced than the most displaced one weighs e times less.
_BINDING_TEMPERATURE = 0.02


def _ruined(
    tree: list[tuple[int, int]], positions: np.ndarray, targets: np.ndarray, rng: np.random.Generator
) -> list[tuple[int, int]]:
    """The links of ``tree`` that one ruin keeps (:data:`RUINS`, module doc)."""
    kind = list(RUINS)[int(rng.integers(len(RUINS)))]
    low, high = RUINS[kind]
    count = min(int(rng.integers(low, high + 1)), len(tree))
    displacement = np.linalg.norm(targets - positions, axis=1)
    scale = _BINDING_TEMPERATURE * max(float(displacement.max()), 1e-12)
    weights = np.exp((displacement - displacement.max()) / scale)
    ends = np.asarray(tree, dtype=int).reshape(-1, 2)
    if kind == "binding":
        link_weights = np.maximum(weights[ends[:, 0]], weights[ends[:, 1]])
        dropped = rng.choice(len(tree), size=count, replace=False, p=link_weights / link_weights.sum())
    elif kind == "random":
        dropped = rng.choice(len(tree), size=count, replace=False)
    else:
        centre = targets[int(rng.choice(len(weights), p=weights / weights.sum()))]
        midpoints = 0.5 * (targets[ends[:, 0]] + targets[ends[:, 1]])
        dropped = np.argsort(np.linalg.norm(midpoints - centre, axis=1), kind="stable")[:count]
    gone = set(int(index) for index in dropped)
    return [link for index, link in enumerate(tree) if index not in gone]


def ruin_and_recreate(
    oracle: ForestOracle,
    *,
    objective: float,
    targets: np.ndarray,
    tree: list[tuple[int, int]],
    seconds: float,
    seed: int = 0,
    choices: int = 3,
    patience: float | None = None,
    max_iterations: int | None = None,
    should_stop: Callable[[], bool] | None = None,
    on_improvement: Callable[[float, np.ndarray, list[tuple[int, int]]], None] | None = None,
    region: int | None = None,
) -> MergeOutcome:
    """Large-neighbourhood search from a plan: ruin a few of its tree's links, merge again (module doc).

    Parameters
    ----------
    oracle : ForestOracle
        The positions, the range R and the cache of tree SOCPs.
    objective, targets, tree
        The plan to start from: its J_s, its positions and a spanning tree it satisfies.
    seconds : float
        Time for the steps (checked between them).
    seed : int
        Seed of the ruins and the merges' choices (the same seed and cache give the same steps).
    choices : int
        Each merge picks uniformly among this many cheapest merges.
    patience : float, optional
        Stop after this many seconds without a better plan. Plans better by a rounding error
        count: they move the search along a plateau of equal J_s, where the hard instances'
        better plans were found (n = 30 seed 90: 119.179 m for 5-8 s, then 118.510 m).
    max_iterations : int, optional
        Stop after this many steps (with it, the outcome depends on ``seed`` alone).
    should_stop : callable, optional
        Polled between steps; True ends them.
    on_improvement : callable, optional
        Called with (J_s, positions, tree) of each better plan, as it is found.
    region : int, optional
        Ruin one region of this many UAVs at a time, the rest of the plan held
        (:func:`_local_ruins`; >= 2); by default the whole tree's links are drawn from.

    Returns
    -------
    MergeOutcome
        ``constructions`` counts the steps, ``abandoned`` those that ran out of merges below
        the incumbent; ``objective`` is None when no plan better than ``objective`` was found.

    Examples
    --------
    >>> from solvers.tree_search import ForestOracle
    >>> points = np.array([[0, 0, 0], [200, 0, 0], [400, 0, 0], [200, 200, 0.0]])
    >>> oracle = ForestOracle(points, 120.0)
    >>> start = [(0, 3), (1, 3), (2, 3)]  # a star around the fourth UAV
    >>> value, planned = oracle.plan(start)
    >>> found = ruin_and_recreate(oracle, objective=value, targets=planned, tree=start, seconds=5.0,
    ...                           max_iterations=20)
    >>> found.objective < value, sorted(found.tree)
    (True, [(0, 1), (1, 2), (1, 3)])
    """
    owner = "ruin_and_recreate"
    objective = check_positive(objective, "objective", owner)
    seconds, seed, choices, patience, max_iterations = _checked_budget(
        owner, oracle, seconds, seed, choices, patience, max_iterations, "max_iterations")
    positions = oracle.positions
    n = positions.shape[0]
    targets = np.asarray(targets, dtype=float)
    if targets.shape != positions.shape or not np.all(np.isfinite(targets)):
        raise InvalidParameterError(parameter_message("targets", owner, f"a finite array of shape {positions.shape}",
                                                      f"shape {targets.shape}"))
    tree = [tuple(sorted((int(i), int(j)))) for i, j in tree]
    inside = all(0 <= i < j < n for i, j in tree)
    if not inside or len(tree) != n - 1 or np.unique(forest_components(n, tuple(sorted(tree)))[0]).size != 1:
        raise InvalidParameterError(parameter_message("tree", owner, f"a spanning tree of the {n} UAVs", tree))
    if region is not None:
        return _local_ruins(oracle, objective, targets, tree, seconds, seed, choices,
                            check_int(region, "region", owner, minimum=2), patience, max_iterations, should_stop,
                            on_improvement)
    start = time.perf_counter()
    rng = np.random.default_rng(seed)
    best, best_targets, best_tree = float(objective), targets, tree
    steps = abandoned = 0
    improvements: list[tuple[float, float]] = []
    last_found = start
    pairs_for = math.nan
    while _go_on(start, seconds, should_stop, patience, last_found, max_iterations, steps):
        if best != pairs_for:
            pairs, crossing = _candidate_pairs(positions, oracle.link_range, best)
            keys, pairs_for = _pair_keys(oracle, pairs), best
        steps += 1
        candidate = _construct(oracle, pairs, keys, best, rng, choices,
                               _ruined(best_tree, positions, best_targets, rng),
                               deadline=start + seconds)
        if candidate is None:
            abandoned += 1
            continue
        value, planned, candidate = improve_on_mst(oracle, positions, (), candidate, crossing)
        if value < best:
            last_found = time.perf_counter()
            best, best_targets, best_tree = value, planned, candidate
            improvements.append((time.perf_counter() - start, best))
            if on_improvement is not None:
                on_improvement(best, best_targets, best_tree)
    if not improvements:
        return MergeOutcome(None, None, None, steps, abandoned, improvements)
    return MergeOutcome(best, best_targets, best_tree, steps, abandoned, improvements)


#: UAVs in one region of the local ruins (:func:`ruin_and_recreate` with ``region``) (the nearest ones, at the plan, to a UAV drawn with
#: the binding weights): its SOCPs stay this small at any swarm size.
LOCAL_REGION = 48


def _region_pairs(oracle: ForestOracle, region: np.ndarray, upper: float) -> list[tuple[int, int]]:
    """The pairs a region's construction may use, shortest first: from a region UAV to any UAV whose
    start (its position if free, its anchor if held) is within R + 2 ``upper``, and between two
    held UAVs near the region already within the plan's range of each other at their anchors."""
    start = np.where(oracle.fixed[:, None], oracle.anchors, oracle.positions)
    reach = oracle.link_range + 2.0 * upper
    near = cKDTree(start).query_ball_point(oracle.positions[region], reach * (1.0 + 1e-9))
    found = {(min(i, j), max(i, j)) for i, js in zip(region.tolist(), near) for j in js if i != j}
    # Held UAVs linked at their anchors join their parts of the plan at no cost; only those near
    # the region can matter to its merges.
    held = np.flatnonzero(oracle.fixed)
    close = held[np.linalg.norm(start[held] - start[region].mean(axis=0), axis=1) <= 2.0 * reach]
    if close.size > 1:
        for i, j in cKDTree(start[close]).query_pairs(oracle.plan_range, output_type="ndarray").tolist():
            found.add((min(int(close[i]), int(close[j])), max(int(close[i]), int(close[j]))))
    ends = np.array(sorted(found), dtype=int).reshape(-1, 2)
    order = np.lexsort((ends[:, 1], ends[:, 0], np.linalg.norm(start[ends[:, 0]] - start[ends[:, 1]], axis=1)))
    return [(int(i), int(j)) for i, j in ends[order].tolist()]


def _local_ruins(
    oracle: ForestOracle,
    objective: float,
    targets: np.ndarray,
    tree: list[tuple[int, int]],
    seconds: float,
    seed: int,
    choices: int,
    region: int,
    patience: float | None,
    max_iterations: int | None,
    should_stop: Callable[[], bool] | None,
    on_improvement: Callable[[float, np.ndarray, list[tuple[int, int]]], None] | None,
) -> MergeOutcome:
    """Ruins of one region of a plan at a time, the rest of the plan held: incumbents at hundreds of UAVs.

    Each step draws a UAV with the binding weights of the ruins (a UAV 2% less displaced than the
    most displaced weighs e times less), frees the ``region`` UAVs nearest to it at the plan,
    removes the links between them nearest to it (as many as the ``spatial`` ruin of
    :data:`RUINS` removes) and merges the forest again as :func:`ruin_and_recreate` does, with
    every other UAV held at its planned position (an anchored
    :class:`solvers.tree_search.ForestOracle`: the SOCPs have the region's UAVs as their only
    variables, whatever the swarm's size). The new region plan replaces the old one
    when the largest displacement inside the region falls; J_s falls once every region that
    holds a most displaced UAV has, and each such plan is then re-planned on its whole tree with
    every UAV free (which never makes it worse) and reported.

    Why. The ruins of the whole tree solve SOCPs over every UAV of the components they merge, a
    second and more per step at 1,000 UAVs. Measured (issue 29, seed 0, from the improved
    tree-SOCP plan, one core's process time, the machine shared): the 90%-destroyed swarm of
    10,000 UAVs (1,000 left, 224 m apart) 253.0 -> 190.1 m in 20 s (the cut bound is 180.2 m);
    of 2,000 UAVs (200 left) 244.9 -> 185.0 m in 9.5 s (the merges and the whole tree's ruins:
    183.5 m after 41 s); 900 of the N = 1,000 benchmark destroyed, case 1 (100 left), 164.5 m in
    12 s against 169.0 m for the whole tree's ruins. With 50 left (950 destroyed, case 0), where
    a region is nearly the whole swarm, the whole tree's ruins are better (296.7 against 340.9 m
    in 11 s), so the exact solve uses these from 2 regions' worth of UAVs up.

    The arguments are those of :func:`ruin_and_recreate`, checked there; ``region`` UAVs are freed
    per step. ``constructions`` counts the steps, ``abandoned`` those whose merges ran out below the
    region's largest displacement.
    """
    positions = oracle.positions
    n = positions.shape[0]
    start = time.perf_counter()
    deadline = start + seconds
    rng = np.random.default_rng(seed)
    best, best_targets, best_tree = float(objective), targets.copy(), tree
    steps = abandoned = 0
    improvements: list[tuple[float, float]] = []
    last_found = start
    size = min(region, n)
    while _go_on(start, seconds, should_stop, patience, last_found, max_iterations, steps):
        steps += 1
        displacement = np.linalg.norm(best_targets - positions, axis=1)
        weights = np.exp((displacement - displacement.max()) / (_BINDING_TEMPERATURE * max(float(displacement.max()), 1e-12)))
        centre = int(rng.choice(n, p=weights / weights.sum()))
        members = np.sort(cKDTree(best_targets).query(best_targets[centre], k=size)[1].reshape(-1))
        inside = np.zeros(n, dtype=bool)
        inside[members] = True
        ceiling = float(displacement[members].max())
        local = ForestOracle(positions, oracle.link_range, anchors=best_targets, fixed=~inside)
        # The spatial ruin inside the region: the links nearest to the drawn UAV whose both ends
        # are free go; the region's other links stay as constraints of its SOCPs.
        ends = np.asarray(best_tree, dtype=int)
        within = np.flatnonzero(inside[ends[:, 0]] & inside[ends[:, 1]])
        low, high = RUINS["spatial"]
        midpoints = 0.5 * (best_targets[ends[within, 0]] + best_targets[ends[within, 1]])
        count = min(int(rng.integers(low, high + 1)), within.size)
        gone = set(within[np.argsort(np.linalg.norm(midpoints - best_targets[centre], axis=1), kind="stable")[:count]].tolist())
        kept = [link for index, link in enumerate(best_tree) if index not in gone]
        pairs = _region_pairs(local, members, ceiling)
        candidate = _construct(local, pairs, _pair_keys(local, pairs), ceiling, rng, choices, kept, deadline=deadline)
        if candidate is None:
            abandoned += 1
            continue
        _, planned = local.plan(candidate)
        if float(np.linalg.norm(planned[members] - positions[members], axis=1).max()) >= ceiling * (1.0 - 1e-9):
            continue
        value = float(np.linalg.norm(planned - positions, axis=1).max())
        if value > best:
            # Another region holds the largest displacement, and this plan would raise it by a
            # rounding error: the plan returned must be the plan whose J_s is reported.
            continue
        best_targets, best_tree = planned, candidate
        if value >= best * (1.0 - 1e-9):
            # A move along the plateau (another region still holds the largest displacement); a
            # rounding error's gain is recorded, so the reported J_s stays the held plan's.
            if value < best:
                best = value
                improvements.append((time.perf_counter() - start, best))
            continue
        # Every UAV free on the new tree: the held plan is one of its solutions, so no worse.
        whole, replanned = oracle.plan(candidate)
        if whole < value:
            value, best_targets = whole, replanned
        best = value
        last_found = time.perf_counter()
        improvements.append((last_found - start, best))
        if on_improvement is not None:
            on_improvement(best, best_targets, best_tree)
    if not improvements:
        return MergeOutcome(None, None, None, steps, abandoned, improvements)
    return MergeOutcome(best, best_targets, best_tree, steps, abandoned, improvements)
