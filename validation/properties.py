"""Property checks of the paper's theory: plain functions that return a :class:`PropertyVerdict`.

Each check takes one instance (positions, a virtual graph or an adjacency matrix, signals,
a plan or a simulation result) and returns a frozen :class:`PropertyVerdict` with the numbers
it saw, so the same function serves pytest, hypothesis and the claims ledger.

Graph arguments are a :class:`usnet_opt.graph.VirtualGraph` or a symmetric 0/1 adjacency matrix
(dense or sparse) with an empty diagonal. The GCO is always applied through the core's
:func:`usnet_opt.gco.propagation_matrix` and :func:`usnet_opt.gco.gco_step`, so the checks test
the toolkit's own operator.

What the checks found (see the module's tests for the instances):

* Centroid preservation (Appendix B-A) holds for every epsilon: I - H L has unit column sums.
* Non-expansion d(G(X), G(Y)) <= d(X, Y) holds in the appendix's metric
  (``max_i ||p_i' - p_i''||_1``, the matrix infinity norm) whenever I - H L_v is entrywise
  non-negative, i.e. 0 < H <= 1/||A_v||_inf; in the Frobenius and 2-norms whenever
  H lambda_max <= 2.
* Strict contraction (Proposition 1) is false as stated. In the appendix's metric the exact
  contraction factor on the mean-constrained space is
  ``max_i (sum of the floor(n/2) largest - sum of the floor(n/2) smallest entries of row i)``,
  which equals 1 as soon as one row of I - H L_v has at most floor(n/2) non-zeros (e.g. any
  path of 4 or more nodes, for every H). In the 2-norm the factor is
  max(|1 - H lambda_2|, |1 - H lambda_max|): < 1 iff the graph is connected and
  0 < H < 2/lambda_max; it is exactly 1 for H = 1/||A_v||_inf on a connected bipartite
  regular graph (two nodes, even cycles, K_{m,m}).
* The appendix's proof errs in its equality conditions for the sub-multiplicative bound
  (Appendix D): equality also holds when every term has the same *negative* sign, and the
  constant row-sum condition is needed only on rows where a_ik != 0.
* Proposition 2 as proved (max_i ||p_i^{k+1} - c||_1 <= delta max_i ||p_i^k - c||_1 with
  delta < 1) fails with the same witnesses; the non-strict version holds for epsilon <= 1
  (each new position is a convex combination of old ones). Individual distances to the
  centre need not decrease, and a displacement can point away from the centre.
* G^k X converges to the centroid for every X iff L_v is connected and
  0 < H < 2/lambda_max(L_v), i.e. epsilon < 2 ||A_v||_inf / lambda_max (>= 1; e.g. 1.6 on
  K_5); for one X iff X has no part on the eigenvectors with |1 - H lambda| >= 1.
* k* exists whenever the iteration converges (then k* <= ceil(log(R / (2 ||X - C||_F)) /
  log factor)); it can exist without convergence (a kite on C_4), and does not exist for two
  UAVs more than R apart at epsilon = 1 (they swap for ever).
* The eigenvalue count equals the number of components while every cluster's algebraic
  connectivity is at least the tolerance; by Fiedler's bound a(G) >= 2 (1 - cos(pi/n)) the
  first miscount at tolerance 1e-6 is the path of 3142 nodes (eigvalsh and numpy's eig alike).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np
from scipy import linalg, sparse
from scipy.sparse import csgraph

from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.gco import gco_step, iterate_to_connected, propagation_matrix, step_size
from usnet_opt.graph import (
    VirtualGraph,
    adjacency,
    eigen_cluster_count,
    is_connected,
    laplacian,
    min_virtual_distance,
    min_virtual_distance_literal,
    number_of_clusters,
    virtual_graph,
)
from usnet_opt.json_ready import to_json_ready
from usnet_opt.links import DEFAULT_LINK_MODEL, DistanceThreshold, LinkModel

__all__ = [
    "PropertyVerdict",
    "METRICS",
    "as_virtual_graph",
    "paper_metric",
    "laplacian_spectrum",
    "contraction_factor",
    "convergence_factor",
    "epsilon_upper_bound",
    "check_centroid_preservation",
    "check_non_expansion",
    "check_strict_contraction",
    "check_convergence_condition",
    "check_convergence",
    "check_max_distance_to_centre",
    "check_individual_distances",
    "check_moves_towards_centre",
    "check_k_star",
    "check_plan_connected",
    "check_reported_js",
    "check_algorithm_1",
    "check_eigen_cluster_count",
    "path_eigen_break_size",
    "find_path_eigen_break",
    "check_centre_bound",
]


@dataclass(frozen=True)
class PropertyVerdict:
    """The outcome of one property check on one instance.

    Attributes
    ----------
    name : str
        Identifier of the property (stable; the claims ledger refers to it).
    holds : bool
        Whether the property holds on this instance.
    details : mapping of str to number (or None / str)
        The numbers the verdict rests on (read-only).
    counterexample : mapping or None
        When ``holds`` is False and a witness exists: the instance (lists of numbers) and the
        numbers showing the failure.
    """

    name: str
    holds: bool
    details: Mapping[str, Any] = field(default_factory=dict)
    counterexample: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "holds", bool(self.holds))
        object.__setattr__(self, "details", MappingProxyType(dict(self.details)))
        if self.counterexample is not None:
            object.__setattr__(self, "counterexample", MappingProxyType(dict(self.counterexample)))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (arrays become lists, non-finite numbers None)."""
        return {
            "name": self.name,
            "holds": self.holds,
            "details": to_json_ready(dict(self.details)),
            "counterexample": None if self.counterexample is None else to_json_ready(dict(self.counterexample)),
        }

    def explain(self) -> str:
        """One line for assertion messages."""
        shown = ", ".join(f"{key}={_short(value)}" for key, value in self.details.items())
        return f"{self.name}: {'holds' if self.holds else 'FAILS'} ({shown})"


