"""Hypothesis strategies for swarms, virtual graphs, graph signals and adversarial small graphs.

Import this module only where hypothesis is installed (the ``test`` extra); nothing else in
``validation`` imports it (the claims ledger takes its graphs from :mod:`validation.instances`).

* :func:`swarm_positions` -- (n, 3) positions uniform-ish in a box (the paper's 1000 x 1000 x
  100 m box, or small boxes where links and coincidences are common), with shrinkable floats;
* :func:`clustered_positions` -- a few tight groups far apart (disconnected swarms);
* :func:`near_duplicate_positions` -- points that coincide up to 1e-9 m (ties and zero distances);
* :func:`adversarial_adjacency` -- paths, stars, cycles, complete and complete bipartite
  graphs, two nodes, and random connected graphs, as 0/1 adjacency matrices;
* :func:`disconnected_adjacency` -- the disjoint union of two of those;
* :func:`adversarial_laplacians` -- their Laplacians (the property checks accept either form);
* :func:`graph_signals`, :func:`graphs_with_signals`, :func:`virtual_graphs_with_positions`,
  :func:`epsilons`.

The plain builders (:func:`path_adjacency`, ...) and the boxes live in
:mod:`validation.instances`, which needs no hypothesis; they are re-exported here.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from usnet_opt.graph import VirtualGraph, laplacian, virtual_graph
from validation import instances as _instances
from validation.instances import (
    PAPER_BOX,
    SMALL_BOXES,
    complete_adjacency,
    complete_bipartite_adjacency,
    cycle_adjacency,
    path_adjacency,
    star_adjacency,
    two_node_adjacency,
)

__all__ = [
    *_instances.__all__,  # re-exported, so that older imports keep working
    "boxes",
    "swarm_positions",
    "clustered_positions",
    "near_duplicate_positions",
    "adversarial_adjacency",
    "random_connected_adjacency",
    "disconnected_adjacency",
    "adversarial_laplacians",
    "graph_signals",
    "graphs_with_signals",
    "virtual_graphs_with_positions",
    "epsilons",
]


def boxes() -> st.SearchStrategy[tuple[float, float, float]]:
    """The paper's box or one of :data:`SMALL_BOXES`."""
    return st.sampled_from((PAPER_BOX,) + SMALL_BOXES)


@st.composite
def swarm_positions(
    draw: st.DrawFn,
    *,
    min_n: int = 2,
    max_n: int = 10,
    box: tuple[float, float, float] | None = None,
) -> np.ndarray:
    """(n, 3) positions in [0, box]: unit-cube floats (shrinking towards 0) scaled by the box.

    ``box=None`` draws the box from :func:`boxes`.
    """
    side = draw(boxes()) if box is None else box
    n = draw(st.integers(min_n, max_n))
    unit = draw(
        hnp.arrays(np.float64, (n, 3), elements=st.floats(0.0, 1.0, allow_nan=False, allow_subnormal=False))
    )
    return unit * np.asarray(side, dtype=float)


@st.composite
def clustered_positions(
    draw: st.DrawFn,
    *,
    min_clusters: int = 2,
    max_clusters: int = 3,
    max_per_cluster: int = 4,
    spread: float = 50.0,
    separation: float = 400.0,
) -> np.ndarray:
    """Groups of up to ``max_per_cluster`` UAVs within ``spread`` m of centres at least
    ``separation`` m apart along x (so at least two clusters under the 120 m model)."""
    clusters = draw(st.integers(min_clusters, max_clusters))
    groups = []
    for index in range(clusters):
        size = draw(st.integers(1, max_per_cluster))
        offsets = draw(hnp.arrays(np.float64, (size, 3), elements=st.floats(-1.0, 1.0, allow_nan=False)))
        centre = np.array([index * separation, 0.0, 50.0])
        groups.append(centre + spread * offsets / np.sqrt(3.0))
    return np.vstack(groups)


