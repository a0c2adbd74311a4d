"""Nonlinear models of problem P1 with CasADi: IPOPT on a fixed topology, Bonmin on the MINLP.

:func:`solve_nlp` (IPOPT). On a given spanning topology T (by default the tree of the improved
tree-SOCP plan, which is also the starting point)::

    min s  s.t.  ||x_i - p_i||^2 <= s            (J_s = sqrt(s); same minimisers as min t)
                 CLEC(||x_i - x_j||) holds        ((i, j) in T)

For a :class:`usnet_opt.links.CLECLink` the link condition is the exact CLEC of eq. (CL),

    10 alpha log10(4 pi l f_c / v_c) + p_xi(l) <= P + G_1 + G_2 - P_0,

written in log space so that nothing overflows: with B = budget - delta,
``l <= r_B`` (the path-loss-only distance where the path loss reaches B, as a squared-distance
constraint) and ``log(B - L(l)) - log p_xi(l) >= 0``, where log p_xi is the closed form of
:func:`usnet_opt.channel.small_scale_term_log` and log I0 uses Abramowitz & Stegun 9.8.1/9.8.2
(error of log I0 below 5e-7, measured against scipy; CasADi has no Bessel function). delta = 1e-5 dB covers that
error, so plans pass the exact re-check. Small-scale forms: ``"rician"`` (the useful one: the
term is below 0.2 dB and the range is 114.7 m), ``"printed"`` (the term as printed is about
exp(990) at 100 m, so the CLEC only holds below 0.86 m; the log form keeps the model finite but
the answer is essentially "gather within 0.86 m"), and ``"none"``. For any other link model
(the 120 m threshold) the condition is ``||x_i - x_j||^2 <= R'^2`` with the shrunk range of
:func:`solvers.tree_socp.shrunk_range`.

IPOPT is a local method: its answer is a local optimum of the fixed-topology NLP (the result
says so in ``local_optimum``), never certified except by the lower bound.

:func:`solve_minlp` (Bonmin, small n). The exact MINLP over all candidate pairs, convex in its
continuous relaxation: binaries y_ij, ``||x_i - x_j||^2 <= R'^2 + M_ij (1 - y_ij)`` with
M_ij = (d_ij + 2U)^2 - R'^2, the single-commodity flow of :mod:`solvers.misocp`, and
``||x_i - p_i||^2 <= s``. Bonmin's branch-and-bound (B-BB) is exact for convex MINLPs, but
CasADi does not expose its dual bound, so the reported bound is the certified one of
:mod:`solvers.bounds`. The link condition is the distance form with R = the link model's
``range`` (the CLEC holds at every distance up to it).
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from typing import Any

import numpy as np

from usnet_opt._validation import as_positions, check_int, check_positive
from usnet_opt.errors import InvalidParameterError, SolverError, SolverUnavailableError, TooFewUAVsError
from usnet_opt.errors import parameter_message
from usnet_opt.graph import is_connected
from usnet_opt.links import DEFAULT_LINK_MODEL, CLECLink, DistanceThreshold, LinkModel
from usnet_opt.params import ChannelParameters

from solvers.output_capture import captured_descriptor, read_text
from solvers.result import MinlpDetails, NlpDetails, SolverResult, Status, finalize
from solvers.tree_socp import check_edges, connected_result, improved_tree_socp, shrunk_range, solve_tree_socp

__all__ = ["log_i0", "clec_log_margin", "solve_nlp", "solve_minlp", "CLEC_SAFETY_DB"]

#: Margin (dB) kept on the CLEC inside the NLP; covers the I0 approximation (module doc).
CLEC_SAFETY_DB = 1e-5

_SMALL = (1.0, 3.5156229, 3.0899424, 1.2067492, 0.2659732, 0.0360768, 0.0045813)
_LARGE = (0.39894228, 0.01328592, 0.00225319, -0.00157565, 0.00916281, -0.02057706, 0.02635537, -0.01647633, 0.00392377)


def _casadi():
    try:
        import casadi
    except ImportError as exc:  # pragma: no cover - casadi is a declared dependency
        raise SolverUnavailableError("The NLP needs CasADi; install it with `pip install casadi`.") from exc
    return casadi


def _require_solver(name: str) -> Any:
    casadi = _casadi()
    if not casadi.has_nlpsol(name):
        raise SolverUnavailableError(f"The NLP solver {name!r} is not available in this CasADi build ({casadi.__version__}).")
    return casadi


def _horner(coefficients: tuple[float, ...], value: Any) -> Any:
    result = coefficients[-1]
    for coefficient in coefficients[-2::-1]:
        result = result * value + coefficient
    return result


def log_i0(x: Any) -> Any:
    """log I0(x) for x >= 0 (Abramowitz & Stegun 9.8.1 below 3.75, 9.8.2 above), CasADi or NumPy.

    Examples
    --------
    >>> from scipy.special import i0
    >>> bool(abs(log_i0(np.array([0.5, 3.0, 10.0, 240.0]))[:3] - np.log(i0([0.5, 3.0, 10.0]))).max() < 1e-6)
    True
    """
    if isinstance(x, np.ndarray) or np.isscalar(x):
        module, where = np, np.where
        small_x, large_x = np.minimum(x, 3.75), np.maximum(x, 3.75)
    else:
        module = _casadi()
        where = module.if_else
        # Clamp each branch to its own domain so the branch not taken stays finite.
        small_x, large_x = module.fmin(x, 3.75), module.fmax(x, 3.75)
    u = (small_x / 3.75) ** 2
    v = 3.75 / large_x
    # Horner's rule: powers u**0 would give 0 * inf = NaN in CasADi's derivatives at u = 0.
    small = _horner(_SMALL, u)
    large = _horner(_LARGE, v)
    return where(x < 3.75, module.log(small), large_x - 0.5 * module.log(large_x) + module.log(large))


def _small_scale_log(distance: Any, channel: ChannelParameters, form: str, casadi: Any) -> Any:
    sigma2 = channel.scattered_power
    rho2 = channel.dominant_power
    argument = 2.0 * channel.rice_factor * distance if form == "printed" else distance * math.sqrt(rho2) / sigma2
    return casadi.log(distance / sigma2) - (distance**2 + rho2) / (2.0 * sigma2) + log_i0(argument)


def _path_loss(distance: Any, channel: ChannelParameters, casadi: Any) -> Any:
    return (
        10.0
        * channel.path_loss_exponent
        * casadi.log10(4.0 * math.pi * distance * channel.carrier_frequency_hz / channel.speed_of_light_m_s)
    )


def _path_loss_distance(budget_db: float, channel: ChannelParameters) -> float:
    return float(
        10.0 ** (budget_db / (10.0 * channel.path_loss_exponent))
        * channel.speed_of_light_m_s
        / (4.0 * math.pi * channel.carrier_frequency_hz)
    )


def clec_log_margin(distance: Any, channel: ChannelParameters = ChannelParameters(), *, form: str = "rician") -> Any:
    """log(B - L(l)) - log p_xi(l), B = budget - CLEC_SAFETY_DB: >= 0 iff the CLEC holds with margin.

    Valid where L(l) < B; the NLP enforces that separately as a distance bound.
    """
    casadi = _casadi()
    budget = channel.link_budget_db - CLEC_SAFETY_DB
    # The floor keeps log finite where the path loss alone breaks the budget (excluded by the
    # separate distance bound); 1e-300 would overflow the second derivative to inf * 0 = NaN.
    head = casadi.fmax(budget - _path_loss(distance, channel, casadi), 1e-12)
    return casadi.log(head) - _small_scale_log(distance, channel, form, casadi)


def _prepare(positions: np.ndarray, owner: str, time_limit: float | None) -> tuple[np.ndarray, float | None]:
    positions = as_positions(positions, owner)
    if positions.shape[0] < 2:
        raise TooFewUAVsError(parameter_message("positions", owner, "at least 2 UAVs", f"{positions.shape[0]} UAVs"))
    if time_limit is not None:
        time_limit = check_positive(time_limit, "time_limit", owner)
    return positions, time_limit


#: IPOPT's ``return_status`` onto the shared status. An iteration limit still leaves a plan
#: that the re-check judges; a word not listed is an error only when no re-checked plan is left
#: (:func:`_ipopt_status`).
_IPOPT_STATUS_MAP: dict[str, Status] = {
    "Maximum_WallTime_Exceeded": Status.TIME_LIMIT,
    "Maximum_CpuTime_Exceeded": Status.TIME_LIMIT,
    "Solve_Succeeded": Status.FEASIBLE,
    "Solved_To_Acceptable_Level": Status.FEASIBLE,
    "Maximum_Iterations_Exceeded": Status.FEASIBLE,
    "Infeasible_Problem_Detected": Status.INFEASIBLE,
}


def _ipopt_status(word: str, *, has_plan: bool) -> Status:
    """The shared status of IPOPT's ``return_status`` (``has_plan``: a re-checked plan exists)."""
    return _IPOPT_STATUS_MAP.get(word, Status.FEASIBLE if has_plan else Status.ERROR)


