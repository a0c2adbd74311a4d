"""From cvxpy's conic form of the MISOCP to a PySCIPOpt model, and SCIP's answer back.

cvxpy 1.9's SCIP interface builds the SCIP model inside ``solve_via_data`` without a way to add
a starting solution or plugins, and maps SCIP's ``timelimit`` to ``OPTIMAL_INACCURATE`` (which
cvxpy users read as optimal). So the problem is compiled by cvxpy (``Problem.get_problem_data``)
and its conic data are loaded into PySCIPOpt here exactly as cvxpy's interface does it (one
auxiliary variable per cone entry, ``sum s_k^2 <= s_0^2``); the time limit, the starting
solution, SCIP's status, primal and dual bounds and gap are then read from PySCIPOpt directly,
and the solution is mapped back by :func:`solvers.misocp.formulation.recover_misocp`.

SCIP's statuses map onto the shared :class:`solvers.result.Status` through
:data:`SCIP_STATUS_MAP` and :func:`solve_status`, the one place that reads them.
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import sparse

from usnet_opt.errors import InvalidParameterError, SolverError, SolverUnavailableError, parameter_message

from solvers.output_capture import captured_descriptor, read_text
from solvers.result import Status

__all__ = [
    "SCIP_DEFAULTS",
    "SCIP_STATUS_MAP",
    "ConicModel",
    "check_solver",
    "check_scip_params",
    "compile_for_scip",
    "add_warm_start",
    "optimize",
    "read_bounds",
    "solve_status",
]

#: SCIP settings used by default. Without a cap SCIP spends whole time limits in the root
#: node adding outer-approximation cuts of the cones (thousands of rounds on n = 20).
#: Five root rounds rather than 20: with the forest propagator, on 20 seeded instances each of
#: n = 15 and n = 20 (benchmarks/bench_solvers.py's instances, 60 s), 19/20 and 19/20 were proven
#: optimal against 18/20 and 19/20 with 20 rounds.
#: The MPEC heuristic off: on the hard instances of benchmarks/bench_exact.py it took 11.7 s of a
#: 20 s round (n = 30 seed 90, t <= 104.02, two calls of IPOPT) and found nothing; without it that
#: round proved infeasibility in 7.6 s, and proof rounds (t <= optimum / (1 + 5e-5), 30 s) on 8
#: hard instances proved 6 against 5, sooner on 5 (e.g. n = 50 seed 77: 2.95 s against 15.0 s)
#: and 2.5 s later on one (n = 20 seed 94).
#: Two separation rounds per node, not one (issue 12): one made SCIP's proof rounds faster on 7
#: of 9 hard instances when measured alone (e.g. the infeasibility proof of n = 30 seed 90 took
#: 8.2 against 16.6 s), but a whole benchmark run with it (and the proof round's restarts)
#: proved 99, 98 and 100 of 100 at n = 20, 30 and 50: n = 20 seed 11, which the tree search
#: alone proves in 18-24 s (2,042 nodes), stopped its search after 1,389 nodes and ended at
#: 0.45% (benchmarks/results/bench_exact-2026-12-21-v3-sepa1.jsonl).
SCIP_DEFAULTS: dict[str, Any] = {"separating/maxroundsroot": 5, "separating/maxrounds": 2, "heuristics/mpec/freq": -1}

#: What a round's SCIP status says about the whole solve, before the gap is looked at. P1 always
#: has a plan (the heuristic's), so a round that ends cleanly leaves a feasible answer: also an
#: "infeasible" one, which is a restricted round's proof that t <= tau has no plan (a bound), and
#: the work limits other than time. Any status not listed is an error of the solver.
SCIP_STATUS_MAP: dict[str, Status] = {
    "optimal": Status.FEASIBLE,
    "gaplimit": Status.FEASIBLE,
    "infeasible": Status.FEASIBLE,
    "timelimit": Status.TIME_LIMIT,
    **{
        limit: Status.FEASIBLE
        for limit in ("nodelimit", "totalnodelimit", "stallnodelimit", "memlimit", "sollimit", "bestsollimit", "restartlimit")
    },
}


def solve_status(gap: float, gap_limit: float, *, stopped_by_time: bool, round_statuses: Iterable[str]) -> Status:
    """The shared status of a MISOCP solve from its final gap and its rounds' SCIP statuses.

    ``optimal`` when the gap is closed to ``gap_limit``; ``time_limit`` when the time ran out
    (never ``optimal``); ``feasible`` when every round ended cleanly (:data:`SCIP_STATUS_MAP`);
    ``error`` otherwise, also when no round ran.

    Examples
    --------
    >>> solve_status(0.2, 1e-4, stopped_by_time=False, round_statuses=["optimal", "timelimit"]).value
    'time_limit'
    >>> solve_status(0.0, 1e-4, stopped_by_time=True, round_statuses=[]).value
    'optimal'
    """
    mapped = [SCIP_STATUS_MAP.get(status, Status.ERROR) for status in round_statuses]
    if gap <= max(gap_limit, 1e-9):
        return Status.OPTIMAL
    if stopped_by_time or Status.TIME_LIMIT in mapped:
        return Status.TIME_LIMIT
    if mapped and all(status is Status.FEASIBLE for status in mapped):
        return Status.FEASIBLE
    return Status.ERROR


def check_solver() -> None:
    """Raise :class:`SolverUnavailableError` with an install hint when PySCIPOpt is missing."""
    try:
        import pyscipopt  # noqa: F401
    except ImportError as exc:
        raise SolverUnavailableError(
            "The MISOCP needs SCIP through PySCIPOpt; install it with `pip install pyscipopt`."
        ) from exc


def check_scip_params(scip_params: dict[str, Any] | None) -> None:
    """Refuse unknown SCIP parameters or bad values before any work (SCIP raises a bare KeyError)."""
    from pyscipopt import Model

    model = Model()
    for name, value in dict(scip_params or {}).items():
        try:
            model.setParam(name, value)
        except (KeyError, LookupError, TypeError, ValueError) as exc:
            raise InvalidParameterError(
                parameter_message("scip_params", "solve_misocp", "SCIP parameters by name with valid values", f"{name}={value!r}")
            ) from exc


@dataclass
class ConicModel:
    """A PySCIPOpt model of a cvxpy problem's conic form, with what maps answers back.

    Attributes
    ----------
    model : pyscipopt.Model
    variables : list
        SCIP's variable of each column of the conic form.
    cones : list of (list, ndarray)
        The auxiliary cone-entry variables and the conic rows they stand for.
    problem_data : dict
        cvxpy's conic data (``c``, ``A``, ``b``, ``dims``, ``param_prob``, ...).
    chain, inverse_data
        cvxpy's solving chain and inverse data (for :func:`solvers.misocp.recover_misocp`).
    """

    model: Any
    variables: list
    cones: list[tuple[list, np.ndarray]]
    problem_data: dict[str, Any]
    chain: Any
    inverse_data: Any

    def columns_of(self, variable: Any, size: int) -> list:
        """SCIP's variables of the ``size`` columns of a cvxpy variable."""
        column = self.problem_data["param_prob"].var_id_to_col[variable.id]
        return self.variables[column : column + size]


