"""Branch and bound over spanning trees for problem P1, with the fixed-topology SOCP as its oracle.

P1 (eq. optimization_single) with the links "distance <= R" is min over spanning trees T of the
remaining UAVs of f(T), where f(E) is the optimum of the SOCP of :mod:`solvers.tree_socp` with
the links E::

    f(E) = min t  s.t.  ||x_i - p_i|| <= t (all i),  ||x_i - x_j|| <= R ((i, j) in E).

f only grows when links are added, and it splits over the connected components of E (the
components do not share variables), so f(E) = max over components of f(component).

Search. A node forces a forest F (links every completion must contain) and excludes a set X of
pairs. Each allowed pair e (not excluded, not inside a component, at most R + 2U long, U the
incumbent's J_s: a longer link needs J_s > U) joining the components C and D of F gets the
merged bound w(e) = f(F_C + F_D + e), a lower bound on f(T) for every tree T of the node that
contains e (monotonicity). Every such T satisfies:

* f(T) >= f(F);
* its links outside F join all components, so they contain a spanning tree of the component
  graph, and f(T) >= the largest w on that tree >= the bottleneck (largest weight) of a minimum
  spanning tree of the component graph under w (the cut bound of :mod:`solvers.bounds`, on
  components and with SOCP weights).

The node's bound is the largest of these and of its parent's bound.

Propagation, repeated until nothing changes: a pair whose merged bound reaches the target
U / (1 + gap) is dropped (its trees cannot improve on U by more than the gap; their bound is
kept for the final certificate), and a pair that is the only one left between two parts of the
component graph (a bridge) is in every remaining tree, so it is forced.

Branching is on a cut of the component graph that every tree must cross: the bottleneck cut
(both sides of the minimum spanning tree's heaviest link) or the cut around one component. With
the allowed pairs e_1, e_2, ... across it in increasing order of w, child k forces e_k and
excludes e_1 .. e_{k-1}; the children partition the trees of the node (each tree has a first
e_k across the cut), so nothing is lost or counted twice. Of the cuts whose smallest w reaches
the bottleneck (only they can raise the bound), the one with the fewest children that keep the
node's bound, then the fewest children at all, is taken.

Nodes are taken best-first (smallest bound; ties deepest first, which reaches complete trees
sooner), so the smallest bound of the open and dropped nodes is a lower bound on the optimum at
every moment. The search stops when that is within the relative gap of the incumbent, when no
node is left (the incumbent is optimal), at the time or node limit, or after ``stall_time``
seconds without the gap shrinking by 1% (a plateau of equal bounds, where the search enumerates
parts of the tree that do not change the bound).

Stars of 3 (``star_solves > 0``, off by default). With 3 or more components, every tree's
internal components link to two others, so f(T) is also at least the merged bound of such a
star of 3 components (:func:`_star_bound`). Measured with 60 s of search alone (issue 12): on
the gap study's instance 180 destroyed, seed 2 (n = 20) it raised the proven bound from 122.7 to
127.1 m (incumbent 144.0 m in both); on the benchmark's seed 111 (n = 20) from 154.8 to 155.8 m,
with a worse incumbent (168.8 against 167.7 m, 9,228 nodes against 9,772); on the n = 30 seeds 28
and 90 of ``benchmarks/bench_exact.py`` not at all (94.98 and 102.55 m either way). None closes
the gap, so the solver does not use it yet.

Incumbent. At every node F is completed into a spanning tree by Kruskal on the pair lengths at
the node's planned positions (F's SOCP solution, the other UAVs where they are); the SOCP of
that tree (on the shrunk range R' of :func:`solvers.tree_socp.shrunk_range`, so the plan passes
the exact re-check) gives a plan, which is re-planned on its own MST (keeping F) while that helps.

Certification. The oracle's values used as bounds are Clarabel's dual objective (the lower of its
primal and dual objectives) minus its absolute tolerance, solved with the exact range R, so they
are lower bounds on f up to Clarabel's feasibility tolerance (1e-8 relative).
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph
from scipy.spatial.distance import pdist, squareform

from usnet_opt._validation import as_positions, check_in_range, check_int, check_positive
from usnet_opt.errors import InvalidParameterError, SolverError, TooFewUAVsError, parameter_message
from solvers.result import relative_gap
from solvers.tree_socp import shrunk_range

__all__ = ["ForestOracle", "TreeSearchOutcome", "forest_components", "improve_on_mst", "tree_branch_and_bound"]


class ForestOracle:
    """f(E) for link sets E over fixed positions, by Clarabel's direct interface, cached.

    Parameters
    ----------
    positions : array (n, 3)
        Current positions p_i.
    link_range : float
        The range R used for the bounds; plans use the shrunk range R'.
    anchors : array (n, 3), optional
        Targets of the UAVs that ``fixed`` marks: those do not move, their links to the others
        are constants, and f is the largest displacement of the free UAVs alone (the ruins of one
        region, :func:`solvers.merge_heuristic.ruin_and_recreate` with ``region``, hold the rest of a plan so).
    fixed : array (n,) of bool, optional
        Which UAVs hold their ``anchors`` (none by default).
    """

    def __init__(self, positions: np.ndarray, link_range: float, *, anchors: np.ndarray | None = None,
                 fixed: np.ndarray | None = None) -> None:
        import clarabel

        self._clarabel = clarabel
        self.positions = np.asarray(positions, dtype=float)
        self.link_range = float(link_range)
        self.plan_range = shrunk_range(link_range)
        self.fixed = None if fixed is None else np.asarray(fixed, dtype=bool)
        self.anchors = self.positions if anchors is None else np.asarray(anchors, dtype=float)
        self._settings = clarabel.DefaultSettings()
        self._settings.verbose = False
        self._bounds: dict[tuple[tuple[int, int], ...], tuple[float, np.ndarray, np.ndarray]] = {}
        self._zeros: dict[int, sparse.csc_matrix] = {}
        self.solves = 0

    def _solve(self, edges: tuple[tuple[int, int], ...], radius: float) -> tuple[float, float, np.ndarray, np.ndarray]:
        """Solve f on the (free) UAVs touched by ``edges``; return (primal, lower, nodes, positions)."""
        ends = np.asarray(edges, dtype=int).reshape(-1, 2)
        held = np.zeros(ends.shape, dtype=bool) if self.fixed is None else self.fixed[ends]
        ends, held = ends[~held.all(axis=1)], held[~held.all(axis=1)]
        nodes = np.unique(ends[~held])
        k = len(nodes)
        m = len(ends)
        if k == 0:
            return 0.0, 0.0, nodes, np.zeros((0, 3))
        local = np.searchsorted(nodes, np.where(held, nodes[0], ends))
        # Centre the coordinates: the SOCP is translation invariant, and Clarabel is more
        # accurate on values of the size of the displacements.
        origin = self.positions[nodes].mean(axis=0)
        points = self.positions[nodes] - origin
        # Cone of UAV l (rows 4l..4l+3): (t, x_l - p_l); cone of link e (rows 4(k+e)..): (R, x_i - x_j),
        # a held end a constant. Clarabel's form is b - A z in the cone, z = (x flattened row-major, t).
        axes = np.arange(3)
        node_rows = (4 * np.arange(k)[:, None] + 1 + axes).ravel()
        link_rows = (4 * (k + np.arange(m))[:, None] + 1 + axes)
        rows = np.concatenate([4 * np.arange(k), node_rows, link_rows[~held[:, 0]].ravel(), link_rows[~held[:, 1]].ravel()])
        cols = np.concatenate(
            [
                np.full(k, 3 * k),
                (3 * np.arange(k)[:, None] + axes).ravel(),
                (3 * local[~held[:, 0], 0][:, None] + axes).ravel(),
                (3 * local[~held[:, 1], 1][:, None] + axes).ravel(),
            ]
        )
        vals = np.concatenate([np.full(k + 3 * k + 3 * int((~held[:, 0]).sum()), -1.0),
                               np.ones(3 * int((~held[:, 1]).sum()))])
        # Compressed columns built directly: SciPy's (data, (rows, cols)) constructor costs a
        # tenth of the whole solve on these tiny problems.
        order = np.lexsort((rows, cols))
        indptr = np.zeros(3 * k + 2, dtype=np.int64)
        np.cumsum(np.bincount(cols, minlength=3 * k + 1), out=indptr[1:])
        matrix = sparse.csc_matrix((vals[order], rows[order], indptr), shape=(4 * (k + m), 3 * k + 1))
        b = np.zeros(4 * (k + m))
        b[node_rows] = -points.ravel()
        b[4 * (k + np.arange(m))] = radius
        if held.any():
            constant = np.where(held[:, :1], self.anchors[ends[:, 0]] - origin, 0.0) \
                - np.where(held[:, 1:], self.anchors[ends[:, 1]] - origin, 0.0)
            b[link_rows.ravel()] = constant.ravel()
        cost = np.zeros(3 * k + 1)
        cost[3 * k] = 1.0
        cones = [self._clarabel.SecondOrderConeT(4)] * (k + m)
        zero = self._zeros.get(3 * k + 1)
        if zero is None:
            zero = self._zeros[3 * k + 1] = sparse.csc_matrix((3 * k + 1, 3 * k + 1))
        solver = self._clarabel.DefaultSolver(zero, cost, matrix, b, cones, self._settings)
        solution = solver.solve()
        self.solves += 1
        status = str(solution.status)
        if self.fixed is not None and "PrimalInfeasible" in status:
            # Held UAVs too far apart for the free ones to link: no plan has these links.
            return math.inf, math.inf, nodes, np.tile(self.positions[nodes], 1)
        if "Solved" not in status:
            raise SolverError(f"Clarabel did not solve a tree SOCP ({status}) on {k} UAVs and {m} links.")
        primal = float(solution.obj_val)
        dual = float(solution.obj_val_dual)
        # "AlmostSolved" means Clarabel's reduced tolerances (about 1e-5): a wider margin.
        tolerance = (1e-7 if status == "Solved" else 1e-4) * (1.0 + abs(primal))
        lower = max(0.0, min(primal, dual) - tolerance)
        planned = np.asarray(solution.x[: 3 * k]).reshape(k, 3) + origin
        return primal, lower, nodes, planned

    def bound(self, edges: tuple[tuple[int, int], ...]) -> tuple[float, np.ndarray, np.ndarray]:
        """A certified lower bound on f(edges) (edges sorted, of one component), with its solution."""
        if not edges:
            return 0.0, np.zeros(0, dtype=int), np.zeros((0, 3))
        cached = self._bounds.get(edges)
        if cached is None:
            if len(edges) == 1 and self.fixed is None:
                cached = self._bounds[edges] = self._pair_bound(edges[0])
                return cached
            _, lower, nodes, planned = self._solve(edges, self.link_range)
            cached = self._bounds[edges] = (lower, nodes, planned)
        return cached

    def _pair_bound(self, pair: tuple[int, int]) -> tuple[float, np.ndarray, np.ndarray]:
        """f of one link in closed form: both ends fly (d - R) / 2 towards each other (no SOCP).

        Two UAVs d apart need d - R of motion between them (the cut bound of two), and moving
        each by half of it along the segment links them. Most merges a search or a construction
        prices first join two single UAVs, so this spares most of their SOCPs.
        """
        nodes = np.array(sorted(pair))
        ends = self.positions[nodes]
        offset = ends[1] - ends[0]
        distance = float(np.linalg.norm(offset))
        move = max(0.0, (distance - self.link_range) / 2.0)
        planned = ends.copy()
        if move > 0.0:
            planned[0] += move / distance * offset
            planned[1] -= move / distance * offset
        # A few ulps of the magnitudes involved below the exact value keep it certified.
        safety = 8.0 * np.finfo(float).eps * (distance + self.link_range + 1.0)
        return max(0.0, move - safety), nodes, planned

    def merged_bound(self, edges_of: dict[int, list[tuple[int, int]]], labels: np.ndarray, pair: tuple[int, int]) -> float:
        """w(pair) = f(F_C + F_D + pair): the bound of joining the components C, D of ``pair``'s ends.

        ``labels`` and ``edges_of`` are a forest's components, as :func:`forest_components` gives them.
        """
        a, b = int(labels[pair[0]]), int(labels[pair[1]])
        return self.bound(tuple(sorted(edges_of.get(a, []) + edges_of.get(b, []) + [tuple(pair)])))[0]

    def plan(self, tree: list[tuple[int, int]]) -> tuple[float, np.ndarray]:
        """A plan on the spanning ``tree`` at the shrunk range: (J_s, positions)."""
        _, _, nodes, planned = self._solve(tuple(tree), self.plan_range)
        targets = self.positions.copy() if self.fixed is None else np.where(self.fixed[:, None], self.anchors, self.positions)
        targets[nodes] = planned
        return float(np.linalg.norm(targets - self.positions, axis=1).max()), targets


@dataclass(order=True)
class _Node:
    # Ties in bound (common: the forest's own bound often decides) go deepest first, which
    # reaches complete trees, and so better incumbents, sooner.
    bound: float
    depth: int
    order: int
    forced: tuple[tuple[int, int], ...] = field(compare=False)
    excluded: frozenset = field(compare=False)


@dataclass
class TreeSearchOutcome:
    """What :func:`tree_branch_and_bound` found: the incumbent, the proven bound and counts."""

    objective: float
    positions: np.ndarray
    tree: list[tuple[int, int]]
    lower_bound: float
    complete: bool
    stopped_by: str
    nodes: int
    oracle_solves: int
    wall_time_s: float
    improvements: list[tuple[float, float]] = field(default_factory=list)
    #: (seconds since the search started, incumbent J_s, proven bound) whenever the incumbent
    #: fell or the bound rose by more than :data:`_TRACE_STEP` of itself, and at the end.
    trace: list[tuple[float, float, float]] = field(default_factory=list)


#: Relative rise of the proven bound that makes a new trace event (finer steps only lengthen
#: the trace: a gap-over-time curve cannot show them).
_TRACE_STEP = 1e-3


def forest_components(n: int, forced: tuple[tuple[int, int], ...]) -> tuple[np.ndarray, dict[int, list[tuple[int, int]]]]:
    """Component label of every UAV under the links ``forced``, and the links of each component."""
    edges = np.asarray(forced, dtype=int).reshape(-1, 2)
    graph = sparse.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    labels = csgraph.connected_components(graph, directed=False)[1]
    edges_of: dict[int, list[tuple[int, int]]] = {}
    for i, j in forced:
        edges_of.setdefault(int(labels[i]), []).append((i, j))
    return labels, edges_of


def _spanning_tree(size: int, links: list[tuple[int, int]], weights: np.ndarray) -> np.ndarray | None:
    """Indices into ``links`` of a minimum spanning tree over ``size`` nodes (SciPy), or None."""
    if size == 1:
        return np.zeros(0, dtype=int)
    if not links:
        return None
    ends = np.asarray(links, dtype=int)
    # SciPy reads a stored 0 as "no edge": shift the weights to be positive, and keep the
    # cheapest of parallel links (the index is recovered from the chosen pair).
    order = np.argsort(weights, kind="stable")[::-1]
    best_of: dict[tuple[int, int], int] = {}
    for k in order:
        best_of[(min(ends[k]), max(ends[k]))] = int(k)
    chosen = np.array(list(best_of.values()))
    rows, cols = ends[chosen].min(axis=1), ends[chosen].max(axis=1)
    shifted = 1.0 + weights[chosen] - float(weights.min())
    tree = csgraph.minimum_spanning_tree(sparse.coo_matrix((shifted, (rows, cols)), shape=(size, size)).tocsr()).tocoo()
    if tree.nnz != size - 1:
        return None
    return np.array([best_of[(min(a, b), max(a, b))] for a, b in zip(tree.row.tolist(), tree.col.tolist())])


def _bottleneck_cut(
    roots: list[int], labels: np.ndarray, crossing: list[tuple[float, tuple[int, int]]]
) -> tuple[float, dict[int, bool]] | None:
    """Bottleneck of a minimum spanning tree of the components (weights: merged bounds) and its cut.

    Every completion contains links that join all components, i.e. a spanning tree of the
    component graph, so its f is at least that tree's largest weight, which is at least the
    bottleneck of a minimum spanning tree. Removing the bottleneck link of the MST splits the
    components in two sides (``side``), and every link across them weighs at least the
    bottleneck. Returns None when the components cannot be joined.
    """
    position = {root: k for k, root in enumerate(roots)}
    links = [(position[int(labels[i])], position[int(labels[j])]) for _, (i, j) in crossing]
    values = np.array([value for value, _ in crossing], dtype=float)
    tree = _spanning_tree(len(roots), links, values)
    if tree is None:
        return None
    if len(tree) == 0:
        return 0.0, {root: True for root in roots}
    heaviest = int(tree[np.argmax(values[tree])])
    rest = np.array([links[k] for k in tree if k != heaviest], dtype=int).reshape(-1, 2)
    graph = sparse.coo_matrix((np.ones(len(rest)), (rest[:, 0], rest[:, 1])), shape=(len(roots), len(roots)))
    sides = csgraph.connected_components(graph, directed=False)[1]
    anchor = sides[links[heaviest][0]]
    return float(values[heaviest]), {root: bool(sides[position[root]] == anchor) for root in roots}


def _star_bound(
    oracle: "ForestOracle",
    forced_edges: dict[int, list[tuple[int, int]]],
    labels: np.ndarray,
    roots: list[int],
    crossing: list[tuple[float, tuple[int, int]]],
    floor: float,
    ceiling: float,
    solves_per_component: int,
) -> float:
    """A lower bound on f over a node's trees from the components they must pass through (stars of 3).

    Contracting the forest's components turns every tree of the node into a tree on the
    components. With 3 or more components it has internal nodes, and an internal component C
    has links to two different components D1, D2, so f(T) >= w2(C), the least merged bound
    f(F_C + F_D1 + F_D2 + e1 + e2) over such link pairs. Hence f(T) <= tau only if T's links
    weigh at most tau and its internal components have w2 <= tau: there must be a set S of
    components with w2 <= tau, connected by links of weight <= tau, that every other component
    reaches by one such link. The bound is the least candidate tau for which that holds.

    w2(C) is bounded from below lazily: link pairs are taken in increasing order of the larger
    merged bound of the two (a lower bound on their star's), at most ``solves_per_component``
    stars are solved, and w2 is the least of the solved stars and the next unsolved key.
    ``floor`` is a bound already known (the bottleneck): tau never goes below it. Returns
    ``floor`` when nothing better is proven, and never more than ``ceiling``.
    """
    if len(roots) < 3 or solves_per_component <= 0:
        return floor
    incident: dict[int, list[tuple[float, tuple[int, int], int]]] = {root: [] for root in roots}
    cheapest: dict[tuple[int, int], float] = {}
    for value, pair in crossing:
        a, b = int(labels[pair[0]]), int(labels[pair[1]])
        incident[a].append((value, pair, b))
        incident[b].append((value, pair, a))
        key = (min(a, b), max(a, b))
        cheapest[key] = min(cheapest.get(key, math.inf), value)
    w2: dict[int, float] = {}
    for root in roots:
        links = sorted(incident[root])
        best, solved, next_key = math.inf, 0, math.inf
        for j in range(1, len(links)):
            key = links[j][0]
            if key >= best or key >= ceiling:
                next_key = key
                break
            for i in range(j):
                if links[i][2] == links[j][2]:
                    continue  # two links to one component would close a cycle
                if solved >= solves_per_component:
                    next_key = key
                    break
                edges = sorted(forced_edges.get(root, []) + forced_edges.get(links[i][2], [])
                               + forced_edges.get(links[j][2], []) + [links[i][1], links[j][1]])
                best = min(best, oracle.bound(tuple(edges))[0])
                solved += 1
            if solved >= solves_per_component:
                next_key = min(next_key, key)
                break
        w2[root] = min(best, next_key)
    # Feasibility changes only at these values; floor itself is tried first, since nothing is
    # known of the values below it.
    candidates = sorted({floor, *(value for value in (*cheapest.values(), *w2.values()) if floor < value < ceiling)})

    def feasible(tau: float) -> bool:
        inner = [root for root in roots if w2[root] <= tau]
        if not inner:
            return False
        position = {root: k for k, root in enumerate(roots)}
        linked = [(a, b) for (a, b), value in cheapest.items() if value <= tau]
        inside = [(position[a], position[b]) for a, b in linked if w2[a] <= tau and w2[b] <= tau]
        graph = sparse.coo_matrix((np.ones(len(inside)), ([a for a, _ in inside], [b for _, b in inside])),
                                  shape=(len(roots), len(roots)))
        groups = csgraph.connected_components(graph, directed=False)[1]
        neighbours: dict[int, set[int]] = {k: set() for k in range(len(roots))}
        for a, b in linked:
            neighbours[position[a]].add(position[b])
            neighbours[position[b]].add(position[a])
        for group in {int(groups[position[root]]) for root in inner}:
            members = {position[root] for root in inner if groups[position[root]] == group}
            if all(k in members or neighbours[k] & members for k in range(len(roots))):
                return True
        return False

    low, high = 0, len(candidates)
    while low < high:
        middle = (low + high) // 2
        if feasible(candidates[middle]):
            high = middle
        else:
            low = middle + 1
    if low == len(candidates):
        return ceiling  # no tau below the ceiling passes: no tree of the node is below it
    return max(floor, candidates[low])


def _bridges(labels: np.ndarray, crossing: list[tuple[float, tuple[int, int]]]) -> list[tuple[int, int]]:
    """Links that are bridges of the component multigraph (a single link between two sides)."""
    import networkx as nx

    graph = nx.Graph()
    graph.add_nodes_from(set(int(v) for v in labels))
    links: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for _, pair in crossing:
        a, b = sorted((int(labels[pair[0]]), int(labels[pair[1]])))
        links.setdefault((a, b), []).append(pair)
        graph.add_edge(a, b)
    found = []
    for a, b in nx.bridges(graph):
        key = (min(a, b), max(a, b))
        if len(links[key]) == 1:
            found.append(links[key][0])
    return found


def _kruskal(n: int, forced: tuple[tuple[int, int], ...], weighted: list[tuple[float, tuple[int, int]]]) -> list[tuple[int, int]] | None:
    """A minimum spanning tree (weights ``weighted``) that contains the forest ``forced``, or None."""
    links = list(forced) + [pair for _, pair in weighted]
    if not links and n > 1:
        return None
    # The forced links weigh less than any other, so Kruskal's algorithm takes them all.
    other = np.array([value for value, _ in weighted], dtype=float)
    floor = float(other.min()) if len(other) else 0.0
    weights = np.concatenate([np.full(len(forced), floor - 1.0), other])
    tree = _spanning_tree(n, links, weights)
    if tree is None:
        return None
    return [tuple(int(v) for v in links[k]) for k in tree]


def _complete(
    oracle: ForestOracle,
    positions: np.ndarray,
    forced: tuple[tuple[int, int], ...],
    forced_edges: dict[int, list[tuple[int, int]]],
    crossing: list[tuple[float, tuple[int, int]]],
) -> list[tuple[int, int]] | None:
    """A spanning tree containing ``forced``: Kruskal on the lengths at the forest's planned positions."""
    planned = positions.copy()
    for edges in forced_edges.values():
        _, members, solution = oracle.bound(tuple(sorted(edges)))
        planned[members] = solution
    weighted = [(float(np.linalg.norm(planned[i] - planned[j])), (i, j)) for _, (i, j) in crossing]
    return _kruskal(positions.shape[0], forced, weighted)


def improve_on_mst(
    oracle: ForestOracle,
    positions: np.ndarray,
    forced: tuple[tuple[int, int], ...],
    tree: list[tuple[int, int]],
    crossing: list[tuple[float, tuple[int, int]]],
    rounds: int = 3,
) -> tuple[float, np.ndarray, list[tuple[int, int]]]:
    """Plan on ``tree``, then re-plan on the MST (containing ``forced``) of the plan, while it helps.

    The MSTs are taken over the pairs of ``crossing`` ((value, pair) entries; only the pairs
    are read) and the forced links, with the pairs' lengths at the current plan as weights.
    Returns (J_s, positions, tree) of the best plan, at most ``rounds`` re-plans later.
    """
    objective, targets = oracle.plan(tree)
    seen = {tuple(sorted(tree))}
    for _ in range(rounds):
        weighted = [(float(np.linalg.norm(targets[i] - targets[j])), (i, j)) for _, (i, j) in crossing]
        candidate = _kruskal(positions.shape[0], forced, weighted)
        if candidate is None or tuple(sorted(candidate)) in seen:
            break
        seen.add(tuple(sorted(candidate)))
        value, planned = oracle.plan(candidate)
        if value >= objective:
            break
        objective, targets, tree = value, planned, candidate
    return objective, targets, tree


@dataclass
class _Search:
    """The state of one :func:`tree_branch_and_bound`: the incumbent, the proven bound, the open nodes.

    ``dropped_floor`` is the smallest bound of a node dropped for being within the gap of the
    incumbent (not above it): every tree lies in an open node, a dropped node or a pruned one
    (bound >= incumbent), so the least of the three is a lower bound on the optimum.
    """

    gap_limit: float
    link_range: float
    start: float
    best: float
    best_positions: np.ndarray
    best_tree: list[tuple[int, int]]
    global_lower: float
    heap: list[_Node]
    counter: "itertools.count[int]"
    trace: list[tuple[float, float, float]]
    last_best: float
    last_lower: float
    last_progress: float
    improvements: list[tuple[float, float]] = field(default_factory=list)
    dropped_floor: float = math.inf
    nodes: int = 0

    def target(self) -> float:
        """Trees at or above it are not sought: they are within the gap of the incumbent."""
        return self.best / (1.0 + self.gap_limit)

    def allowed_limit(self) -> float:
        """A link longer than R + 2 * best needs J_s > best."""
        return self.link_range + 2.0 * self.best

    def drop(self, bound: float) -> None:
        """A node (or child) of this bound is dropped within the gap: it stays in the certificate."""
        self.dropped_floor = min(self.dropped_floor, bound)


@dataclass
class _NodeForest:
    """A node's forced forest after propagation: its components and the links that may join them."""

    forced: tuple[tuple[int, int], ...]
    labels: np.ndarray
    forced_edges: dict[int, list[tuple[int, int]]]
    forest_bound: float
    roots: list[int]
    crossing: list[tuple[float, tuple[int, int]]]


def _checked_search_arguments(positions: np.ndarray, link_range: float, time_limit: float, gap_limit: float,
                              node_limit: int | None, stall_time: float | None, upper_positions: np.ndarray,
                              upper_objective: float) -> tuple:
    """The arguments of :func:`tree_branch_and_bound`, validated (its Raises)."""
    owner = "tree_branch_and_bound"
    positions = as_positions(positions, owner)
    n = positions.shape[0]
    if n < 2:
        raise TooFewUAVsError(parameter_message("positions", owner, "at least 2 UAVs", f"{n} UAVs"))
    link_range = check_positive(link_range, "link_range", owner)
    time_limit = check_positive(time_limit, "time_limit", owner)
    gap_limit = check_in_range(gap_limit, "gap_limit", owner, 0.0, 1.0)
    if node_limit is not None:
        node_limit = check_int(node_limit, "node_limit", owner, minimum=1)
    if stall_time is not None:
        stall_time = check_positive(stall_time, "stall_time", owner)
    upper_positions = as_positions(upper_positions, owner)
    if upper_positions.shape != positions.shape:
        raise InvalidParameterError(
            parameter_message("upper_positions", owner, f"an array of shape {positions.shape}", upper_positions.shape)
        )
    upper_objective = float(upper_objective)
    if not math.isfinite(upper_objective) or upper_objective < 0:
        raise InvalidParameterError(parameter_message("upper_objective", owner, "a finite J_s >= 0", upper_objective))
    return positions, link_range, time_limit, gap_limit, node_limit, stall_time, upper_positions, upper_objective


def _search_oracle(oracle: ForestOracle | None, positions: np.ndarray, link_range: float) -> ForestOracle:
    if oracle is None:
        return ForestOracle(positions, link_range)
    if oracle.link_range != link_range or not np.array_equal(oracle.positions, positions):
        raise InvalidParameterError(parameter_message("oracle", "tree_branch_and_bound",
                                                      "a ForestOracle of these positions and link_range",
                                                      "one of other positions or another range"))
    return oracle


def _pairs_by_length(positions: np.ndarray) -> tuple[list[tuple[int, int]], np.ndarray]:
    """Every pair i < j, shortest first (stable), and their lengths."""
    n = positions.shape[0]
    distance = squareform(pdist(positions))
    pairs = np.dstack(np.triu_indices(n, k=1))[0]
    lengths = distance[pairs[:, 0], pairs[:, 1]]
    order = np.argsort(lengths, kind="stable")
    return [tuple(int(v) for v in pair) for pair in pairs[order]], lengths[order]


def _stop_reason(search: _Search, clock: Callable[[], float], deadline: float, node_limit: int | None,
                 stall_time: float | None, should_stop: Callable[[], bool] | None,
                 outside_bound: Callable[[], float] | None) -> str | None:
    """Before each node: why the search stops now (None: go on); the proven bound, the progress
    and the trace are brought up to date on the way."""
    if clock() >= deadline:
        return "time_limit"
    if node_limit is not None and search.nodes >= node_limit:
        return "node_limit"
    if should_stop is not None and should_stop():
        return "requested"
    # Any bound once proven stays proven.
    proven = max(search.global_lower, min(search.heap[0].bound, search.dropped_floor, search.best))
    # Progress: the gap shrank by 1% of itself (tiny creeping steps on a plateau do not count);
    # below a higher bound proven elsewhere, only a better incumbent counts.
    best = search.best
    if outside_bound is not None and outside_bound() > proven:
        if best < search.last_best and relative_gap(best, search.last_lower) <= 0.99 * relative_gap(search.last_best, search.last_lower):
            search.last_best, search.last_progress = best, clock()
    elif relative_gap(best, proven) <= 0.99 * relative_gap(search.last_best, search.last_lower):
        search.last_best, search.last_lower, search.last_progress = best, proven, clock()
    search.global_lower = proven
    if best < search.trace[-1][1] or proven > search.trace[-1][2] * (1.0 + _TRACE_STEP):
        search.trace.append((clock() - search.start, best, proven))
    if relative_gap(best, search.global_lower) <= search.gap_limit:
        return "gap"
    if stall_time is not None and clock() - search.last_progress >= stall_time:
        return "stall"
    return None


def _propagated(search: _Search, oracle: ForestOracle, node: _Node, pairs: list[tuple[int, int]],
                lengths: np.ndarray) -> _NodeForest | None:
    """The node's forest after propagation, or None when its forest alone reaches the target.

    Links whose merged bound reaches the target are useless; a link that is the only way left
    between two parts of the component graph (a bridge) is in every remaining tree, so it is
    forced. Repeat until nothing changes.
    """
    n = oracle.positions.shape[0]
    forced = node.forced
    target = search.target()
    while True:
        labels, forced_edges = forest_components(n, forced)
        forest_bound = max((oracle.bound(tuple(sorted(e)))[0] for e in forced_edges.values()), default=0.0)
        if forest_bound >= target:
            if forest_bound < search.best:
                search.drop(max(forest_bound, target))
            return None
        limit = search.allowed_limit()
        roots = sorted(set(int(v) for v in labels))
        crossing = []
        for pair, length in zip(pairs, lengths):
            if length > limit:
                break
            if labels[pair[0]] == labels[pair[1]] or pair in node.excluded:
                continue
            value = max(forest_bound, oracle.merged_bound(forced_edges, labels, pair))
            if value >= target:
                if value < search.best:
                    search.drop(value)
                continue
            crossing.append((value, pair))
        bridges = _bridges(labels, crossing) if len(roots) > 1 else []
        if not bridges:
            return _NodeForest(forced, labels, forced_edges, forest_bound, roots, crossing)
        forced = tuple(sorted(forced + tuple(bridges)))


def _plan_in_node(search: _Search, oracle: ForestOracle, positions: np.ndarray, forest: _NodeForest,
                  clock: Callable[[], float]) -> None:
    """A plan on a tree of the node (Kruskal, then re-planned on its MSTs); kept when better."""
    tree = _complete(oracle, positions, forest.forced, forest.forced_edges, forest.crossing)
    if tree is None:
        return
    objective, targets, tree = improve_on_mst(oracle, positions, forest.forced, tree, forest.crossing)
    if objective < search.best:
        search.best, search.best_positions, search.best_tree = objective, targets, tree
        search.improvements.append((clock() - search.start, search.best))


def _branch(search: _Search, node: _Node, forest: _NodeForest, bound: float, bottleneck: float, side: np.ndarray) -> None:
    """Children of the node, one per link of the chosen cut, each with its own first crossing link.

    Every tree of the node crosses the cut. Of the bottleneck cut and the cuts around single
    components, the one that leaves the fewest children below the incumbent (then the one with
    the larger smallest bound); only cuts at the bottleneck can raise the bound where it is lowest.
    """
    labels, crossing, best = forest.labels, forest.crossing, search.best
    cuts = [[(value, pair) for value, pair in crossing if side[labels[pair[0]]] != side[labels[pair[1]]]]]
    around: dict[int, list[tuple[float, tuple[int, int]]]] = {}
    for value, pair in crossing:
        around.setdefault(int(labels[pair[0]]), []).append((value, pair))
        around.setdefault(int(labels[pair[1]]), []).append((value, pair))
    cuts += list(around.values())

    def score(options: list[tuple[float, tuple[int, int]]]) -> tuple[int, int, float]:
        # Children whose own bound is no higher than the node's keep the search at this
        # bound; the fewer of them the better (then the fewer children at all).
        flat = sum(value <= bound * (1.0 + 1e-9) for value, _ in options)
        return (flat, sum(value < best for value, _ in options), -min(value for value, _ in options))

    tight = [options for options in cuts if min(value for value, _ in options) >= bottleneck - 1e-9 * (1.0 + bottleneck)]
    options = sorted(min(tight or cuts, key=score))
    excluded = set(node.excluded)
    target = search.target()
    for value, pair in options:
        child_bound = max(bound, value)
        if child_bound >= best:
            break
        if child_bound >= target:
            search.drop(child_bound)
        else:
            heapq.heappush(search.heap, _Node(child_bound, -len(forest.forced) - 1, next(search.counter),
                                              tuple(sorted(forest.forced + (pair,))), frozenset(excluded)))
        excluded.add(pair)


def _expand(search: _Search, oracle: ForestOracle, positions: np.ndarray, node: _Node, pairs: list[tuple[int, int]],
            lengths: np.ndarray, star_solves: int, clock: Callable[[], float]) -> None:
    """One node: propagate its forest, bound it, plan on one of its trees, branch on a cut."""
    forest = _propagated(search, oracle, node, pairs, lengths)
    if forest is None:
        return
    cut = _bottleneck_cut(forest.roots, forest.labels, forest.crossing)
    if cut is None:
        return  # the allowed links cannot join the components: no tree in this node
    bottleneck, side = cut
    bound = max(node.bound, forest.forest_bound, bottleneck)
    if star_solves and bound < search.target():
        bound = max(bound, _star_bound(oracle, forest.forced_edges, forest.labels, forest.roots, forest.crossing,
                                       bound, search.best, star_solves))
    _plan_in_node(search, oracle, positions, forest, clock)
    if bound >= search.best:
        return
    if bound >= search.target() or len(forest.roots) == 1:
        # Within the gap; or the forced links span every UAV: the node holds one tree, planned
        # above, and nothing is left to branch on. Its bound (range R) stays in the certificate:
        # below its plan (range R') by more than the gap only when J_s is tiny.
        search.drop(bound)
        return
    _branch(search, node, forest, bound, bottleneck, side)


def tree_branch_and_bound(
    positions: np.ndarray,
    *,
    link_range: float,
    upper_objective: float,
    upper_positions: np.ndarray,
    upper_tree: list[tuple[int, int]] | None = None,
    lower_bound: float = 0.0,
    gap_limit: float = 1e-4,
    time_limit: float = 60.0,
    node_limit: int | None = None,
    stall_time: float | None = None,
    should_stop: Callable[[], bool] | None = None,
    star_solves: int = 0,
    oracle: ForestOracle | None = None,
    outside_bound: Callable[[], float] | None = None,
    clock: Callable[[], float] = time.perf_counter,
) -> TreeSearchOutcome:
    """Solve P1 with links "distance <= R" by branch and bound over spanning trees (module doc).

    Parameters
    ----------
    positions : array (n, 3), n >= 2
    link_range : float
        R.
    upper_objective, upper_positions, upper_tree
        A connected plan to start from (its J_s, targets and, optionally, its tree).
    lower_bound : float
        A certified lower bound to start from (e.g. :func:`solvers.bounds.best_lower_bound`).
    gap_limit : float
        Stop when relative_gap(incumbent, bound) <= gap_limit.
    time_limit : float
        Seconds.
    node_limit : int, optional
        Stop after this many nodes.
    stall_time : float, optional
        Stop when neither the incumbent nor the bound improved for this many seconds (the
        search is then stuck on a plateau of equal bounds; see :func:`solvers.misocp.solve_misocp`,
        which hands the rest of the time to SCIP).
    should_stop : callable, optional
        Polled at every node; the search stops (``stopped_by="requested"``) when it returns True
        (:func:`solvers.misocp.solve_misocp` stops it when SCIP, running alongside, has proven
        the optimum).
    star_solves : int
        With 3 or more components, also bound each node by the stars of 3 components its trees
        must contain (:func:`_star_bound`), solving at most this many stars per component and
        node (0: off).
    oracle : ForestOracle, optional
        The oracle of these positions and ``link_range`` to use, with its cache of tree SOCPs
        (a search that resumes after another method reuses the solves); a new one by default.
    outside_bound : callable, optional
        Polled at every node: a lower bound proven elsewhere (SCIP's rounds beside the search).
        While it is above the search's own bound, a rise of the search's bound is not progress
        for ``stall_time`` (only a better incumbent is): the search then adds nothing to the
        bound, so it stalls after ``stall_time`` seconds. The search's ``lower_bound`` stays its
        own.
    clock : callable, optional
        The seconds that ``time_limit``, ``stall_time``, the trace and ``wall_time_s`` are read
        on (``time.perf_counter`` by default). A test gives a clock that ticks once per call, so
        that a stall comes after a fixed count of nodes on any machine.

    Returns
    -------
    TreeSearchOutcome
        ``complete`` is True when the search closed the gap (``lower_bound`` then certifies the
        incumbent within ``gap_limit``); otherwise ``lower_bound`` is still a valid bound.
        ``trace`` follows the incumbent and the bound over the search (its anytime record).
    """
    start = clock()
    (positions, link_range, time_limit, gap_limit, node_limit, stall_time, upper_positions,
     upper_objective) = _checked_search_arguments(positions, link_range, time_limit, gap_limit, node_limit,
                                                  stall_time, upper_positions, upper_objective)
    deadline = start + time_limit
    oracle = _search_oracle(oracle, positions, link_range)
    best, lower = float(upper_objective), float(lower_bound)
    counter = itertools.count()
    search = _Search(
        gap_limit=gap_limit, link_range=link_range, start=start, best=best,
        best_positions=np.asarray(upper_positions, dtype=float), best_tree=list(upper_tree or []),
        global_lower=lower, heap=[_Node(lower, 0, next(counter), (), frozenset())], counter=counter,
        trace=[(0.0, best, lower)], last_best=best, last_lower=lower, last_progress=start,
    )
    pairs, lengths = _pairs_by_length(positions)
    stopped_by = "exhausted"
    while search.heap:
        reason = _stop_reason(search, clock, deadline, node_limit, stall_time, should_stop, outside_bound)
        if reason is not None:
            stopped_by = reason
            break
        node = heapq.heappop(search.heap)
        if node.bound >= search.best:
            continue
        if node.bound >= search.target():
            search.drop(node.bound)
            continue
        search.nodes += 1
        _expand(search, oracle, positions, node, pairs, lengths, star_solves, clock)
    return _outcome(search, oracle, clock, stopped_by)


def _outcome(search: _Search, oracle: ForestOracle, clock: Callable[[], float], stopped_by: str) -> TreeSearchOutcome:
    """The search's answer: the incumbent, the bound of what is left open or dropped, the counts."""
    best = search.best
    open_floor = search.heap[0].bound if search.heap else math.inf
    global_lower = max(search.global_lower, min(open_floor, search.dropped_floor, best))
    wall_time_s = clock() - search.start
    search.trace.append((wall_time_s, best, min(global_lower, best)))
    return TreeSearchOutcome(
        objective=best,
        positions=search.best_positions,
        tree=search.best_tree,
        lower_bound=min(global_lower, best),
        complete=relative_gap(best, global_lower) <= search.gap_limit,
        stopped_by=stopped_by,
        nodes=search.nodes,
        oracle_solves=oracle.solves,
        wall_time_s=wall_time_s,
        improvements=search.improvements,
        trace=search.trace,
    )