def solve_nlp(
    positions: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    edges: np.ndarray | None = None,
    start: np.ndarray | None = None,
    time_limit: float | None = 60.0,
    max_iterations: int = 3000,
    tolerance: float = 1e-8,
) -> SolverResult:
    """IPOPT on P1 with a fixed topology and the exact CLEC (module doc).

    Parameters
    ----------
    positions : array (n, 3), n >= 2
    link_model : LinkModel
        A :class:`CLECLink` gives the CLEC constraints; any other model its range as a distance
        constraint.
    edges : array (m, 2), optional
        The topology (connecting all UAVs). Default: the tree of :func:`improved_tree_socp`.
    start : array (n, 3), optional
        Starting point. Default: the tree-SOCP plan on ``edges`` with R = the model's range.
    time_limit : float, optional
        IPOPT's wall-time limit in seconds (> 0).
    max_iterations : int
    tolerance : float
        IPOPT's ``tol``.

    Returns
    -------
    SolverResult
        The better of IPOPT's point and the start, when it passes the re-check;
        ``local_optimum`` is True (IPOPT's answer is a local optimum), ``time_limit`` when
        IPOPT ran out of time.
    """
    begin = time.perf_counter()
    positions, time_limit = _prepare(positions, "solve_nlp", time_limit)
    max_iterations = check_int(max_iterations, "max_iterations", "solve_nlp", minimum=1)
    tolerance = check_positive(tolerance, "tolerance", "solve_nlp")
    casadi = _require_solver("ipopt")
    if is_connected(positions, link_model):
        return connected_result(positions, link_model=link_model, formulation="nlp", start=begin)
    from solvers.bounds import best_lower_bound

    bound, bound_name = best_lower_bound(positions, link_model=link_model)
    edges, start = _nlp_start(positions, link_model, edges, start, bound)
    problem, lower, upper, condition = _nlp_problem(casadi, positions, edges, link_model)
    options: dict[str, Any] = {
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": max_iterations,
        "ipopt.tol": tolerance,
        "ipopt.file_print_level": 5,
    }
    if time_limit is not None:
        options["ipopt.max_wall_time"] = max(time_limit - (time.perf_counter() - begin), 1e-2)
    x0 = np.concatenate([start.ravel(order="F"), [float(np.sum((start - positions) ** 2, axis=1).max())]])
    values, stats, log = _run_ipopt(casadi, problem, options, x0=x0, lbg=np.concatenate(lower),
                                    ubg=np.concatenate(upper), variables=3 * positions.shape[0] + 1)
    ipopt_status = str(stats.get("return_status", "unknown"))
    plan, status, source = _nlp_answer(positions, values, start, ipopt_status, link_model)
    return finalize(
        positions,
        plan,
        link_model=link_model,
        status=status,
        lower_bound=bound,
        wall_time_s=time.perf_counter() - begin,
        solver="IPOPT",
        formulation="nlp",
        log=log,
        local_optimum=True,
        lower_bound_name=bound_name,
        details=NlpDetails(
            ipopt_status=ipopt_status,
            iterations=int(stats.get("iter_count", -1)),
            link_condition=condition,
            plan_source=source,
            start_J_s_m=float(np.linalg.norm(start - positions, axis=1).max()),
            edges=edges.tolist(),
            note="IPOPT's answer is a local optimum of the fixed-topology NLP",
        ),
    )