def compile_for_scip(problem: Any) -> ConicModel:
    """Compile a cvxpy problem to its conic form and load it into a PySCIPOpt model."""
    import cvxpy as cp

    problem_data, chain, inverse_data = problem.get_problem_data(cp.SCIP)
    model, variables, cones = _scip_from_conic(problem_data)
    return ConicModel(model, variables, cones, problem_data, chain, inverse_data)


def _scip_from_conic(problem_data: dict[str, Any]) -> tuple[Any, list, list[tuple[list, np.ndarray]]]:
    """Load cvxpy's conic data (A x = b, A x <= b, b - A x in SOC) into a PySCIPOpt model."""
    from pyscipopt import Model, quicksum

    matrix = sparse.csr_matrix(problem_data["A"])
    b = np.asarray(problem_data["b"], dtype=float)
    dims = problem_data["dims"]
    if dims.exp or dims.psd or dims.p3d:
        raise SolverError("The MISOCP compiled to cones other than second-order cones; this is a bug.")
    model = Model("p1-misocp")
    variables = _add_columns(model, problem_data)

    def row(r: int):
        start, end = matrix.indptr[r], matrix.indptr[r + 1]
        return quicksum(float(v) * variables[j] for v, j in zip(matrix.data[start:end], matrix.indices[start:end]))

    for r in range(dims.zero):
        model.addCons(row(r) == float(b[r]))
    for r in range(dims.zero, dims.zero + dims.nonneg):
        model.addCons(row(r) <= float(b[r]))
    cones = []
    r = dims.zero + dims.nonneg
    for size in dims.soc:
        rows = np.arange(r, r + size)
        entries = [model.addVar(name=f"s{k}", lb=0.0 if k == r else None, ub=None) for k in rows]
        for entry, k in zip(entries, rows):
            model.addCons(entry == float(b[k]) - row(int(k)))
        model.addCons(quicksum(e * e for e in entries[1:]) <= entries[0] * entries[0])
        cones.append((entries, rows))
        r += size
    return model, variables, cones


