"""SCIP plugins of the MISOCP of problem P1: the forest propagator and the cut handler.

Both act on SCIP's search only; the model of :mod:`solvers.misocp.formulation` is unchanged.
What they decide is computed by plain functions (:func:`forest_reductions`,
:func:`gomory_hu_sides`); their SCIP callbacks are plain classes mixed into PySCIPOpt's ``Prop``
and ``Conshdlr`` only when a plugin is attached, so that PySCIPOpt is imported at use.

Forest propagator. At a SCIP node the pairs with y fixed to 1 form a forest F (the model's
solutions are spanning trees). With f the tree SOCP optimum of :mod:`solvers.tree_search` (a
certified lower bound), every solution below the node has t >= f(F), and choosing a free pair
(i, j) gives t >= f(F_C + F_D + (i, j)) for the components C, D of i and j. So the node is cut
off when f(F) exceeds the round's threshold (or SCIP's incumbent), and a free pair is fixed to 0
when joining its two components would, or when it would close a cycle.

Cut handler (``connectivity="cuts"``). A set of pairs connects all n UAVs iff every cut
(S, V \\ S) is crossed by a chosen pair, i.e. sum_{e in delta(S)} y_e >= 1 for every nonempty
proper S. Candidate solutions are checked on their y-graph (y > 1/2), and a disconnected one
gets the cut of each component; fractional LP solutions are separated exactly with a Gomory-Hu
tree of the y-weighted graph (every violated minimal cut is one of its n - 1 cuts). With
sum y = n - 1 the integer solutions are exactly the spanning trees, and the LP relaxation is
the cut relaxation (as tight as the multi-commodity flow, with no flow variables).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import sparse

__all__ = ["attach_forest_propagator", "attach_cut_handler", "attach_interrupt", "forest_reductions", "gomory_hu_sides"]


def forest_reductions(
    pairs: list[tuple[int, int]],
    lower: list[float],
    upper: list[float],
    oracle: Any,
    limit: float,
    memo: dict[tuple[tuple[int, ...], float], _ForestState] | None = None,
) -> list[int] | None:
    """Free pairs that the forest bound fixes to 0 at a node, or None when the node is cut off.

    Parameters
    ----------
    pairs : list of (i, j)
        The candidate pairs, in the order of their y variables.
    lower, upper : list of float
        The node's local bounds of every y.
    oracle : solvers.tree_search.ForestOracle
        Certified tree SOCP bounds of forests (cached).
    limit : float
        Only solutions with t <= ``limit`` matter below this node.
    memo : dict, optional
        What earlier calls learned about each forest (its components and each pair's verdict),
        keyed by the forced pairs and ``limit``. SCIP calls the propagator about ten times per
        node, mostly on a forest it has seen, and without the memo the components and the
        merged link sets are rebuilt each time (issue 12: about a fifth of a proof round's time
        on n = 30 seed 28). The answers are the same with or without it.
    """
    forced = tuple(k for k, lb in enumerate(lower) if lb > 0.5)
    key = (forced, float(limit))
    state = memo.get(key) if memo is not None else None
    if state is None:
        state = _ForestState(pairs, forced, oracle, limit)
        if memo is not None:
            if len(memo) >= _MEMO_LIMIT:
                memo.clear()
            memo[key] = state
    if state.cut_off:
        return None
    return [k for k, (lb, ub) in enumerate(zip(lower, upper)) if lb <= 0.5 and ub >= 0.5 and state.fixes(k)]


#: The most forests :func:`forest_reductions` remembers (a few MB); the memo starts afresh past it.
_MEMO_LIMIT = 20000


class _ForestState:
    """One forest F of :func:`forest_reductions` at one limit: cut off or not, and each pair's verdict."""

    def __init__(self, pairs: list[tuple[int, int]], forced: tuple[int, ...], oracle: Any, limit: float) -> None:
        from solvers.tree_search import forest_components

        self.pairs, self.oracle, self.limit = pairs, oracle, limit
        self.labels, self.edges_of = forest_components(oracle.positions.shape[0], tuple(pairs[k] for k in forced))
        self.cut_off = any(oracle.bound(tuple(sorted(edges)))[0] > limit for edges in self.edges_of.values())
        self.verdicts: dict[int, bool] = {}

    def fixes(self, k: int) -> bool:
        """True when the free pair k joins two components at a cost above the limit, or closes a cycle."""
        verdict = self.verdicts.get(k)
        if verdict is None:
            i, j = self.pairs[k]
            verdict = bool(self.labels[i] == self.labels[j]) or (
                self.oracle.merged_bound(self.edges_of, self.labels, (i, j)) > self.limit
            )
            self.verdicts[k] = verdict
        return verdict


class _ForestCallbacks:
    """SCIP's callback of the forest propagator (module doc), mixed into PySCIPOpt's ``Prop``.

    :func:`attach_forest_propagator` sets ``y_vars``, ``pairs``, ``oracle``, ``threshold`` and ``memo``.
    """

    y_vars: list
    pairs: list[tuple[int, int]]
    oracle: Any
    threshold: float
    memo: dict

    def _vars(self) -> list:
        if not hasattr(self, "_transformed"):
            self._transformed = [self.model.getTransformedVar(v) for v in self.y_vars]
        return self._transformed

    def propexec(self, proptiming: Any) -> dict[str, Any]:
        from pyscipopt import SCIP_RESULT

        variables = self._vars()
        # Below SCIP's incumbent only better solutions matter (SCIP's own cutoff rule).
        limit = min(self.threshold, self.model.getPrimalbound())
        lower = [v.getLbLocal() for v in variables]
        upper = [v.getUbLocal() for v in variables]
        fixed = forest_reductions(self.pairs, lower, upper, self.oracle, limit, self.memo)
        if fixed is None:
            return {"result": SCIP_RESULT.CUTOFF}
        reduced = False
        for k in fixed:
            infeasible, tightened = self.model.tightenVarUb(variables[k], 0.0)
            if infeasible:
                return {"result": SCIP_RESULT.CUTOFF}
            reduced = reduced or tightened
        return {"result": SCIP_RESULT.REDUCEDDOM if reduced else SCIP_RESULT.DIDNOTFIND}


def attach_forest_propagator(model: Any, y_vars: list, pairs: np.ndarray, oracle: Any, threshold: float) -> None:
    """Give SCIP the forest propagator (module doc) for a round restricted to t <= ``threshold``."""
    from pyscipopt import SCIP_PROPTIMING, Prop

    propagator = type("_ForestPropagator", (_ForestCallbacks, Prop), {})()
    propagator.y_vars, propagator.oracle, propagator.threshold = y_vars, oracle, threshold
    propagator.pairs = [tuple(int(v) for v in pair) for pair in np.asarray(pairs, dtype=int).tolist()]
    propagator.memo = {}
    model.includeProp(
        propagator, "p1forest", "tree SOCP bounds of the fixed links",
        presolpriority=0, presolmaxrounds=0, proptiming=SCIP_PROPTIMING.BEFORELP, priority=100, freq=1, delay=False,
    )


class _InterruptCallbacks:
    """SCIP's event callbacks of :func:`attach_interrupt`, mixed into PySCIPOpt's ``Eventhdlr``."""

    should_stop: Any
    events: int

    def eventinit(self) -> None:
        self.model.catchEvent(self.events, self)

    def eventexit(self) -> None:
        self.model.dropEvent(self.events, self)

    def eventexec(self, event: Any) -> None:
        if self.should_stop():
            self.model.interruptSolve()


def attach_interrupt(model: Any, should_stop: Any) -> None:
    """Interrupt SCIP's solve (status "userinterrupt") when ``should_stop()`` turns True.

    It is polled after every solved node and LP, so a solve ends soon after another process
    has proven the optimum instead of running to its time limit.
    """
    from pyscipopt import SCIP_EVENTTYPE, Eventhdlr

    handler = type("_Interrupt", (_InterruptCallbacks, Eventhdlr), {})()
    handler.should_stop = should_stop
    handler.events = SCIP_EVENTTYPE.NODESOLVED | SCIP_EVENTTYPE.LPSOLVED
    model.includeEventhdlr(handler, "p1interrupt", "ends the solve when another process has proven the optimum")


def _components(n: int, pairs: np.ndarray, weights: np.ndarray, threshold: float) -> np.ndarray:
    """Component label of every UAV in the graph of the pairs with weight > threshold."""
    from scipy.sparse.csgraph import connected_components

    chosen = weights > threshold
    graph = sparse.coo_matrix((np.ones(int(chosen.sum())), (pairs[chosen, 0], pairs[chosen, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def gomory_hu_sides(n: int, pairs: np.ndarray, values: np.ndarray) -> list[np.ndarray]:
    """One side S of every cut with sum_{delta(S)} y < 1 among the Gomory-Hu tree's n - 1 cuts.

    Examples
    --------
    The path 0 - 1 - 2 with y = (1, 1/2): only the cut between UAV 2 and the others is violated.

    >>> pairs = np.array([[0, 1], [1, 2]])
    >>> sides = gomory_hu_sides(3, pairs, np.array([1.0, 0.5]))
    >>> len(sides), np.flatnonzero(sides[0][pairs[:, 0]] != sides[0][pairs[:, 1]]).tolist()
    (1, [1])
    """
    import networkx as nx

    graph = nx.Graph()
    graph.add_nodes_from(range(n))
    for (i, j), value in zip(pairs.tolist(), values.tolist()):
        if value > 1e-9:
            graph.add_edge(i, j, capacity=value)
    tree = nx.gomory_hu_tree(graph)
    sides = []
    for a, b, weight in tree.edges(data="weight"):
        if weight < 1.0 - 1e-6:
            cut_tree = tree.copy()
            cut_tree.remove_edge(a, b)
            side = np.zeros(n, dtype=bool)
            side[list(nx.node_connected_component(cut_tree, a))] = True
            sides.append(side)
    return sides


class _TreeCutCallbacks:
    """SCIP's callbacks of the cut handler (module doc), mixed into PySCIPOpt's ``Conshdlr``.

    :func:`attach_cut_handler` sets ``y_vars``, ``pairs`` and ``n``.
    """

    y_vars: list
    pairs: np.ndarray
    n: int

    def _values(self, solution: Any) -> np.ndarray:
        return np.array([self.model.getSolVal(solution, v) for v in self.y_vars])

    def _vars(self) -> list:
        if not hasattr(self, "_transformed"):
            self._transformed = [self.model.getTransformedVar(v) for v in self.y_vars]
        return self._transformed

    def _add_cut(self, side: np.ndarray) -> None:
        from pyscipopt import quicksum

        crossing = np.flatnonzero(side[self.pairs[:, 0]] != side[self.pairs[:, 1]])
        tv = self._vars()
        self.model.addCons(quicksum(tv[k] for k in crossing) >= 1, removable=False, local=False)

    def _separate_components(self, solution: Any, threshold: float) -> bool:
        labels = _components(self.n, self.pairs, self._values(solution), threshold)
        count = int(labels.max()) + 1
        if count == 1:
            return False
        for label in range(count):
            self._add_cut(labels == label)
        return True

    def _enforce(self, solution: Any) -> dict[str, Any]:
        from pyscipopt import SCIP_RESULT

        added = self._separate_components(solution, 0.5)
        return {"result": SCIP_RESULT.CONSADDED if added else SCIP_RESULT.FEASIBLE}

    def conscheck(self, constraints, solution, checkintegrality, checklprows, printreason, completely):
        from pyscipopt import SCIP_RESULT

        labels = _components(self.n, self.pairs, self._values(solution), 0.5)
        return {"result": SCIP_RESULT.FEASIBLE if labels.max() == 0 else SCIP_RESULT.INFEASIBLE}

    def consenfolp(self, constraints, nusefulconss, solinfeasible):
        return self._enforce(None)

    def consenfops(self, constraints, nusefulconss, solinfeasible, objinfeasible):
        return self._enforce(None)

    def consenforelax(self, solution, constraints, nusefulconss, solinfeasible):
        return self._enforce(solution)

    def conssepalp(self, constraints, nusefulconss):
        from pyscipopt import SCIP_RESULT

        values = self._values(None)
        if self._separate_components(None, 1e-9):
            return {"result": SCIP_RESULT.CONSADDED}
        sides = gomory_hu_sides(self.n, self.pairs, values)
        for side in sides:
            self._add_cut(side)
        return {"result": SCIP_RESULT.CONSADDED if sides else SCIP_RESULT.DIDNOTFIND}

    def conslock(self, constraint, locktype, nlockspos, nlocksneg):
        # Lowering a y can disconnect the chosen pairs (a ">= 1" on y): down-locks.
        for v in self.y_vars if constraint.isOriginal() else self._vars():
            self.model.addVarLocks(v, nlockspos, nlocksneg)


def attach_cut_handler(model: Any, y_vars: list, pairs: np.ndarray, n: int) -> None:
    """Enforce spanning connectivity of the chosen pairs with lazily added cut inequalities (module doc)."""
    from pyscipopt import Conshdlr

    handler = type("_TreeCuts", (_TreeCutCallbacks, Conshdlr), {})()
    handler.y_vars, handler.pairs, handler.n = y_vars, np.asarray(pairs, dtype=int), n
    model.includeConshdlr(
        handler, "p1treecuts", "spanning connectivity by cut inequalities",
        sepapriority=1, enfopriority=-10, chckpriority=-10, sepafreq=1, needscons=True,
    )
    model.addPyCons(model.createCons(handler, "p1treecuts"))