def _nlp_start(positions: np.ndarray, link_model: LinkModel, edges: np.ndarray | None, start: np.ndarray | None,
               bound: float) -> tuple[np.ndarray, np.ndarray]:
    """The NLP's topology and starting point: the given ones, else the tree-SOCP plan's.

    The starting plan keeps the links within a range where the NLP's constraints (including the
    CLEC safety margin) hold strictly, so IPOPT starts feasible.
    """
    n = positions.shape[0]
    start_model: LinkModel = link_model
    if isinstance(link_model, CLECLink):
        reach = _path_loss_distance(link_model.channel.link_budget_db - 2.0 * CLEC_SAFETY_DB, link_model.channel)
        start_model = DistanceThreshold(min(reach, link_model.range))
    if edges is None:
        base = improved_tree_socp(positions, link_model=start_model, lower_bound=bound)
        edges = np.asarray(base.details.edges, dtype=int)
    else:
        edges = check_edges(edges, n, "solve_nlp")
        base = solve_tree_socp(positions, edges, link_model=start_model, lower_bound=bound)
    if start is None:
        start = base.targets
    start = as_positions(start, "solve_nlp", name="start")
    if start.shape != positions.shape:
        raise InvalidParameterError(parameter_message("start", "solve_nlp", f"of shape {positions.shape}", start.shape))
    return edges, start