def _short(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return repr(value)


# --------------------------------------------------------------------------------------------
# graphs, metrics and spectra
# --------------------------------------------------------------------------------------------


def as_virtual_graph(graph: VirtualGraph | np.ndarray | sparse.spmatrix) -> VirtualGraph:
    """Wrap an adjacency matrix (or a graph Laplacian) as a :class:`VirtualGraph`
    (distances unknown: NaN).

    A matrix with zero row sums, off-diagonal entries in {0, -1} and a positive diagonal
    somewhere is read as a Laplacian L = D - A.

    Raises
    ------
    InvalidParameterError
        When the matrix is not square, not symmetric, not 0/1 (nor a Laplacian) or has a
        non-empty diagonal.
    """
    if isinstance(graph, VirtualGraph):
        return graph
    dense = graph.toarray() if sparse.issparse(graph) else np.asarray(graph)
    owner = "as_virtual_graph"
    if dense.ndim != 2 or dense.shape[0] != dense.shape[1]:
        raise InvalidParameterError(
            parameter_message("graph", owner, "a square adjacency matrix", f"shape {dense.shape}")
        )
    numeric = dense.astype(float)
    off_diagonal = numeric - np.diag(np.diag(numeric))
    if (
        dense.size
        and np.any(np.diag(numeric) > 0)
        and np.all((off_diagonal == 0) | (off_diagonal == -1))
        and np.allclose(numeric.sum(axis=1), 0)
    ):
        dense = -off_diagonal
    if not np.all((dense == 0) | (dense == 1)):
        raise InvalidParameterError(parameter_message("graph", owner, "a 0/1 adjacency matrix", "other entries"))
    if not np.array_equal(dense, dense.T) or np.any(np.diag(dense) != 0):
        raise InvalidParameterError(
            parameter_message("graph", owner, "symmetric with an empty diagonal", "an asymmetric or looped matrix")
        )
    matrix = dense.astype(bool)
    return VirtualGraph(matrix, laplacian(matrix), math.nan, math.nan, math.nan, math.nan)


def paper_metric(first: np.ndarray, second: np.ndarray) -> float:
    """Appendix B's metric d(X', X'') = ||X' - X''||_inf = max_j sum_s |(X' - X'')_js|."""
    return float(np.abs(np.asarray(first, float) - np.asarray(second, float)).sum(axis=1).max())


def _frobenius(first: np.ndarray, second: np.ndarray) -> float:
    return float(np.linalg.norm(np.asarray(first, float) - np.asarray(second, float)))


def _spectral(first: np.ndarray, second: np.ndarray) -> float:
    return float(np.linalg.norm(np.asarray(first, float) - np.asarray(second, float), ord=2))


#: The metrics checked: the appendix's matrix infinity norm, Frobenius, and the matrix 2-norm.
METRICS = {"paper": paper_metric, "frobenius": _frobenius, "spectral": _spectral}


def _metric(name: str, owner: str):
    if name not in METRICS:
        raise InvalidParameterError(parameter_message("metric", owner, f"one of {sorted(METRICS)}", name))
    return METRICS[name]


def laplacian_spectrum(graph: VirtualGraph | np.ndarray | sparse.spmatrix) -> np.ndarray:
    """Eigenvalues of L_v in ascending order (dense symmetric solver)."""
    vrg = as_virtual_graph(graph)
    lap = vrg.laplacian.toarray() if sparse.issparse(vrg.laplacian) else np.asarray(vrg.laplacian, float)
    return np.linalg.eigvalsh(lap)


def _dense_propagation(vrg: VirtualGraph, epsilon: float) -> np.ndarray:
    matrix = propagation_matrix(vrg, epsilon)
    return matrix.toarray() if sparse.issparse(matrix) else np.asarray(matrix, float)


def _mean_zero_basis(n: int) -> np.ndarray:
    """Orthonormal basis (n, n - 1) of the mean-zero subspace 1^perp."""
    return linalg.null_space(np.ones((1, n)))


def _restricted_spectrum(vrg: VirtualGraph, epsilon: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigen-pairs of I - H L_v restricted to 1^perp: (mu, vectors in R^n, basis)."""
    propagation = _dense_propagation(vrg, epsilon)
    basis = _mean_zero_basis(vrg.n)
    restricted = basis.T @ propagation @ basis
    mu, vectors = np.linalg.eigh((restricted + restricted.T) / 2.0)
    return mu, basis @ vectors, basis


def convergence_factor(graph: VirtualGraph | np.ndarray | sparse.spmatrix, epsilon: float = 1.0) -> float:
    """max(|1 - H lambda|) over the eigenvalues of L_v on 1^perp: the 2-norm contraction factor.

    Equals max(|1 - H lambda_2|, |1 - H lambda_max|) for a connected graph; G^k X converges to
    the centroid for every X iff this is < 1.
    """
    vrg = as_virtual_graph(graph)
    mu, _, _ = _restricted_spectrum(vrg, epsilon)
    return float(np.abs(mu).max()) if mu.size else 0.0


def epsilon_upper_bound(graph: VirtualGraph | np.ndarray | sparse.spmatrix) -> float:
    """Supremum of the epsilons for which the GCO converges: 2 ||A_v||_inf / lambda_max (>= 1).

    (Only meaningful for a connected graph; a disconnected one converges for no epsilon.)
    """
    vrg = as_virtual_graph(graph)
    return float(2.0 * vrg.adjacency_inf_norm / laplacian_spectrum(vrg)[-1])


def contraction_factor(
    graph: VirtualGraph | np.ndarray | sparse.spmatrix,
    *,
    epsilon: float = 1.0,
    metric: str = "paper",
) -> tuple[float, np.ndarray]:
    """Exact Lipschitz constant of G on the mean-constrained space, and a witness difference.

    Parameters
    ----------
    graph : VirtualGraph or adjacency matrix
    epsilon : float
        H = epsilon / ||A_v||_inf.
    metric : {"paper", "frobenius", "spectral"}
        "paper" is Appendix B's d(X', X'') = max_j ||row_j(X' - X'')||_1.

    Returns
    -------
    delta : float
        sup ||P Y|| / ||Y|| over non-zero Y (n, 3) with zero column sums, P = I - H L_v.
    witness : ndarray (n, 3)
        A mean-zero Y attaining it.

    Notes
    -----
    For the paper's metric, writing z_k = sigma . Y_k for the sign pattern sigma of a row of
    P Y shows the supremum is attained by a single column, and max {P_i . y : |y| <= 1,
    sum y = 0} is the sum of the floor(n/2) largest minus the floor(n/2) smallest entries of
    P_i (exchange argument). For the Frobenius and 2-norms P is symmetric and the answer is the
    largest |eigenvalue| of P on 1^perp.
    """
    _metric(metric, "contraction_factor")
    vrg = as_virtual_graph(graph)
    n = vrg.n
    if metric == "paper":
        propagation = _dense_propagation(vrg, epsilon)
        half = n // 2
        order = np.argsort(-propagation, axis=1, kind="stable")
        ordered = np.take_along_axis(propagation, order, axis=1)
        values = ordered[:, :half].sum(axis=1) - ordered[:, n - half :].sum(axis=1)
        row = int(np.argmax(values))
        y = np.zeros(n)
        y[order[row, :half]] = 1.0
        y[order[row, n - half :]] = -1.0
        witness = np.zeros((n, 3))
        witness[:, 0] = y
        return float(values[row]), witness
    mu, vectors, _ = _restricted_spectrum(vrg, epsilon)
    index = int(np.argmax(np.abs(mu)))
    witness = np.zeros((n, 3))
    witness[:, 0] = vectors[:, index]
    return float(np.abs(mu[index])), witness


# --------------------------------------------------------------------------------------------
# Appendix B: centroid, non-expansion, contraction, convergence
# --------------------------------------------------------------------------------------------


def _signal(signal: np.ndarray, n: int, owner: str, name: str = "signal") -> np.ndarray:
    array = np.asarray(signal, dtype=float)
    if array.shape != (n, 3) or not np.all(np.isfinite(array)):
        raise InvalidParameterError(
            parameter_message(name, owner, f"a finite array of shape ({n}, 3)", f"shape {array.shape}")
        )
    return array


def check_centroid_preservation(
    graph: VirtualGraph | np.ndarray | sparse.spmatrix,
    signal: np.ndarray,
    *,
    epsilon: float = 1.0,
    steps: int = 1,
    rtol: float = 1e-9,
) -> PropertyVerdict:
    """Appendix B-A: (1/n) sum_i p_i is the same after ``steps`` applications of G.

    Holds when the centroid drift is at most ``rtol`` times the signal's scale (plus the scale
    times machine precision per step).
    """
    vrg = as_virtual_graph(graph)
    current = x0 = _signal(signal, vrg.n, "check_centroid_preservation")
    propagation = propagation_matrix(vrg, epsilon)
    for _ in range(steps):
        current = gco_step(current, propagation)
    scale = max(float(np.abs(x0).max()), float(np.abs(current).max()), 1e-300)
    drift = float(np.abs(current.mean(axis=0) - x0.mean(axis=0)).max())
    holds = drift <= rtol * scale * max(steps, 1)
    details = {"drift": drift, "scale": scale, "steps": steps, "epsilon": float(epsilon), "n": vrg.n}
    counter = None
    if not holds:
        counter = {"signal": x0, "centroid_before": x0.mean(axis=0), "centroid_after": current.mean(axis=0)}
    return PropertyVerdict("gco-centroid-preserved", holds, details, counter)


def check_non_expansion(
    graph: VirtualGraph | np.ndarray | sparse.spmatrix,
    first: np.ndarray,
    second: np.ndarray,
    *,
    epsilon: float = 1.0,
    metric: str = "paper",
    rtol: float = 1e-9,
) -> PropertyVerdict:
    """d(G(X), G(Y)) <= d(X, Y) in ``metric`` ("paper": Appendix B's infinity norm)."""
    distance = _metric(metric, "check_non_expansion")
    vrg = as_virtual_graph(graph)
    x = _signal(first, vrg.n, "check_non_expansion", "first")
    y = _signal(second, vrg.n, "check_non_expansion", "second")
    propagation = propagation_matrix(vrg, epsilon)
    before = distance(x, y)
    after = distance(gco_step(x, propagation), gco_step(y, propagation))
    scale = max(float(np.abs(x).max()), float(np.abs(y).max()), 1e-300)
    holds = after <= before * (1.0 + rtol) + 1e-12 * scale
    details = {
        "d_before": before,
        "d_after": after,
        "ratio": after / before if before > 0 else 0.0,
        "epsilon": float(epsilon),
        "H": step_size(vrg, epsilon),
        "metric": metric,
    }
    counter = None if holds else {"first": x, "second": y, "d_before": before, "d_after": after}
    return PropertyVerdict(f"gco-non-expansive-{metric}", holds, details, counter)


def _graph_facts(vrg: VirtualGraph, epsilon: float) -> dict[str, Any]:
    spectrum = laplacian_spectrum(vrg)
    components = csgraph.connected_components(sparse.csr_matrix(vrg.adjacency), directed=False)[0]
    h = step_size(vrg, epsilon)
    return {
        "n": vrg.n,
        "epsilon": float(epsilon),
        "H": h,
        "adjacency_inf_norm": vrg.adjacency_inf_norm,
        "lambda_2": float(spectrum[1]) if spectrum.size > 1 else 0.0,
        "lambda_max": float(spectrum[-1]),
        "H_lambda_max": float(h * spectrum[-1]),
        "components": int(components),
        "in_paper_range": bool(h <= (1.0 + 1e-12) / vrg.adjacency_inf_norm),
    }


def check_strict_contraction(
    graph: VirtualGraph | np.ndarray | sparse.spmatrix,
    *,
    epsilon: float = 1.0,
    metric: str = "paper",
    centre: np.ndarray | None = None,
    tolerance: float = 1e-12,
) -> PropertyVerdict:
    """Proposition 1: a delta < 1 with d(G(X'), G(X'')) <= delta d(X', X'') for every pair with
    the same centroid.

    The exact delta comes from :func:`contraction_factor`; when it is 1 (up to ``tolerance``),
    the witness pair X' = c + Y, X'' = c is applied through the core GCO and the counterexample
    records d before and after (equal).
    """
    vrg = as_virtual_graph(graph)
    delta, witness = contraction_factor(vrg, epsilon=epsilon, metric=metric)
    distance = METRICS[metric]
    c = np.zeros(3) if centre is None else np.asarray(centre, float).reshape(3)
    first = c + witness
    second = np.tile(c, (vrg.n, 1))
    propagation = propagation_matrix(vrg, epsilon)
    before = distance(first, second)
    after = distance(gco_step(first, propagation), gco_step(second, propagation))
    holds = delta < 1.0 - tolerance
    details = {"delta": delta, "witness_ratio": after / before if before > 0 else 0.0, "metric": metric}
    details.update(_graph_facts(vrg, epsilon))
    counter = None
    if not holds:
        counter = {
            "adjacency": np.asarray(vrg.adjacency.toarray() if sparse.issparse(vrg.adjacency) else vrg.adjacency, int),
            "first": first,
            "second": second,
            "d_before": before,
            "d_after": after,
        }
    return PropertyVerdict(f"gco-strict-contraction-{metric}", holds, details, counter)


def check_convergence_condition(
    graph: VirtualGraph | np.ndarray | sparse.spmatrix, *, epsilon: float = 1.0
) -> PropertyVerdict:
    """G^k X -> centroid for every X iff L_v is connected and 0 < H < 2/lambda_max(L_v).

    ``holds`` is that condition; ``details`` give the factor max(|1 - H lambda_2|,
    |1 - H lambda_max|), the largest epsilon allowed (2 ||A_v||_inf / lambda_max) and whether
    epsilon lies in the paper's stated range (0, 1].
    """
    vrg = as_virtual_graph(graph)
    facts = _graph_facts(vrg, epsilon)
    factor = convergence_factor(vrg, epsilon)
    # Rounding puts H lambda_max of a bipartite regular graph at 2 +- 1e-15: judge with a margin.
    condition = facts["components"] == 1 and factor < 1.0 - 1e-10
    details = dict(facts)
    details.update(
        {
            "factor": factor,
            "epsilon_upper_bound": float(2.0 * facts["adjacency_inf_norm"] / facts["lambda_max"]),
            "paper_range": bool(0.0 < epsilon <= 1.0),
            "factor_below_one": bool(factor < 1.0),
        }
    )
    return PropertyVerdict("gco-converges-for-every-signal", condition, details)


def _critical_part(vrg: VirtualGraph, epsilon: float, deviation: np.ndarray, tolerance: float = 1e-9) -> float:
    """Frobenius norm of the part of a mean-zero signal on eigenvectors with |1 - H lambda| >= 1."""
    return _modal_split(vrg, epsilon, deviation, tolerance)[0]


def _modal_split(
    vrg: VirtualGraph, epsilon: float, deviation: np.ndarray, tolerance: float = 1e-9
) -> tuple[float, float]:
    """(critical part, factor of the other modes): the Frobenius norm of the signal's part on
    eigenvectors with |1 - H lambda| >= 1 - tolerance, and max |1 - H lambda| over the rest."""
    mu, vectors, _ = _restricted_spectrum(vrg, epsilon)
    critical = np.abs(mu) >= 1.0 - tolerance
    rest = float(np.abs(mu[~critical]).max()) if np.any(~critical) else 0.0
    if not np.any(critical):
        return 0.0, rest
    coefficients = vectors[:, critical].T @ deviation
    return float(np.linalg.norm(coefficients)), rest


def check_convergence(
    graph: VirtualGraph | np.ndarray | sparse.spmatrix,
    signal: np.ndarray,
    *,
    epsilon: float = 1.0,
    target_ratio: float = 1e-6,
    max_iterations: int = 100_000,
) -> PropertyVerdict:
    """Iterate G and compare with the spectral prediction for this signal.

    Theory: the mean-zero part of X shrinks by at most ``factor`` = max |1 - H lambda| per step
    in the Frobenius norm, and its part on eigenvectors with |1 - H lambda| >= 1 never shrinks.
    So X^k -> centroid iff that critical part is zero. The check iterates (through the core
    ``gco_step``) until the deviation ratio reaches ``target_ratio`` or the predicted number of
    steps is exceeded, and ``holds`` is that the observed behaviour matches the prediction:
    converged when predicted, not converged when not, and never above the bound factor^k.
    ``details['converged']`` is the observed outcome.
    """
    vrg = as_virtual_graph(graph)
    x0 = _signal(signal, vrg.n, "check_convergence")
    centre = x0.mean(axis=0)
    deviation0 = float(np.linalg.norm(x0 - centre))
    factor = convergence_factor(vrg, epsilon)
    critical = _critical_part(vrg, epsilon, x0 - centre)
    scale = max(float(np.abs(x0).max()), 1e-300)
    # Rounding leaves a mean-zero residue of about n * eps * scale per step on every mode.
    noise = 64.0 * vrg.n * np.finfo(float).eps * scale
    predicted = critical <= max(noise, 1e-9 * deviation0)
    if deviation0 <= noise:
        details = {"deviation_0": deviation0, "deviation_k": deviation0, "iterations": 0, "factor": factor,
                   "predicted_converges": True, "converged": True, "critical_part": critical}
        return PropertyVerdict("gco-iteration-matches-spectrum", True, details)
    if factor < 1.0:
        needed = math.ceil(math.log(target_ratio) / math.log(factor)) + 5 if factor > 0 else 1
    else:
        needed = 200
    iterations = int(min(max(needed, 1), max_iterations))
    propagation = propagation_matrix(vrg, epsilon)
    current = x0
    bound_ok = True
    worst_excess = 0.0
    growth_limit = 1e12 * deviation0
    k = 0
    deviation = deviation0
    for k in range(1, iterations + 1):
        current = gco_step(current, propagation)
        deviation = float(np.linalg.norm(current - current.mean(axis=0)))
        bound = factor**k * deviation0 * (1.0 + 1e-7) + noise * k
        if deviation > bound:
            bound_ok = False
            worst_excess = max(worst_excess, deviation - bound)
        if deviation <= target_ratio * deviation0 or not math.isfinite(deviation) or deviation > growth_limit:
            break
    converged = deviation <= target_ratio * deviation0
    reached_budget = k >= iterations
    if predicted:
        consistent = converged or (reached_budget and needed > max_iterations)
    else:
        # The part on modes with |1 - H lambda| >= 1 never shrinks (orthogonal decomposition).
        consistent = deviation >= critical * (1.0 - 1e-6) - noise * k
    holds = bool(consistent and bound_ok)
    details = {
        "deviation_0": deviation0,
        "deviation_k": deviation,
        "iterations": k,
        "factor": factor,
        "bound_respected": bound_ok,
        "bound_excess": worst_excess,
        "critical_part": critical,
        "predicted_converges": bool(predicted),
        "converged": bool(converged),
        "epsilon": float(epsilon),
    }
    counter = None if holds else {"signal": x0, "deviation_k": deviation, "iterations": k}
    return PropertyVerdict("gco-iteration-matches-spectrum", holds, details, counter)


# --------------------------------------------------------------------------------------------
# Proposition 2 (Appendix C)
# --------------------------------------------------------------------------------------------


def _iterates(vrg: VirtualGraph, x0: np.ndarray, epsilon: float, steps: int) -> np.ndarray:
    propagation = propagation_matrix(vrg, epsilon)
    frames = [x0]
    for _ in range(steps):
        frames.append(gco_step(frames[-1], propagation))
    return np.stack(frames)


def check_max_distance_to_centre(
    graph: VirtualGraph | np.ndarray | sparse.spmatrix,
    signal: np.ndarray,
    *,
    epsilon: float = 1.0,
    steps: int = 20,
    strict: bool = False,
    order: float = 1,
    rtol: float = 1e-9,
) -> PropertyVerdict:
    """Appendix C's statement: r_k = max_i ||p_i^k - c||_order is non-increasing (``strict=False``)
    or strictly decreasing, r_{k+1} < r_k at every step with r_k > 0 (``strict=True``, what the
    appendix claims with delta < 1).

    The non-strict version follows for epsilon <= 1 because each p_i^{k+1} is a convex
    combination of the p_j^k (I - H L_v is then non-negative with unit row sums).
    """
    vrg = as_virtual_graph(graph)
    x0 = _signal(signal, vrg.n, "check_max_distance_to_centre")
    frames = _iterates(vrg, x0, epsilon, steps)
    centre = x0.mean(axis=0)
    radii = np.linalg.norm(frames - centre, ord=order, axis=2).max(axis=1)
    scale = max(float(np.abs(x0).max()), 1e-300)
    slack = rtol * radii[:-1] + 1e-12 * scale
    ratios = np.divide(radii[1:], radii[:-1], out=np.zeros(steps), where=radii[:-1] > 0)
    if strict:
        meaningful = radii[:-1] > 1e-9 * scale
        failures = np.flatnonzero(meaningful & (radii[1:] >= radii[:-1] - slack))
    else:
        failures = np.flatnonzero(radii[1:] > radii[:-1] + slack)
    holds = failures.size == 0
    details = {
        "r_0": float(radii[0]),
        "r_last": float(radii[-1]),
        "max_ratio": float(ratios.max()) if ratios.size else 0.0,
        "steps": steps,
        "epsilon": float(epsilon),
        "strict": strict,
        "order": order,
    }
    counter = None
    if not holds:
        k = int(failures[0])
        counter = {"signal": x0, "step": k, "r_k": float(radii[k]), "r_k_plus_1": float(radii[k + 1])}
    name = "prop2-max-distance-strictly-decreasing" if strict else "prop2-max-distance-nonincreasing"
    return PropertyVerdict(name, holds, details, counter)


def check_individual_distances(
    graph: VirtualGraph | np.ndarray | sparse.spmatrix,
    signal: np.ndarray,
    *,
    epsilon: float = 1.0,
    steps: int = 20,
    rtol: float = 1e-9,
) -> PropertyVerdict:
    """Every RUAV's own distance ||p_i^k - c||_2 is non-increasing under G (not claimed by the
    paper in this form, but a natural reading of "all RUAVs move towards their centre")."""
    vrg = as_virtual_graph(graph)
    x0 = _signal(signal, vrg.n, "check_individual_distances")
    frames = _iterates(vrg, x0, epsilon, steps)
    centre = x0.mean(axis=0)
    distances = np.linalg.norm(frames - centre, axis=2)  # (steps + 1, n)
    scale = max(float(np.abs(x0).max()), 1e-300)
    increase = distances[1:] - distances[:-1] - (rtol * distances[:-1] + 1e-12 * scale)
    holds = bool(np.all(increase <= 0))
    details = {"max_increase": float(max(increase.max(), 0.0)), "steps": steps, "epsilon": float(epsilon)}
    counter = None
    if not holds:
        k, i = np.unravel_index(int(np.argmax(increase)), increase.shape)
        counter = {
            "signal": x0,
            "uav": int(i),
            "step": int(k),
            "distance_before": float(distances[k, i]),
            "distance_after": float(distances[k + 1, i]),
        }
    return PropertyVerdict("prop2-each-distance-nonincreasing", holds, details, counter)


def check_moves_towards_centre(
    graph: VirtualGraph | np.ndarray | sparse.spmatrix,
    signal: np.ndarray,
    *,
    epsilon: float = 1.0,
    steps: int = 1,
    rtol: float = 1e-9,
) -> PropertyVerdict:
    """Every displacement p_i^{k+1} - p_i^k points towards the centre: (p^{k+1} - p^k) . (c - p^k) >= 0."""
    vrg = as_virtual_graph(graph)
    x0 = _signal(signal, vrg.n, "check_moves_towards_centre")
    frames = _iterates(vrg, x0, epsilon, steps)
    centre = x0.mean(axis=0)
    moves = frames[1:] - frames[:-1]
    towards = centre - frames[:-1]
    dots = np.einsum("kij,kij->ki", moves, towards)
    scale = np.linalg.norm(moves, axis=2) * np.linalg.norm(towards, axis=2)
    worst = dots + rtol * scale
    holds = bool(np.all(worst >= 0))
    cosines = np.divide(dots, scale, out=np.ones_like(dots), where=scale > 0)
    details = {"min_cosine": float(cosines.min()), "steps": steps, "epsilon": float(epsilon)}
    counter = None
    if not holds:
        k, i = np.unravel_index(int(np.argmin(worst)), worst.shape)
        counter = {"signal": x0, "uav": int(i), "step": int(k), "cosine": float(cosines[k, i])}
    return PropertyVerdict("prop2-moves-towards-centre", holds, details, counter)


# --------------------------------------------------------------------------------------------
# k* of Sec. III-A (eq. (20))
# --------------------------------------------------------------------------------------------


def check_k_star(
    positions: np.ndarray,
    *,
    eta: float = 0.3,
    epsilon: float = 1.0,
    eta_reading: str = "swapped",
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    max_iterations: int = 10_000,
) -> PropertyVerdict:
    """Existence of k* (Sec. III-A): the GCO iteration reaches a connected configuration.

    ``eta_reading`` is the reading of eq. (15) (:func:`usnet_opt.graph.virtual_distance`).

    ``holds`` is that :func:`usnet_opt.gco.iterate_to_connected` found k*. The details also say
    whether that agrees with the theory: when the iteration converges for this X (see
    :func:`check_convergence`), the spread ``max_i ||p_i^k - c||_2 <= factor^k ||X - C||_F``
    gives all pairs within the link range by ``k_bound = ceil(log(R / (2 ||X - C||_F)) /
    log(factor))``, so k* <= k_bound must hold (``details['consistent']``).
    """
    x0 = np.asarray(positions, dtype=float)
    result = iterate_to_connected(
        x0, eta=eta, epsilon=epsilon, eta_reading=eta_reading, link_model=link_model,  # type: ignore[arg-type]
        max_iterations=max_iterations,
    )
    vrg = result.graph
    centre = x0.mean(axis=0)
    deviation0 = float(np.linalg.norm(x0 - centre))
    factor = convergence_factor(vrg, epsilon)
    critical, rest = _modal_split(vrg, epsilon, x0 - centre)
    predicted_converges = critical <= 1e-9 * max(deviation0, 1e-300)
    if predicted_converges:
        # Only the modes the signal has a part on matter (e.g. a square on C4 at epsilon = 1).
        factor = rest
    reach = link_model.range
    if deviation0 <= reach / 2.0:
        k_bound: int | None = 0
    elif predicted_converges and 0 < factor < 1:
        k_bound = math.ceil(math.log(reach / (2.0 * deviation0)) / math.log(factor))
    elif predicted_converges and factor == 0:
        k_bound = 1
    else:
        k_bound = None
    if result.converged:
        recheck = is_connected(result.positions, link_model)
        consistent = recheck and (k_bound is None or result.k_star <= k_bound)
    else:
        consistent = not predicted_converges or (k_bound is not None and k_bound > max_iterations)
    details = {
        "k_star": result.k_star,
        "reason": result.reason,
        "iterations": result.iterations,
        "k_bound": k_bound,
        "factor": factor,
        "predicted_converges": bool(predicted_converges),
        "consistent": bool(consistent),
        "L_max": result.L_max,
        "eta": float(eta),
        "epsilon": float(epsilon),
        "H": result.H,
        "n": vrg.n,
    }
    counter = None
    if not result.converged:
        counter = {"positions": x0, "reason": result.reason, "iterations": result.iterations}
    return PropertyVerdict("gco-k-star-exists", result.converged, details, counter)


# --------------------------------------------------------------------------------------------
# link condition of plans and simulations
# --------------------------------------------------------------------------------------------


def check_plan_connected(
    positions: np.ndarray,
    targets: np.ndarray,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
) -> PropertyVerdict:
    """The planned targets form one connected network under ``link_model`` (constraint of P1).

    Details: clusters of the targets, the largest displacement max_i ||target_i - p_i|| (J_s of
    P1 in metres) and the link margin ``range - bottleneck`` (bottleneck = longest edge of a
    Euclidean MST of the targets; connected under a threshold model iff the margin is >= 0).
    """
    start = np.asarray(positions, dtype=float)
    goal = np.asarray(targets, dtype=float)
    if goal.shape != start.shape or goal.ndim != 2 or goal.shape[1] != 3:
        raise InvalidParameterError(
            parameter_message(
                "targets", "check_plan_connected", f"an array of shape {start.shape}", f"shape {goal.shape}"
            )
        )
    if not np.all(np.isfinite(goal)):
        return PropertyVerdict(
            "plan-connected",
            False,
            {"finite": False, "n": goal.shape[0]},
            {"targets": np.where(np.isfinite(goal), goal, 0.0)},
        )
    clusters = number_of_clusters(goal, link_model)
    bottleneck = min_virtual_distance(goal) if goal.shape[0] >= 2 else 0.0
    holds = clusters <= 1
    details = {
        "clusters": clusters,
        "J_s_m": float(np.linalg.norm(goal - start, axis=1).max()) if goal.size else 0.0,
        "bottleneck": bottleneck,
        "link_margin": float(link_model.range - bottleneck),
        "n": goal.shape[0],
        "finite": True,
    }
    counter = None if holds else {"targets": goal, "clusters": clusters}
    return PropertyVerdict("plan-connected", holds, details, counter)


def _alive_per_step(result: Any, steps: int, n: int) -> np.ndarray:
    """Membership of I_t at each step, rebuilt from ``events`` (destroyed from their step on)."""
    alive = np.ones((steps, n), dtype=bool)
    events = getattr(result, "events", None)
    if events:
        for step, indices in events:
            if len(indices):
                alive[int(step):, np.asarray(indices, dtype=int)] = False
    else:
        alive[:] = np.asarray(result.alive, dtype=bool)[None, :]
    return alive


def check_reported_js(
    simulation_result: Any,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    speed: float | None = None,
    rtol: float = 1e-9,
) -> PropertyVerdict:
    """Recompute what a :class:`usnet_opt.sim.simulator.SimulationResult` reports and compare.

    Uses the fields ``clusters_per_step``, ``healed``, ``steps_to_connect``,
    ``J_s_m``, ``trajectory`` ((T + 1, N, 3), required), ``alive`` (final
    membership) and, when present, ``events``, ``remaining_per_step``, ``J_c`` and ``horizon``.

    Checked: the cluster count of the alive UAVs of each recorded frame under ``link_model``;
    ``healed`` iff some C_t = 1; ``steps_to_connect`` is the first t with C_t = 1;
    ``J_s_m`` (J_s of P1) equals max over alive UAVs of ||p_i(t_heal) - p_i(0)||;
    J_c = (1/T) #{t >= 1: C_t = 1}; no alive UAV moves more than ``speed`` per step (if given).
    For general UEDs (events after t = 0) the simulator reports no J_s; then only the cluster
    trace, J_c and the speed are checked.

    Raises
    ------
    InvalidParameterError
        When the result has no trajectory.
    """
    trajectory = getattr(simulation_result, "trajectory", None)
    if trajectory is None:
        raise InvalidParameterError(
            parameter_message("simulation_result", "check_reported_js", "a result with a recorded trajectory", None)
        )
    trajectory = np.asarray(trajectory, dtype=float)
    frames, n = trajectory.shape[0], trajectory.shape[1]
    reported = np.asarray(simulation_result.clusters_per_step, dtype=int)
    alive = _alive_per_step(simulation_result, frames, n)
    recomputed = np.array(
        [number_of_clusters(trajectory[t][alive[t]], link_model) if alive[t].any() else 0 for t in range(frames)]
    )
    problems: list[str] = []
    if reported.shape != recomputed.shape or not np.array_equal(reported, recomputed):
        problems.append("clusters_per_step")
    connected_steps = np.flatnonzero(recomputed == 1)
    general = any(int(step) > 0 for step, _ in (getattr(simulation_result, "events", None) or []))
    first = int(connected_steps[0]) if connected_steps.size else None
    js_expected: float | None = None
    if not general:
        if bool(simulation_result.healed) != (first is not None):
            problems.append("healed")
        if simulation_result.steps_to_connect != first:
            problems.append("steps_to_connect")
        if first is not None:
            final_alive = alive[first]
            moved = trajectory[first][final_alive] - trajectory[0][final_alive]
            js_expected = float(np.linalg.norm(moved, axis=1).max())
            got = simulation_result.J_s_m
            if got is None or abs(float(got) - js_expected) > rtol * max(js_expected, 1.0):
                problems.append("J_s_m")
        elif simulation_result.J_s_m is not None:
            problems.append("J_s_m")
    horizon = getattr(simulation_result, "horizon", frames - 1)
    jc_expected = float(np.count_nonzero(recomputed[1:] == 1)) / horizon if horizon else 0.0
    jc = getattr(simulation_result, "J_c", None)
    if jc is not None and abs(float(jc) - jc_expected) > 1e-12:
        problems.append("J_c")
    remaining = getattr(simulation_result, "remaining_per_step", None)
    if remaining is not None and not np.array_equal(np.asarray(remaining), alive.sum(axis=1)):
        problems.append("remaining_per_step")
    step_lengths = np.linalg.norm(np.diff(trajectory, axis=0), axis=2)
    moving = alive[1:] & alive[:-1]
    fastest = float(step_lengths[moving].max()) if moving.any() else 0.0
    if speed is not None and fastest > speed * (1.0 + 1e-9):
        problems.append("speed")
    holds = not problems
    details = {
        "frames": frames,
        "n": n,
        "steps_to_connect": first,
        "reported_steps_to_connect": simulation_result.steps_to_connect,
        "J_s_m": js_expected,
        "reported_J_s_m": simulation_result.J_s_m,
        "J_c": jc_expected,
        "fastest_step_m": fastest,
        "general_ued": general,
        "mismatches": ",".join(problems),
    }
    counter = None
    if not holds:
        mismatch = np.flatnonzero(reported != recomputed) if reported.shape == recomputed.shape else np.arange(0)
        counter = {"fields": problems, "first_cluster_mismatch_step": int(mismatch[0]) if mismatch.size else None}
    return PropertyVerdict("simulation-reports-match-trajectory", holds, details, counter)


# --------------------------------------------------------------------------------------------
# Algorithm 1 and the eigenvalue count
# --------------------------------------------------------------------------------------------


def check_algorithm_1(positions: np.ndarray, *, tolerance: float = 1e-9) -> PropertyVerdict:
    """Algorithm 1 returns the minimum connecting virtual distance.

    Holds when the literal Algorithm 1 equals the MST bottleneck (relative ``tolerance``), the
    threshold graph at d_min is connected, and at d_min (1 - 1e-9) it is not (when d_min > 0).
    """
    x = np.asarray(positions, dtype=float)
    literal = min_virtual_distance_literal(x)
    fast = min_virtual_distance(x)
    connected_at = is_connected(x, DistanceThreshold(fast)) if fast > 0 else True
    below = fast * (1.0 - 1e-9)
    disconnected_below = (not is_connected(x, DistanceThreshold(below))) if below > 0 else True
    agree = abs(literal - fast) <= tolerance * max(fast, 1.0)
    holds = agree and connected_at and disconnected_below
    details = {
        "literal": literal,
        "mst_bottleneck": fast,
        "difference": abs(literal - fast),
        "connected_at_d_min": connected_at,
        "disconnected_below": disconnected_below,
        "n": x.shape[0],
    }
    counter = None if holds else {"positions": x, "literal": literal, "mst_bottleneck": fast}
    return PropertyVerdict("algorithm-1-minimum-connecting-distance", holds, details, counter)


def _eig_reference_count(adjacency_matrix: np.ndarray, tolerance: float) -> int:
    # The published code: numpy.linalg.eig (general solver) on the dense Laplacian, count the
    # eigenvalues below the tolerance (real parts; the solver returns real values here).
    values = np.linalg.eig(laplacian(np.asarray(adjacency_matrix, dtype=float)))[0]
    return int(np.count_nonzero(np.real(values) < tolerance))


def check_eigen_cluster_count(
    adjacency_matrix: np.ndarray | sparse.spmatrix,
    *,
    tolerance: float = 1e-6,
    solver: str = "eigvalsh",
) -> PropertyVerdict:
    """The paper's count of zero eigenvalues (below ``tolerance``) equals the number of
    connected components.

    ``solver`` is "eigvalsh" (the core's :func:`usnet_opt.graph.eigen_cluster_count`) or "eig"
    (the reference code's ``numpy.linalg.eig``). ``details['spectral_gap']`` is the smallest non-zero
    Laplacian eigenvalue (the weakest cluster's algebraic connectivity): the count is right
    while ``spectral_gap >= tolerance``.
    """
    if solver not in ("eigvalsh", "eig"):
        raise InvalidParameterError(
            parameter_message("solver", "check_eigen_cluster_count", "'eigvalsh' or 'eig'", solver)
        )
    dense = adjacency_matrix.toarray() if sparse.issparse(adjacency_matrix) else np.asarray(adjacency_matrix)
    components = int(csgraph.connected_components(sparse.csr_matrix(dense), directed=False)[0]) if dense.size else 0
    if solver == "eigvalsh":
        count = eigen_cluster_count(dense, tolerance=tolerance)
    else:
        count = _eig_reference_count(dense, tolerance)
    spectrum = np.linalg.eigvalsh(laplacian(dense.astype(float))) if dense.size else np.zeros(0)
    gap = float(spectrum[components]) if components < spectrum.size else math.inf
    holds = count == components
    details = {"eigen_count": count, "components": components, "spectral_gap": gap, "tolerance": tolerance,
               "solver": solver, "n": int(dense.shape[0])}
    counter = None if holds else {"n": int(dense.shape[0]), "eigen_count": count, "components": components, "spectral_gap": gap}
    return PropertyVerdict(f"eigen-count-equals-components-{solver}", holds, details, counter)


def path_eigen_break_size(tolerance: float = 1e-6) -> int:
    """Smallest m with lambda_2(P_m) = 2 (1 - cos(pi/m)) < ``tolerance`` (exact arithmetic).

    By Fiedler's bound a(G) >= 2 (1 - cos(pi/n)) for every connected graph on n vertices
    (equality for the path), so no connected graph with fewer vertices is miscounted, up to
    rounding: 3142 for tolerance 1e-6.
    """
    if not 0 < tolerance < 4:
        raise InvalidParameterError(parameter_message("tolerance", "path_eigen_break_size", "in (0, 4)", tolerance))
    lam = lambda m: 2.0 * (1.0 - math.cos(math.pi / m))  # noqa: E731
    m = max(2, int(math.floor(math.pi / math.acos(1.0 - tolerance / 2.0))))
    while m > 2 and lam(m - 1) < tolerance:
        m -= 1
    while lam(m) >= tolerance:
        m += 1
    return m


def _path_adjacency(m: int) -> np.ndarray:
    matrix = np.zeros((m, m), dtype=bool)
    index = np.arange(m - 1)
    matrix[index, index + 1] = True
    matrix[index + 1, index] = True
    return matrix


def find_path_eigen_break(
    tolerance: float = 1e-6, *, solver: str = "eigvalsh", low: int = 2, high: int | None = None
) -> PropertyVerdict:
    """Smallest path length m whose eigen count (with ``solver``) exceeds 1, by bisection on
    [low, high] (the count is monotone in m). Compares it with :func:`path_eigen_break_size`.

    ``holds`` is that the numerical break equals the exact one.
    """
    exact = path_eigen_break_size(tolerance)
    high = high if high is not None else exact + 2

    def broken(m: int) -> bool:
        return not check_eigen_cluster_count(_path_adjacency(m), tolerance=tolerance, solver=solver).holds

    lo, hi = low, high
    if not broken(hi):
        details = {"exact": exact, "found": None, "high": hi, "solver": solver}
        return PropertyVerdict("eigen-count-path-break", False, details)
    while lo < hi:
        middle = (lo + hi) // 2
        if broken(middle):
            hi = middle
        else:
            lo = middle + 1
    details = {"exact": exact, "found": lo, "tolerance": tolerance, "solver": solver,
               "lambda_2_at_break": 2.0 * (1.0 - math.cos(math.pi / lo))}
    return PropertyVerdict("eigen-count-path-break", lo == exact, details)


# --------------------------------------------------------------------------------------------
# The centre bound (equ:center) of Sec. IV-C
# --------------------------------------------------------------------------------------------


def check_centre_bound(
    true_positions: np.ndarray,
    believed_positions: np.ndarray,
    true_alive: np.ndarray,
    believed_alive: np.ndarray,
    same_cluster: np.ndarray,
) -> PropertyVerdict:
    """The bound (equ:center): varpi = ||c - c_hat|| <= b1 + b2.

    Inputs are per UAV (N rows): true positions, RUAV i's believed positions p_hat, the true
    I_t, RUAV i's believed set I_hat (a superset of I_t, Sec. IV-C) and its cluster C_{i,t}
    (where p_hat = p). The tightest constants of the paper's conditions are used:
    b1 = max_{I ^ I_hat \\ C} ||p_hat - p|| and b2 = ||(1/|I_hat|) sum_{I_hat \\ I} p_hat||.

    The paper's bound is not translation invariant (b2 depends on the origin) and uses
    1/|I| ~ 1/|I_hat|; the exact identity
    c_hat - c = (1/|I_hat|)[sum_{I} (p_hat - p) + sum_{I_hat \\ I} (p_hat - c)] gives the
    correct bound ``corrected`` = (|I \\ C| b1 + sum_{I_hat \\ I} ||p_hat - c||) / |I_hat|,
    reported in ``details`` (it always holds).
    """
    p = np.asarray(true_positions, dtype=float)
    q = np.asarray(believed_positions, dtype=float)
    real = np.asarray(true_alive, dtype=bool)
    believed = np.asarray(believed_alive, dtype=bool) | real
    cluster = np.asarray(same_cluster, dtype=bool) & real
    q = np.where(cluster[:, None], p, q)
    centre = p[real].mean(axis=0)
    centre_hat = q[believed].mean(axis=0)
    varpi = float(np.linalg.norm(centre - centre_hat))
    others = real & ~cluster
    false = believed & ~real
    b1 = float(np.linalg.norm(q[others] - p[others], axis=1).max()) if others.any() else 0.0
    n_hat = int(believed.sum())
    b2 = float(np.linalg.norm(q[false].sum(axis=0)) / n_hat) if false.any() else 0.0
    corrected = (others.sum() * b1 + float(np.linalg.norm(q[false] - centre, axis=1).sum())) / n_hat
    holds = varpi <= (b1 + b2) * (1.0 + 1e-12) + 1e-12
    details = {
        "varpi": varpi,
        "b1": b1,
        "b2": b2,
        "paper_bound": b1 + b2,
        "corrected_bound": float(corrected),
        "corrected_holds": bool(varpi <= corrected * (1 + 1e-12) + 1e-12),
        "n_true": int(real.sum()),
        "n_believed": n_hat,
    }
    counter = None
    if not holds:
        counter = {"true_positions": p, "believed_positions": q, "true_alive": real, "believed_alive": believed}
    return PropertyVerdict("centre-bound-b1-plus-b2", holds, details, counter)
