"""Randomized greedy merging of components: incumbents for problem P1 where local search stalls.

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
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.spatial.distance import pdist, squareform

from usnet_opt._validation import check_int, check_positive
from usnet_opt.errors import InvalidParameterError, parameter_message
from solvers.tree_search import ForestOracle, forest_components, improve_on_mst

__all__ = ["MergeOutcome", "randomized_merges"]


@dataclass
class MergeOutcome:
    """The best plan the constructions found below ``upper`` (None when none was), and counts."""

    objective: float | None
    positions: np.ndarray | None
    tree: list[tuple[int, int]] | None
    constructions: int
    abandoned: int
    improvements: list[tuple[float, float]]


def _construct(
    oracle: ForestOracle, pairs: list[tuple[int, int]], cap: float, rng: np.random.Generator, choices: int
) -> list[tuple[int, int]] | None:
    """One randomized construction: a spanning tree, or None when no merge below ``cap`` was left."""
    n = oracle.positions.shape[0]
    forced: tuple[tuple[int, int], ...] = ()
    labels, edges_of = forest_components(n, forced)

    # A merge's price only grows as its components grow (f is monotone), so a pair priced at or
    # above the cap is dropped for good, and after a merge only the pairs touching the merged
    # component are priced again.
    prices = {pair: value for pair in pairs if (value := oracle.merged_bound(edges_of, labels, pair)) < cap}
    while len(forced) < n - 1:
        if not prices:
            return None
        offers = sorted((value, pair) for pair, value in prices.items())
        _, pick = offers[int(rng.integers(min(choices, len(offers))))]
        forced = tuple(sorted(forced + (pick,)))
        labels, edges_of = forest_components(n, forced)
        merged = labels[pick[0]]
        kept = {}
        for pair, value in prices.items():
            a, b = labels[pair[0]], labels[pair[1]]
            if a == b:
                continue
            if a == merged or b == merged:
                value = oracle.merged_bound(edges_of, labels, pair)
                if value >= cap:
                    continue
            kept[pair] = value
        prices = kept
    return list(forced)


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
    seconds = check_positive(seconds, "seconds", owner)
    if patience is not None:
        patience = check_positive(patience, "patience", owner)
    if max_constructions is not None:
        max_constructions = check_int(max_constructions, "max_constructions", owner, minimum=1)
    seed = check_int(seed, "seed", owner, minimum=0)
    choices = check_int(choices, "choices", owner, minimum=1)
    if not isinstance(oracle, ForestOracle):
        raise InvalidParameterError(parameter_message("oracle", owner, "a ForestOracle", type(oracle).__name__))
    start = time.perf_counter()
    rng = np.random.default_rng(seed)
    positions = oracle.positions
    distance = squareform(pdist(positions))
    best, best_positions, best_tree = float(upper), None, None
    constructions = abandoned = 0
    improvements: list[tuple[float, float]] = []
    last_found = start
    pairs_for = math.nan
    while time.perf_counter() - start < seconds and not (should_stop is not None and should_stop()):
        if patience is not None and time.perf_counter() - last_found >= patience:
            break
        if max_constructions is not None and constructions >= max_constructions:
            break
        if best != pairs_for:
            # A link longer than R + 2 J_s needs a larger J_s: the pairs shrink as the incumbent falls.
            rows, cols = np.nonzero(np.triu(distance <= oracle.link_range + 2.0 * best, k=1))
            order = np.argsort(distance[rows, cols], kind="stable")
            pairs = [(int(rows[k]), int(cols[k])) for k in order]
            crossing = [(0.0, pair) for pair in pairs]
            pairs_for = best
        constructions += 1
        tree = _construct(oracle, pairs, best, rng, choices)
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