def _nlp_problem(casadi: Any, positions: np.ndarray, edges: np.ndarray,
                 link_model: LinkModel) -> tuple[dict[str, Any], list[np.ndarray], list[np.ndarray], str]:
    """CasADi's NLP: min s with ||x_i - p_i||^2 <= s and the link condition on ``edges``;
    the constraints' bounds and the link condition in words."""
    n = positions.shape[0]
    x = casadi.SX.sym("x", n, 3)
    s = casadi.SX.sym("s")
    displacement = casadi.sum2((x - casadi.DM(positions)) ** 2) - s  # <= 0
    offsets = x[edges[:, 0].tolist(), :] - x[edges[:, 1].tolist(), :]
    squared = casadi.sum2(offsets**2)
    constraints = [displacement]
    lower = [-casadi.inf * np.ones(n)]
    upper = [np.zeros(n)]
    if isinstance(link_model, CLECLink):
        channel, form = link_model.channel, link_model.form
        reach = _path_loss_distance(channel.link_budget_db - CLEC_SAFETY_DB, channel)
        constraints.append(squared - reach**2)
        lower.append(-casadi.inf * np.ones(len(edges)))
        upper.append(np.zeros(len(edges)))
        if form != "none":
            distance = casadi.sqrt(squared + 1e-12)
            constraints.append(clec_log_margin(distance, channel, form=form))
            lower.append(np.zeros(len(edges)))
            upper.append(casadi.inf * np.ones(len(edges)))
        condition = f"CLEC ({form} small-scale term, log-space form, margin {CLEC_SAFETY_DB} dB)"
    else:
        radius = shrunk_range(link_model.range)
        constraints.append(squared - radius**2)
        lower.append(-casadi.inf * np.ones(len(edges)))
        upper.append(np.zeros(len(edges)))
        condition = f"distance <= {radius!r} m (shrunk range of {link_model.range} m)"
    variables = casadi.vertcat(casadi.reshape(x, -1, 1), s)
    return {"x": variables, "f": s, "g": casadi.vertcat(*constraints)}, lower, upper, condition


