"""Plain builders of small adversarial graphs and the boxes of the test instances.

These need only NumPy and networkx, so the claims ledger (and anything else outside the tests)
can use them without hypothesis; :mod:`validation.strategies` draws from the same builders.

* :func:`path_adjacency`, :func:`star_adjacency`, :func:`cycle_adjacency`,
  :func:`complete_adjacency`, :func:`complete_bipartite_adjacency`, :func:`two_node_adjacency`
  -- symmetric 0/1 (bool) adjacency matrices with an empty diagonal;
* :data:`PAPER_BOX`, :data:`SMALL_BOXES` -- the boxes swarms are drawn in.
"""

from __future__ import annotations

import networkx as nx
import numpy as np

__all__ = [
    "PAPER_BOX",
    "SMALL_BOXES",
    "path_adjacency",
    "star_adjacency",
    "cycle_adjacency",
    "complete_adjacency",
    "complete_bipartite_adjacency",
    "two_node_adjacency",
]

#: The paper's initial box (Sec. V), metres.
PAPER_BOX = (1000.0, 1000.0, 100.0)
#: Small boxes where the 120 m links, ties and coincident UAVs are common.
SMALL_BOXES = ((300.0, 300.0, 30.0), (120.0, 120.0, 12.0), (1.0, 1.0, 1.0))


def _adjacency(graph: nx.Graph) -> np.ndarray:
    return nx.to_numpy_array(graph, nodelist=sorted(graph.nodes), dtype=bool)


def path_adjacency(n: int) -> np.ndarray:
    """P_n (lambda_2 = 2 (1 - cos(pi/n)), the smallest of all connected graphs on n nodes).

    Examples
    --------
    >>> path_adjacency(3).astype(int)
    array([[0, 1, 0],
           [1, 0, 1],
           [0, 1, 0]])
    """
    return _adjacency(nx.path_graph(n))


def star_adjacency(n: int) -> np.ndarray:
    """K_{1, n-1} (bipartite, not regular for n > 2).

    Examples
    --------
    >>> star_adjacency(4).sum(axis=1).tolist()
    [3, 1, 1, 1]
    """
    return _adjacency(nx.star_graph(n - 1))


def cycle_adjacency(n: int) -> np.ndarray:
    """C_n (n >= 3; bipartite and 2-regular when n is even).

    Examples
    --------
    >>> cycle_adjacency(5).sum(axis=1).tolist()
    [2, 2, 2, 2, 2]
    """
    return _adjacency(nx.cycle_graph(n))


def complete_adjacency(n: int) -> np.ndarray:
    """K_n.

    Examples
    --------
    >>> int(complete_adjacency(4).sum()) // 2
    6
    """
    return _adjacency(nx.complete_graph(n))


def complete_bipartite_adjacency(m: int, k: int) -> np.ndarray:
    """K_{m,k} (regular iff m = k).

    Examples
    --------
    >>> complete_bipartite_adjacency(2, 3).sum(axis=1).tolist()
    [3, 3, 2, 2, 2]
    """
    return _adjacency(nx.complete_bipartite_graph(m, k))


def two_node_adjacency() -> np.ndarray:
    """K_2: with epsilon = 1 the GCO swaps the two nodes forever.

    Examples
    --------
    >>> two_node_adjacency().astype(int).tolist()
    [[0, 1], [1, 0]]
    """
    return _adjacency(nx.path_graph(2))
