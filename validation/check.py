"""Check a plan made anywhere against problem P1 (eq. (10)), with certificates.

A plan is a target position x_i for each remaining UAV p_i. :func:`check_plan` re-checks it the
way the toolkit checks its own planners, and says how good it is:

* connectivity of the targets under the link model (constraint optimization_single-a), re-checked
  with :func:`usnet_opt.graph.is_connected`; when the plan is not connected, its components and
  the cheapest set of links that would join them (:class:`MissingLink`);
* J_s = max_i ||x_i - p_i|| (the objective of P1, the largest displacement) and the mean
  displacement;
* the best certified lower bound on the optimal J_s (:func:`solvers.bounds.best_lower_bound`)
  and the relative gap of the plan to it;
* optionally, for up to :data:`EXACT_MAX_N` UAVs, the exact MISOCP's optimum or proven bound
  within a time limit (:func:`solvers.misocp.solve_misocp`);
* a one-line verdict.

``usnet-opt check`` is the command-line twin. The solvers are imported only when a check runs,
so importing this module stays light.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph

from usnet_opt._validation import as_positions, check_positive
from usnet_opt.errors import InvalidParameterError, InvalidPositionsError, parameter_message
from usnet_opt.graph import cluster_labels, is_connected, minimum_spanning_tree_edges
from usnet_opt.json_ready import to_json_ready
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel
from usnet_opt.methods.solver_result import warn_renamed

__all__ = ["EXACT_MAX_N", "GAP_DEFINITION", "MissingLink", "ExactCheck", "PlanCheck", "check_plan"]

#: The largest swarm for which ``exact_time_limit`` runs the MISOCP (beyond it, even a proven
#: bound within minutes is rare on a small machine: docs/exact-solver.md, benchmarks/RESULTS.md).
EXACT_MAX_N = 50

#: How every gap of this module is defined (the one of :func:`solvers.result.relative_gap`).
GAP_DEFINITION = "|J_s - bound| / min(J_s, bound) (SCIP's definition; infinite when the bound is 0 and J_s > 0)"

_OWNER = "check_plan"


@dataclass(frozen=True)
class MissingLink:
    """One link the plan would need: the closest pair of UAVs of two of its components.

    Attributes
    ----------
    uav_i, uav_j : int
        The UAVs (rows of the inputs, counted from 0), ``uav_i < uav_j``.
    distance_m : float
        Their distance at the targets.
    excess_m : float
        ``distance_m - R``: how much too long the link is for the link model's range R.
    """

    uav_i: int
    uav_j: int
    distance_m: float
    excess_m: float


@dataclass(frozen=True)
class ExactCheck:
    """What the exact MISOCP of P1 found within the time limit, against the checked plan.

    Attributes
    ----------
    time_limit_s : float
    status : str
        The solver's status (:class:`solvers.result.Status`): ``optimal`` when its own plan is
        certified within 1e-4, ``time_limit`` or ``feasible`` with an incumbent and a bound.
    J_s_m : float
        J_s of the MISOCP's plan: the optimum when ``status`` is ``optimal``, else its incumbent.
    lower_bound_m : float
        The proven lower bound on the optimal J_s, and ``lower_bound_name`` what proved it.
    lower_bound_name : str or None
    solver_gap : float
        The MISOCP's own gap (its plan to its bound).
    plan_gap : float or None
        The checked plan's J_s against ``lower_bound_m`` (:data:`GAP_DEFINITION`); None when the
        checked plan is not connected (its J_s then bounds nothing).
    wall_time_s : float
    """

    time_limit_s: float
    status: str
    J_s_m: float
    lower_bound_m: float
    lower_bound_name: str | None
    solver_gap: float
    plan_gap: float | None
    wall_time_s: float

    @property
    def objective_m(self) -> float:  # rename: keep
        """Deprecated (one release, issue 31): :attr:`J_s_m`."""
        warn_renamed("ExactCheck.objective_m", "ExactCheck.J_s_m")  # rename: keep
        return self.J_s_m


@dataclass(frozen=True)
class PlanCheck:
    """The record of :func:`check_plan`: one plan of P1 re-checked and compared with bounds.

    Attributes
    ----------
    n : int
        Number of remaining UAVs.
    link_model : dict
        The link model's ``describe()``; ``link_range_m`` its range R.
    link_range_m : float
    connected : bool
        The targets form one network under the link model (re-checked, never taken on trust).
    components : tuple of tuple of int
        The UAVs of each component of the targets' link graph, ordered by their lowest UAV.
    missing_links : tuple of MissingLink
        Empty when connected; otherwise k - 1 links for k components, the cheapest way to join
        them (a minimum spanning tree over the components, each link the closest pair of UAVs
        of the two components it joins), shortest first.
    J_s_m : float
        The objective of P1, max_i ||x_i - p_i||: the largest displacement.
    mean_displacement_m : float
    lower_bound_m : float
        The best certified lower bound on the optimal J_s for these positions
        (:func:`solvers.bounds.best_lower_bound`); 0 when the positions are already connected.
    lower_bound_name : str
        The bound that gave it (``"connected"`` when the optimum is 0).
    gap : float or None
        ``J_s_m`` against ``lower_bound_m`` (:data:`GAP_DEFINITION`); None when the plan is not
        connected, since only a feasible plan's gap certifies anything.
    exact : ExactCheck or None
        The MISOCP's answer when it was asked for and run.
    exact_skipped : str or None
        Why the MISOCP was asked for and not run (e.g. more than :data:`EXACT_MAX_N` UAVs).
    verdict : str
        One line beginning with ``HEALED`` or ``NOT HEALED``.
    positions, targets : ndarray (n, 3)
    displacements_m : ndarray (n,)
    labels : ndarray (n,) of int
        The component of each UAV (index into ``components``).
    """

    n: int
    link_model: dict
    link_range_m: float
    connected: bool
    components: tuple[tuple[int, ...], ...]
    missing_links: tuple[MissingLink, ...]
    J_s_m: float
    mean_displacement_m: float
    lower_bound_m: float
    lower_bound_name: str
    gap: float | None
    exact: ExactCheck | None
    exact_skipped: str | None
    verdict: str
    positions: np.ndarray
    targets: np.ndarray
    displacements_m: np.ndarray
    labels: np.ndarray

    @property
    def shortest_missing_link(self) -> MissingLink | None:
        """The shortest of ``missing_links`` (None when the plan is connected)."""
        return self.missing_links[0] if self.missing_links else None

    def to_dict(self, *, include_positions: bool = False) -> dict[str, Any]:
        """JSON-ready summary (infinite gaps become ``None``; the per-UAV arrays only with
        ``include_positions``)."""
        out: dict[str, Any] = {
            "verdict": self.verdict,
            "n": self.n,
            "link_model": self.link_model,
            "link_range_m": self.link_range_m,
            "connected": self.connected,
            "clusters": len(self.components),
            "components": self.components,
            "missing_links": self.missing_links,
            "shortest_missing_link": self.shortest_missing_link,
            "J_s_m": self.J_s_m,
            "mean_displacement_m": self.mean_displacement_m,
            "lower_bound_m": self.lower_bound_m,
            "lower_bound_name": self.lower_bound_name,
            "gap": self.gap,
            "gap_definition": GAP_DEFINITION,
            "exact": self.exact,
            "exact_skipped": self.exact_skipped,
        }
        if include_positions:
            out["positions"] = self.positions
            out["targets"] = self.targets
        return to_json_ready(out)

    def to_pandas(self) -> Any:
        """Per-UAV table (index ``uav``): start and target coordinates, displacement, component."""
        import pandas as pd

        frame = pd.DataFrame(
            {
                "start_x": self.positions[:, 0],
                "start_y": self.positions[:, 1],
                "start_z": self.positions[:, 2],
                "target_x": self.targets[:, 0],
                "target_y": self.targets[:, 1],
                "target_z": self.targets[:, 2],
                "displacement_m": self.displacements_m,
                "component": self.labels,
            }
        )
        frame.index.name = "uav"
        return frame


def check_plan(
    positions: np.ndarray,
    targets: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    exact_time_limit: float | None = None,
    seed: int | None = 0,
) -> PlanCheck:
    """Re-check a plan of problem P1 (eq. (10)) and certify how good it is.

    Parameters
    ----------
    positions : array (n, 3), n >= 1
        The remaining UAVs' positions p_i.
    targets : array (n, 3)
        The plan's target x_i of each UAV, in the same order.
    link_model : LinkModel
        Decides which targets are linked; its ``range`` is R.
    exact_time_limit : float, optional
        Seconds (> 0) for the exact MISOCP (:func:`solvers.misocp.solve_misocp`), run only for
        2 to :data:`EXACT_MAX_N` UAVs (otherwise ``exact_skipped`` says why). It may start a
        second process: a script that calls this needs an ``if __name__ == "__main__":`` guard.
    seed : int or None
        Seed of the projection bound's random directions.

    Returns
    -------
    PlanCheck

    Raises
    ------
    InvalidPositionsError
        ``positions`` or ``targets`` not an (n, 3) array of finite numbers, or their shapes differ.
    TooFewUAVsError
        No UAV at all.
    InvalidParameterError
        ``link_model`` not a link model, or ``exact_time_limit`` not a number > 0.
    SolverUnavailableError
        The MISOCP was asked for and its solver is not installed.

    Notes
    -----
    The missing links are the inter-component edges of a Euclidean minimum spanning tree of the
    targets. Under the link-model contract (every distance up to R links, none beyond), each
    component is spanned by the tree's edges of length <= R, so the remaining k - 1 edges form a
    minimum spanning tree over the components with each pair's closest distance as its weight
    (cut property), and each of them is the closest pair of the two components it joins. Should a
    model break the contract, the links still join every component, though perhaps not at the
    least cost. This costs one tree, O(n log n), instead of one closest-pair search per pair of
    components.

    See Also
    --------
    solvers.bounds.lower_bounds, solvers.result.relative_gap, validation.gaps.gap_rows

    Examples
    --------
    >>> p = np.array([[0, 0, 0], [200, 0, 0.0]])
    >>> record = check_plan(p, np.array([[40, 0, 0], [160, 0, 0.0]]))
    >>> record.connected, round(record.J_s_m, 6), round(record.lower_bound_m, 6), record.gap
    (True, 40.0, 40.0, 0.0)
    >>> check_plan(p, p).verdict
    'NOT HEALED: 2 components; the shortest missing link is 80.0 m too long (UAV 0 to UAV 1)'
    """
    positions = as_positions(positions, _OWNER, name="positions", min_count=1)
    targets = as_positions(targets, _OWNER, name="targets", min_count=1)
    if targets.shape != positions.shape:
        raise InvalidPositionsError(
            parameter_message("targets", _OWNER, f"an array of the shape of 'positions', {positions.shape}",
                              f"shape {targets.shape}", because="one target per remaining UAV")
        )
    if not isinstance(link_model, LinkModel):
        raise InvalidParameterError(
            parameter_message("link_model", _OWNER, "a LinkModel (e.g. usnet_opt.links.DistanceThreshold())",
                              type(link_model).__name__)
        )
    if exact_time_limit is not None:
        exact_time_limit = check_positive(exact_time_limit, "exact_time_limit", _OWNER)

    n = positions.shape[0]
    link_range = float(link_model.range)
    connected = is_connected(targets, link_model)
    _, labels = cluster_labels(targets, link_model)
    components = _components(labels)
    missing = () if connected else _missing_links(targets, labels, link_range)

    displacements = np.linalg.norm(targets - positions, axis=1)
    j_s = float(displacements.max())
    lower_bound, bound_name = _certified_bound(positions, link_model, seed)
    gap = _gap(j_s, lower_bound) if connected else None

    exact: ExactCheck | None = None
    exact_skipped: str | None = None
    if exact_time_limit is not None:
        exact_skipped = _exact_skip_reason(n)
        if exact_skipped is None:
            exact = _exact_check(positions, link_model, exact_time_limit, j_s if connected else None)

    return PlanCheck(
        n=n,
        link_model=dict(link_model.describe()),
        link_range_m=link_range,
        connected=connected,
        components=components,
        missing_links=missing,
        J_s_m=j_s,
        mean_displacement_m=float(displacements.mean()),
        lower_bound_m=lower_bound,
        lower_bound_name=bound_name,
        gap=gap,
        exact=exact,
        exact_skipped=exact_skipped,
        verdict=_verdict(connected, len(components), missing, j_s, lower_bound, bound_name, exact),
        positions=positions,
        targets=targets,
        displacements_m=displacements,
        labels=labels,
    )


def _gap(j_s: float, bound: float) -> float:
    from solvers.result import relative_gap

    return relative_gap(j_s, bound)


def _certified_bound(positions: np.ndarray, link_model: LinkModel, seed: int | None) -> tuple[float, str]:
    # One UAV is a connected network by itself (the optimum is 0), and the bounds need two.
    if positions.shape[0] < 2:
        return 0.0, "connected"
    from solvers.bounds import best_lower_bound

    value, name = best_lower_bound(positions, link_model=link_model, seed=seed)
    return float(value), name


def _components(labels: np.ndarray) -> tuple[tuple[int, ...], ...]:
    # One stable sort instead of a scan per label: a broken plan can have n components.
    order = np.argsort(labels, kind="stable")
    groups = np.split(order, np.cumsum(np.bincount(labels))[:-1])
    return tuple(tuple(int(i) for i in group) for group in groups)


def _missing_links(targets: np.ndarray, labels: np.ndarray, link_range: float) -> tuple[MissingLink, ...]:
    """The k - 1 links of a minimum spanning tree over the k components (Notes of check_plan)."""
    edges, lengths = minimum_spanning_tree_edges(targets)  # sorted by length
    low = np.minimum(labels[edges[:, 0]], labels[edges[:, 1]])
    high = np.maximum(labels[edges[:, 0]], labels[edges[:, 1]])
    between = low != high
    edges, lengths, low, high = edges[between], lengths[between], low[between], high[between]
    # Under the link-model contract these edges already are the tree over the components. The
    # tree is taken again over the cheapest edge of each pair of components, so that a model
    # breaking the contract still gets k - 1 links that join everything.
    k = int(labels.max()) + 1
    _, first = np.unique(low * k + high, return_index=True)  # first = shortest, edges are sorted
    edges, lengths, low, high = edges[first], lengths[first], low[first], high[first]
    weights = np.maximum(lengths, np.finfo(float).tiny)  # scipy reads a stored 0 as "no edge"
    tree = csgraph.minimum_spanning_tree(sparse.csr_matrix((weights, (low, high)), shape=(k, k))).tocoo()
    index_of = {(int(a), int(b)): i for i, (a, b) in enumerate(zip(low, high))}
    picked = sorted(
        (index_of[(int(min(r, c)), int(max(r, c)))] for r, c in zip(tree.row, tree.col)),
        key=lambda i: (lengths[i], i),
    )
    return tuple(
        MissingLink(int(edges[i, 0]), int(edges[i, 1]), float(lengths[i]), float(lengths[i] - link_range))
        for i in picked
    )


def _exact_skip_reason(n: int) -> str | None:
    if n < 2:
        return "a single UAV is a connected network by itself: the optimum is 0 m, nothing to solve"
    if n > EXACT_MAX_N:
        return (f"not run for {n} UAVs: the MISOCP is run for at most {EXACT_MAX_N} UAVs "
                f"(beyond, it seldom proves a useful bound within minutes)")
    return None


def _exact_check(positions: np.ndarray, link_model: LinkModel, time_limit: float, j_s: float | None) -> ExactCheck:
    from solvers.misocp import solve_misocp

    result = solve_misocp(positions, link_model=link_model, time_limit=time_limit)
    return ExactCheck(
        time_limit_s=float(time_limit),
        status=result.status.value,
        J_s_m=float(result.J_s_m),
        lower_bound_m=float(result.lower_bound_m),
        lower_bound_name=result.lower_bound_name,
        solver_gap=float(result.gap),
        plan_gap=None if j_s is None else _gap(j_s, result.lower_bound_m),
        wall_time_s=float(result.wall_time_s),
    )


def _metres(value: float) -> str:
    # One decimal reads best; a sub-decimetre excess would print as "0.0 m too long".
    return f"{value:.1f} m" if abs(value) >= 0.05 or value == 0 else f"{value:.2g} m"


def _verdict(
    connected: bool,
    clusters: int,
    missing: tuple[MissingLink, ...],
    j_s: float,
    bound: float,
    bound_name: str,
    exact: ExactCheck | None,
) -> str:
    from solvers.result import OPTIMALITY_GAP

    if not connected:
        link = missing[0]
        return (f"NOT HEALED: {clusters} components; the shortest missing link is {_metres(link.excess_m)} too long "
                f"(UAV {link.uav_i} to UAV {link.uav_j})")
    if bound_name == "connected":  # the UAVs needed no move: the optimum is 0, known exactly
        if j_s == 0:
            return "HEALED: connected; no UAV moves, and the UAVs were already connected (optimal J_s 0 m)"
        return f"HEALED: connected; J_s {_metres(j_s)}, though the UAVs were already connected (optimal J_s 0 m)"
    reference, against = bound, f"the certified lower bound {_metres(bound)} ({bound_name})"
    if exact is not None and exact.status == "optimal":
        reference, against = exact.J_s_m, f"the MISOCP's proven optimum {_metres(exact.J_s_m)}"
    elif exact is not None and exact.lower_bound_m > bound:
        reference, against = exact.lower_bound_m, f"the MISOCP's proven bound {_metres(exact.lower_bound_m)}"
    gap = _gap(j_s, reference)
    if gap <= OPTIMALITY_GAP:
        return f"HEALED: connected; J_s {_metres(j_s)} is optimal: it equals {against}"
    if not math.isfinite(gap):
        return f"HEALED: connected; J_s {_metres(j_s)}, with no finite gap to {against}"
    if gap > 1:  # "within 1698%" reads worse than a ratio
        return f"HEALED: connected; J_s {_metres(j_s)} is {j_s / reference:.1f} times {against}"
    return f"HEALED: connected; J_s {_metres(j_s)} is within {100 * gap:.1f}% of {against}"