def _run_ipopt(casadi: Any, problem: dict[str, Any], options: dict[str, Any], *, x0: np.ndarray, lbg: np.ndarray,
               ubg: np.ndarray, variables: int) -> tuple[np.ndarray, dict[str, Any], str]:
    """IPOPT on ``problem`` (positions free, s >= 0): its variables' values, its stats and its log."""
    with tempfile.TemporaryDirectory() as folder:
        log_path = os.path.join(folder, "ipopt.log")
        solver = casadi.nlpsol("p1_nlp", "ipopt", problem, {**options, "ipopt.output_file": log_path})
        try:
            answer = solver(
                x0=x0,
                lbg=lbg,
                ubg=ubg,
                lbx=np.r_[-np.inf * np.ones(variables - 1), 0.0],
                ubx=np.inf * np.ones(variables),
            )
        except RuntimeError as exc:
            raise SolverError(f"IPOPT failed on the P1 NLP: {exc}") from exc
        stats = solver.stats()
        log = read_text(log_path)
    return np.asarray(answer["x"]).ravel(), stats, log


def _nlp_answer(positions: np.ndarray, values: np.ndarray, start: np.ndarray, ipopt_status: str,
                link_model: LinkModel) -> tuple[np.ndarray, Status, str]:
    """The better of IPOPT's point and the start that passes the re-check, its status and source."""
    n = positions.shape[0]
    targets = values[: 3 * n].reshape((n, 3), order="F")
    candidates = []
    if np.all(np.isfinite(targets)) and is_connected(targets, link_model):
        candidates.append((float(np.linalg.norm(targets - positions, axis=1).max()), targets, "ipopt"))
    if is_connected(start, link_model):
        candidates.append((float(np.linalg.norm(start - positions, axis=1).max()), start, "start"))
    status = _ipopt_status(ipopt_status, has_plan=bool(candidates))
    chosen = min(candidates, key=lambda item: item[0]) if candidates else (math.nan, targets, "ipopt")
    if chosen[2] == "start" and status in (Status.INFEASIBLE, Status.ERROR):
        # IPOPT failed, but the (re-checked) starting plan is a valid answer.
        status = Status.FEASIBLE
    return chosen[1], status, chosen[2]


#: Bonmin's ``return_status`` (upper-cased) onto the shared status, with every word naming a
#: limit read as ``time_limit`` (:func:`_bonmin_status`).
_BONMIN_STATUS_MAP: dict[str, Status] = {"SUCCESS": Status.FEASIBLE, "SOLVE_SUCCEEDED": Status.FEASIBLE}


def _bonmin_status(word: str, *, plan_from_bonmin: bool) -> Status:
    """The shared status of Bonmin's ``return_status``.

    Bonmin's own failure (it may wrongly report "INFEASIBLE" after numerical trouble in its
    NLPs) still leaves the re-checked heuristic plan as a valid answer when that plan is the one
    returned (``plan_from_bonmin`` False): ``feasible`` then.
    """
    word = word.upper()
    if "LIMIT" in word or "TIME" in word:
        return Status.TIME_LIMIT
    if not plan_from_bonmin:
        return Status.FEASIBLE
    return _BONMIN_STATUS_MAP.get(word, Status.ERROR)