def _add_columns(model: Any, problem_data: dict[str, Any]) -> list:
    """One SCIP variable per column of the conic form, with its type, bounds and cost."""
    binaries = set(problem_data["bool_vars_idx"])
    integers = set(problem_data["int_vars_idx"])
    lower = problem_data.get("lower_bounds")
    upper = problem_data.get("upper_bounds")
    variables = []
    for k, cost in enumerate(np.asarray(problem_data["c"], dtype=float)):
        if k in binaries:
            variables.append(model.addVar(name=f"v{k}", vtype="B", obj=float(cost)))
            continue
        lb = None if lower is None or not np.isfinite(lower[k]) else float(lower[k])
        ub = None if upper is None or not np.isfinite(upper[k]) else float(upper[k])
        variables.append(model.addVar(name=f"v{k}", vtype="I" if k in integers else "C", lb=lb, ub=ub, obj=float(cost)))
    return variables


def add_warm_start(conic: ConicModel, vector: np.ndarray) -> bool:
    """Hand SCIP a starting solution (columns ``vector``, cone entries b - A x); True if it is feasible."""
    model = conic.model
    solution = model.createSol()
    for variable, value in zip(conic.variables, vector):
        model.setSolVal(solution, variable, float(value))
    matrix = sparse.csr_matrix(conic.problem_data["A"])
    slack = np.asarray(conic.problem_data["b"], dtype=float) - matrix @ vector
    for entries, rows in conic.cones:
        for entry, k in zip(entries, rows):
            model.setSolVal(solution, entry, float(slack[k]))
    # checkSol reports honestly whether SCIP will accept it; addSol only stores it.
    accepted = bool(model.checkSol(solution))
    model.addSol(solution, free=True)
    return accepted


def optimize(model: Any, *, seconds: float, gap_limit: float, scip_params: dict[str, Any], verbose: bool) -> str:
    """Run SCIP under the time and gap limits and the parameters given; return its log."""
    model.setParam("limits/time", max(seconds, 1e-2))
    model.setParam("limits/gap", gap_limit)
    model.setParams({**SCIP_DEFAULTS, **scip_params})
    model.hideOutput(not verbose)
    with tempfile.TemporaryDirectory() as folder:
        log_path = os.path.join(folder, "scip.log")
        stderr_path = os.path.join(folder, "stderr.txt")
        model.setLogfile(log_path)
        # Verbose runs show everything on the terminal; otherwise the LP solver's direct
        # writes to stderr go into the log.
        with captured_descriptor(2, stderr_path) if not verbose else contextlib.nullcontext():
            model.optimize()
        model.setLogfile(None)
        log = read_text(log_path)
        written = read_text(stderr_path).strip()
        if written:
            log += "\n[written by the LP solver to stderr]\n" + written + "\n"
    return log


def read_bounds(model: Any) -> tuple[str, float, float]:
    """SCIP's status, dual bound and gap after a solve, with SCIP's infinity as ``math.inf``."""
    dual_bound = float(model.getDualbound())
    scip_gap = float(model.getGap())
    # SCIP writes "no bound" and "no gap" as its infinity (1e20); an infeasible model has dual +inf.
    if model.isInfinity(-dual_bound):
        dual_bound = -math.inf
    elif model.isInfinity(dual_bound):
        dual_bound = math.inf
    scip_gap = math.inf if model.isInfinity(scip_gap) else scip_gap
    return model.getStatus(), dual_bound, scip_gap