@st.composite
def near_duplicate_positions(draw: st.DrawFn, *, min_n: int = 2, max_n: int = 8) -> np.ndarray:
    """Positions where some UAVs repeat others up to a jitter of at most 1e-9 m."""
    base = draw(swarm_positions(min_n=1, max_n=max(1, max_n // 2), box=(300.0, 300.0, 30.0)))
    extra = draw(st.integers(max(min_n - base.shape[0], 1), max(max_n - base.shape[0], 1)))
    picks = draw(st.lists(st.integers(0, base.shape[0] - 1), min_size=extra, max_size=extra))
    jitter = draw(hnp.arrays(np.float64, (extra, 3), elements=st.sampled_from([0.0, 1e-9, -1e-9, 5e-10])))
    return np.vstack([base, base[picks] + jitter])


@st.composite
def random_connected_adjacency(draw: st.DrawFn, *, min_n: int = 2, max_n: int = 9) -> np.ndarray:
    """A random spanning tree (parent of node i drawn among 0..i-1) plus random extra edges."""
    n = draw(st.integers(min_n, max_n))
    matrix = np.zeros((n, n), dtype=bool)
    for node in range(1, n):
        parent = draw(st.integers(0, node - 1))
        matrix[node, parent] = matrix[parent, node] = True
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    extra = draw(st.lists(st.booleans(), min_size=len(pairs), max_size=len(pairs)))
    for (i, j), keep in zip(pairs, extra):
        if keep:
            matrix[i, j] = matrix[j, i] = True
    order = draw(st.permutations(range(n)))
    return matrix[np.ix_(order, order)]


@st.composite
def _family_adjacency(draw: st.DrawFn, *, min_n: int, max_n: int) -> np.ndarray:
    kind = draw(st.sampled_from(["two", "path", "star", "cycle", "complete", "bipartite", "balanced-bipartite"]))
    if kind == "two":
        return two_node_adjacency()
    if kind == "cycle":
        return cycle_adjacency(draw(st.integers(max(3, min_n), max(3, max_n))))
    if kind in ("bipartite", "balanced-bipartite"):
        m = draw(st.integers(1, max(1, max_n // 2)))
        k = m if kind == "balanced-bipartite" else draw(st.integers(1, max(1, max_n - m)))
        return complete_bipartite_adjacency(m, k)
    n = draw(st.integers(max(2, min_n), max(2, max_n)))
    return {"path": path_adjacency, "star": star_adjacency, "complete": complete_adjacency}[kind](n)


def adversarial_adjacency(*, min_n: int = 2, max_n: int = 9) -> st.SearchStrategy[np.ndarray]:
    """Connected small graphs: paths, stars, cycles, complete, complete bipartite (balanced
    ones are regular), two nodes, and random connected graphs."""
    return st.one_of(_family_adjacency(min_n=min_n, max_n=max_n), random_connected_adjacency(min_n=min_n, max_n=max_n))


@st.composite
def disconnected_adjacency(draw: st.DrawFn, *, max_n: int = 8) -> np.ndarray:
    """The disjoint union of two connected graphs (or an isolated node)."""
    first = draw(adversarial_adjacency(min_n=1 if max_n < 4 else 2, max_n=max(2, max_n // 2)))
    second = draw(st.one_of(st.just(np.zeros((1, 1), dtype=bool)), adversarial_adjacency(max_n=max(2, max_n // 2))))
    n1, n2 = first.shape[0], second.shape[0]
    matrix = np.zeros((n1 + n2, n1 + n2), dtype=bool)
    matrix[:n1, :n1] = first
    matrix[n1:, n1:] = second
    return matrix


def adversarial_laplacians(*, min_n: int = 2, max_n: int = 9) -> st.SearchStrategy[np.ndarray]:
    """The Laplacians L = D - A (float) of :func:`adversarial_adjacency`."""
    return adversarial_adjacency(min_n=min_n, max_n=max_n).map(lambda matrix: np.asarray(laplacian(matrix), float))


def graph_signals(n: int, *, scale: float = 1000.0) -> st.SearchStrategy[np.ndarray]:
    """(n, 3) signals with entries in [-scale, scale]."""
    elements = st.floats(-scale, scale, allow_nan=False, allow_infinity=False, allow_subnormal=False)
    return hnp.arrays(np.float64, (n, 3), elements=elements)


@st.composite
def graphs_with_signals(
    draw: st.DrawFn,
    graphs: st.SearchStrategy[np.ndarray] | None = None,
    *,
    count: int = 1,
    scale: float = 1000.0,
) -> tuple:
    """(adjacency, signal_1, ..., signal_count) for graphs from ``graphs`` (adversarial by default)."""
    matrix = draw(graphs if graphs is not None else adversarial_adjacency())
    signals = tuple(draw(graph_signals(matrix.shape[0], scale=scale)) for _ in range(count))
    return (matrix, *signals)


@st.composite
def virtual_graphs_with_positions(
    draw: st.DrawFn,
    *,
    min_n: int = 2,
    max_n: int = 10,
    box: tuple[float, float, float] | None = None,
    eta: float | None = None,
) -> tuple[VirtualGraph, np.ndarray]:
    """(VRG, positions): the core's virtual graph of drawn positions (eta drawn in [0, 1] unless
    given). Swarms whose points all coincide (no VRG edge) are rejected."""
    from hypothesis import assume

    positions = draw(swarm_positions(min_n=min_n, max_n=max_n, box=box))
    assume(float(np.ptp(positions, axis=0).max()) > 0.0)
    weight = draw(st.floats(0.0, 1.0)) if eta is None else eta
    return virtual_graph(positions, weight), positions


def epsilons(low: float = 1e-3, high: float = 1.0) -> st.SearchStrategy[float]:
    """Step factors epsilon in [low, high] (the paper's stated range is (0, 1])."""
    return st.floats(low, high, allow_nan=False, exclude_min=False)