def solve_minlp(
    positions: np.ndarray,
    *,
    link_model: LinkModel = DEFAULT_LINK_MODEL,
    time_limit: float | None = 60.0,
    max_uavs: int = 12,
) -> SolverResult:
    """Bonmin (through CasADi) on the convex MINLP of P1 (module doc); for small n only.

    Parameters
    ----------
    positions : array (n, 3), 2 <= n <= ``max_uavs``
    link_model : LinkModel
        Its ``range`` is R.
    time_limit : float, optional
        Bonmin's time limit in seconds (> 0).
    max_uavs : int
        Refuse larger instances (Bonmin slows quickly).

    Notes
    -----
    Measured on this machine (random 6-UAV instances against :func:`solvers.misocp.solve_misocp`):
    Bonmin sometimes reports ``INFEASIBLE`` on this always-feasible model (the heuristic plan
    is then returned), sometimes stops at ``SUCCESS`` above the MISOCP optimum (230.7 m vs
    228.9 m), and overran a 20 s ``bonmin.time_limit`` by minutes of wall time. Treat it as an
    alternative heuristic, not as a certificate; its status is never ``optimal`` unless the
    certified bound closes the gap.

    Raises
    ------
    SolverUnavailableError
        When this CasADi build has no Bonmin plugin.
    """
    begin = time.perf_counter()
    positions, time_limit = _prepare(positions, "solve_minlp", time_limit)
    max_uavs = check_int(max_uavs, "max_uavs", "solve_minlp", minimum=2)
    n = positions.shape[0]
    if n > max_uavs:
        raise InvalidParameterError(parameter_message("positions", "solve_minlp", f"at most {max_uavs} UAVs", f"{n} UAVs"))
    casadi = _require_solver("bonmin")
    if is_connected(positions, link_model):
        return connected_result(positions, link_model=link_model, formulation="minlp", start=begin)
    from solvers.bounds import best_lower_bound
    from solvers.misocp import candidate_pairs

    bound, bound_name = best_lower_bound(positions, link_model=link_model)
    heuristic = improved_tree_socp(positions, link_model=link_model, lower_bound=bound)
    upper = heuristic.J_s_m * (1.0 + 1e-7) + 1e-7
    pairs, distances = candidate_pairs(positions, link_range=link_model.range, upper_bound=upper)
    model = _minlp_model(casadi, positions, link_model, pairs, distances, bound=bound, upper=upper)
    options: dict[str, Any] = {
        "discrete": model.pop("discrete"),
        "print_time": False,
        "bonmin.algorithm": "B-BB",
        "bonmin.bb_log_level": 0,
        "bonmin.nlp_log_level": 0,
    }
    if time_limit is not None:
        options["bonmin.time_limit"] = max(time_limit - (time.perf_counter() - begin), 1e-2)
    try:
        solver = casadi.nlpsol("p1_minlp", "bonmin", model.pop("problem"), options)
    except RuntimeError as exc:
        raise SolverUnavailableError(f"Bonmin could not be created through CasADi: {exc}") from exc
    x0 = _minlp_start(positions, pairs, heuristic, upper)
    with tempfile.TemporaryDirectory() as folder:
        log_path = os.path.join(folder, "bonmin.log")
        try:
            with captured_descriptor(1, log_path):
                answer = solver(x0=x0, **model)
        except RuntimeError as exc:
            raise SolverError(f"Bonmin failed on the P1 MINLP: {exc}") from exc
        log = read_text(log_path)
    stats = solver.stats()
    bonmin_status = str(stats.get("return_status", "unknown"))
    values = np.asarray(answer["x"]).ravel()
    targets = values[: 3 * n].reshape((n, 3), order="F")
    chosen_pairs = pairs[values[3 * n + 1 : 3 * n + 1 + len(pairs)] > 0.5]
    candidates = [(heuristic.J_s_m, heuristic.targets, "tree-socp heuristic")]
    if np.all(np.isfinite(targets)) and is_connected(targets, link_model):
        candidates.append((float(np.linalg.norm(targets - positions, axis=1).max()), targets, "bonmin"))
    _, plan, source = min(candidates, key=lambda item: item[0])
    status = _bonmin_status(bonmin_status, plan_from_bonmin=source == "bonmin")
    return finalize(
        positions,
        plan,
        link_model=link_model,
        status=status,
        lower_bound=bound,
        wall_time_s=time.perf_counter() - begin,
        solver="BONMIN",
        formulation="minlp",
        log=log or f"bonmin return_status={bonmin_status}",
        lower_bound_name=bound_name,
        details=MinlpDetails(
            bonmin_status=bonmin_status,
            plan_source=source,
            bonmin_tree=chosen_pairs.tolist(),
            note="Bonmin B-BB is exact for this convex MINLP but exposes no dual bound; the bound is certified by solvers.bounds",
        ),
    )


def _minlp_model(casadi: Any, positions: np.ndarray, link_model: LinkModel, pairs: np.ndarray, distances: np.ndarray,
                 *, bound: float, upper: float) -> dict[str, Any]:
    """The convex MINLP of the module doc: big-M links on the candidate ``pairs`` and a
    single-commodity flow; CasADi's problem, the bounds of its constraints and variables, and
    which variables are discrete."""
    n, m = positions.shape[0], len(pairs)
    radius = 0.5 * (shrunk_range(link_model.range) + link_model.range)
    big_m = (distances + 2.0 * upper) ** 2 - radius**2 + 1e-6
    x = casadi.SX.sym("x", n, 3)
    s = casadi.SX.sym("s")
    y = casadi.SX.sym("y", m)
    f = casadi.SX.sym("f", 2 * m)
    displacement = casadi.sum2((x - casadi.DM(positions)) ** 2) - s
    offsets = x[pairs[:, 0].tolist(), :] - x[pairs[:, 1].tolist(), :]
    links = casadi.sum2(offsets**2) - radius**2 - casadi.DM(big_m) * (1 - y)
    # Arc a runs pairs[a, 0] -> pairs[a, 1] and arc a + m back: each node's outflow minus inflow
    # is one product with the node-arc incidence matrix.
    arcs = np.arange(m)
    incidence = np.zeros((n, 2 * m))
    incidence[pairs[:, 0], arcs] += 1.0
    incidence[pairs[:, 1], arcs] -= 1.0
    incidence[pairs[:, 1], arcs + m] += 1.0
    incidence[pairs[:, 0], arcs + m] -= 1.0
    supply = np.full(n, -1.0)
    supply[0] = n - 1.0
    balance = casadi.mtimes(casadi.DM(incidence), f) - casadi.DM(supply)
    capacity = f - (n - 1.0) * casadi.vertcat(y, y)
    g = casadi.vertcat(displacement, links, balance, capacity, casadi.sum1(y) - (n - 1.0))
    variables = casadi.vertcat(casadi.reshape(x, -1, 1), s, y, f)
    return {
        "problem": {"x": variables, "f": s, "g": g},
        "discrete": [False] * (3 * n + 1) + [True] * m + [False] * (2 * m),
        "lbg": np.concatenate([-np.inf * np.ones(n), -np.inf * np.ones(m), np.zeros(n), -np.inf * np.ones(2 * m), [0.0]]),
        "ubg": np.concatenate([np.zeros(n), np.zeros(m), np.zeros(n), np.zeros(2 * m), [0.0]]),
        "lbx": np.concatenate([-np.inf * np.ones(3 * n), [bound**2], np.zeros(m), np.zeros(2 * m)]),
        "ubx": np.concatenate([np.inf * np.ones(3 * n), [upper**2], np.ones(m), np.inf * np.ones(2 * m)]),
    }


def _minlp_start(positions: np.ndarray, pairs: np.ndarray, heuristic: SolverResult, upper: float) -> np.ndarray:
    """The heuristic plan and its tree (y and flows) as a feasible point of the MINLP."""
    from solvers.misocp import tree_flow_values

    n, m = positions.shape[0], len(pairs)
    start_values = tree_flow_values(pairs, np.asarray(heuristic.details.edges), n)
    y0, f0 = (np.zeros(m), np.zeros(2 * m)) if start_values is None else start_values[:2]
    return np.concatenate(
        [
            heuristic.targets.ravel(order="F"),
            [min(float(np.sum((heuristic.targets - positions) ** 2, axis=1).max()), upper**2)],
            y0,
            f0,
        ]
    )
