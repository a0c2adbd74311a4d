"""The one result of a solve of problem P1 (eq. optimization_single), for every formulation.

The core cannot import ``solvers`` (see the architecture note), so the type lives here and
``solvers`` builds it (:func:`solvers.result.finalize`); a :class:`~usnet_opt.methods.base.Plan`
carries it as its ``solver`` account. What every solve reports is a named field of
:class:`SolverResult`; what one backend adds is its typed details object
(:class:`TreeSocpDetails` for Clarabel's tree SOCP, :class:`MisocpDetails` for the MISOCP and
SCIP, :class:`NlpDetails` for IPOPT, :class:`MinlpDetails` for Bonmin).

Names. One quantity has one name in every layer (Python attribute, JSON key, record field, CSV
column); the old names are kept for one release and warn (:class:`DeprecationWarning`), and
``tools/rename_issue31.py`` moves code from the old names to these:

====================  ==========================  ==============================================
quantity              name (all layers)           deprecated aliases (one release)
====================  ==========================  ==============================================
J_s in metres         ``J_s_m``                   ``SolverResult.objective``, ``objective_m``
(max_i ||x_i - p_i||                              (``SolverOutcome``, ``ExactCheck``),
of a plan, a solve                                ``Plan.max_displacement``,
or a run)                                         ``SimulationResult.max_displacement``, JSON
                                                  and record key ``"max_displacement_m"``
a run's plan's J_s    ``plan_J_s_m``              record key ``"plan_max_displacement_m"``
                                                  (the simulate command's JSON keeps this key)
proven lower bound    ``lower_bound_m``           ``SolverResult.lower_bound``, ``"lower_bound"``
what proved it        ``lower_bound_name``        ``info["lower_bound_name"]``
relative gap          ``gap``                     one definition, SCIP's |U - L| / min(|U|, |L|)
                                                  (:func:`solvers.result.relative_gap`); other
                                                  meanings have other names: ``solver_gap`` and
                                                  ``plan_gap`` (``validation.check``, the same
                                                  formula on other pairs), ``spectral_gap`` (was
                                                  ``"gap"`` of an eigenvalue check)
the plan              ``targets``                 ``SolverResult.positions``
status                ``status``: one             the core's status strings (a :class:`Status`
                      :class:`Status` enum        compares equal to its string)
the re-check          ``connected``,              ``info["status_before_recheck"]``
                      ``status_before_recheck``
backend facts         ``details`` (typed)         ``SolverResult.info`` (a flat dict),
                                                  ``details["key"]``, ``SolverOutcome``
====================  ==========================  ==============================================

The simulate command's JSON names the run's J_s ``displacement_at_connection_m`` (its own
deprecation of ``"J_s_m"`` there is its owner's, :data:`usnet_opt.sim.simulator.DEPRECATED_KEYS`).
"""

from __future__ import annotations

import dataclasses
import enum
import math
import warnings
from dataclasses import dataclass, field
from typing import Any, ClassVar, Mapping

import numpy as np

from usnet_opt.json_ready import to_json_ready

__all__ = [
    "Status",
    "SolverResult",
    "SolverDetails",
    "TreeSocpDetails",
    "MisocpDetails",
    "NlpDetails",
    "MinlpDetails",
    "DETAILS_BY_FORMULATION",
    "warn_renamed",
]


def warn_renamed(old: str, new: str, *, stacklevel: int = 3) -> None:
    """Warn that ``old`` is a deprecated name of ``new`` (kept for one release)."""
    warnings.warn(f"{old} is deprecated (one release): use {new}.", DeprecationWarning, stacklevel=stacklevel)


class Status(str, enum.Enum):
    """Outcome of a solve, shared by all formulations (Clarabel, SCIP, IPOPT and Bonmin read alike).

    * ``optimal``: certified optimal (a relative gap <= 1e-4 to a proven lower bound);
    * ``feasible``: a connected plan with a (possibly large) gap to the proven lower bound;
    * ``time_limit``: the time limit stopped the search; the incumbent plan is kept with its gap;
    * ``infeasible``: no plan that passes the connectivity re-check (whatever the solver said);
    * ``error``: the solver failed.

    Examples
    --------
    >>> Status("optimal") is Status.OPTIMAL, Status.OPTIMAL == "optimal"
    (True, True)
    """

    OPTIMAL = "optimal"
    FEASIBLE = "feasible"
    TIME_LIMIT = "time_limit"
    INFEASIBLE = "infeasible"
    ERROR = "error"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class SolverDetails:
    """What one backend adds to a :class:`SolverResult`; JSON-ready through :meth:`to_dict`.

    Each subclass names its fields; ``None`` means "not reported by this solve" and is left out
    of :meth:`to_dict`. ``LARGE`` names the fields a plan's stored account leaves out (trees and
    their duals). Reading a field by key (``details["tree"]``) still works for one release.
    """

    LARGE: ClassVar[frozenset[str]] = frozenset()

    def to_dict(self, *, include_large: bool = True) -> dict[str, Any]:
        """The reported fields (``None`` left out), JSON-ready; the large ones only when asked."""
        out = {}
        for item in dataclasses.fields(self):
            value = getattr(self, item.name)
            if value is None or (not include_large and item.name in self.LARGE):
                continue
            out[item.name] = to_json_ready(value)
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "SolverDetails":
        """Inverse of :meth:`to_dict`; unknown keys are refused with the known ones named."""
        known = {item.name for item in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"{cls.__name__} has no fields {unknown}; it has {sorted(known)}.")
        return cls(**dict(data))

    def __getitem__(self, key: str) -> Any:
        warn_renamed(f"details[{key!r}]", f"details.{key}")
        try:
            value = getattr(self, key)
        except AttributeError:
            raise KeyError(key) from None
        if value is None:
            raise KeyError(key)
        return value

    def get(self, key: str, default: Any = None) -> Any:
        """Deprecated mapping access (one release): ``details.get("trace")``; use the attribute."""
        warn_renamed(f"details.get({key!r})", f"details.{key}")
        value = getattr(self, key, None)
        return default if value is None else value


@dataclass(frozen=True)
class TreeSocpDetails(SolverDetails):
    """Clarabel's fixed-topology SOCP (:mod:`solvers.tree_socp`) and its improvement heuristic.

    Attributes
    ----------
    solver_status : str or None
        cvxpy's own status word of the last tree solved.
    edges : list of [int, int] or None
        The tree of the plan.
    edge_duals : list of float or None
        The multiplier of each tree link's cone (J_s per metre of extra range on that link).
    tree : {"mst", "improved"} or None
        Which search gave the tree.
    stopped_by, time_limit_s, rounds, extra_socp_solves, mst_J_s_m, improvement
        The improvement heuristic's figures (:func:`solvers.tree_socp.improved_tree_socp`):
        why it stopped, its time limit, its rounds and extra SOCPs, the MST plan's J_s and the
        relative improvement over it.
    """

    LARGE: ClassVar[frozenset[str]] = frozenset({"edges", "edge_duals"})

    solver_status: str | None = None
    edges: list | None = None
    edge_duals: list | None = None
    tree: str | None = None
    stopped_by: str | None = None
    time_limit_s: float | None = None
    rounds: int | None = None
    extra_socp_solves: int | None = None
    mst_J_s_m: float | None = None
    improvement: float | None = None


@dataclass(frozen=True)
class MisocpDetails(SolverDetails):
    """The exact MISOCP (:func:`solvers.misocp.solve_misocp`): SCIP, the tree search, the merges.

    Attributes
    ----------
    options : dict
        :meth:`solvers.misocp.MisocpOptions.to_dict` of the solve.
    a_priori_bound_m, a_priori_bound_name
        The bound of :mod:`solvers.bounds` the solve started from.
    heuristic_J_s_m : float
        J_s of the improved tree-SOCP plan that started it.
    processes : int
        1 or 2 (SCIP's process beside the tree search).
    scip_process_skipped, scip_process_error : str or None
        Why SCIP's process was not started, or how it failed.
    tree_search, merges : dict or None
        The tree search's and the merges' own figures.
    plan_source : str
        Which part found the returned plan.
    scip_status, scip_dual_bound_m, scip_gap, scip_nodes, scip_time_s, scip_rounds
        SCIP's last round (status, dual bound, its own gap), its nodes and time over all rounds
        and each round's summary (:func:`solvers.misocp.rounds.scip_round`).
    candidate_pairs, all_pairs, warm_start_accepted
        The last round's model: pairs kept after pruning, of all n (n - 1) / 2.
    trace : list of [elapsed_s, incumbent_m, bound_m]
        The anytime record (:mod:`solvers.misocp.solve`).
    """

    options: dict | None = None
    a_priori_bound_m: float | None = None
    a_priori_bound_name: str | None = None
    heuristic_J_s_m: float | None = None
    processes: int | None = None
    scip_process_skipped: str | None = None
    scip_process_error: str | None = None
    tree_search: dict | None = None
    merges: dict | None = None
    plan_source: str | None = None
    scip_status: str | None = None
    scip_dual_bound_m: float | None = None
    scip_gap: float | None = None
    scip_nodes: int | None = None
    scip_time_s: float | None = None
    scip_rounds: list | None = None
    candidate_pairs: int | None = None
    all_pairs: int | None = None
    warm_start_accepted: bool | None = None
    trace: list | None = None


@dataclass(frozen=True)
class NlpDetails(SolverDetails):
    """CasADi/IPOPT on the fixed-topology NLP with the exact link condition (:func:`solvers.nlp.solve_nlp`)."""

    LARGE: ClassVar[frozenset[str]] = frozenset({"edges"})

    ipopt_status: str | None = None
    iterations: int | None = None
    link_condition: str | None = None
    plan_source: str | None = None
    start_J_s_m: float | None = None
    edges: list | None = None
    note: str | None = None


@dataclass(frozen=True)
class MinlpDetails(SolverDetails):
    """Bonmin on the convex MINLP (:func:`solvers.nlp.solve_minlp`)."""

    LARGE: ClassVar[frozenset[str]] = frozenset({"bonmin_tree"})

    bonmin_status: str | None = None
    plan_source: str | None = None
    bonmin_tree: list | None = None
    note: str | None = None


#: The details type of each formulation (how a stored account is read back).
DETAILS_BY_FORMULATION: dict[str, type[SolverDetails]] = {
    "tree-socp": TreeSocpDetails,
    "misocp": MisocpDetails,
    "nlp": NlpDetails,
    "minlp": MinlpDetails,
}

#: Old flat ``info`` keys of the details fields renamed by issue 31 (read back for one release).
_OLD_DETAIL_KEYS = {
    "mst_objective": "mst_J_s_m",
    "a_priori_bound": "a_priori_bound_m",
    "heuristic_objective": "heuristic_J_s_m",
    "scip_dual_bound": "scip_dual_bound_m",
    "start_objective": "start_J_s_m",
}

#: Old JSON keys of a result (``SolverOutcome.to_dict`` and ``SolverResult.to_dict``) and their names now.
_OLD_RESULT_KEYS = {"objective_m": "J_s_m", "objective": "J_s_m", "lower_bound": "lower_bound_m"}


def _float(value: Any, default: float) -> float:
    return default if value is None else float(value)


def _details_from(formulation: str, data: Mapping[str, Any] | None) -> SolverDetails | None:
    if data is None:
        return None
    kind = DETAILS_BY_FORMULATION.get(formulation)
    renamed = {_OLD_DETAIL_KEYS.get(key, key): value for key, value in data.items()}
    if kind is None and not renamed:
        return None
    if kind is None:
        raise ValueError(f"A solver account of formulation {formulation!r} has no details type "
                         f"(known: {sorted(DETAILS_BY_FORMULATION)}).")
    if set(renamed) != set(data):
        warn_renamed(f"the stored detail keys {sorted(set(data) & set(_OLD_DETAIL_KEYS))}",
                     str(sorted(_OLD_DETAIL_KEYS[k] for k in set(data) & set(_OLD_DETAIL_KEYS))), stacklevel=4)
    # Stored accounts of the old release kept keys the typed details no longer hold.
    known = {item.name for item in dataclasses.fields(kind)}
    return kind.from_dict({key: value for key, value in renamed.items() if key in known})


@dataclass(frozen=True, eq=False)
class SolverResult:
    """The answer of one formulation of P1, re-checked by the core graph code.

    Built by :func:`solvers.result.finalize` (which re-checks the plan); frozen, so a later step
    that adds facts builds a new one (:meth:`replace`).

    Attributes
    ----------
    status : Status
    J_s_m : float
        J_s = max_i ||x_i - p_i|| of ``targets`` in metres, recomputed from the targets (never the
        solver's own objective value); ``nan`` when there is no plan.
    lower_bound_m : float
        The best proven lower bound on the optimal J_s (metres), and ``lower_bound_name`` what
        proved it (e.g. ``"scip-dual-bound"``, ``"tree-search"``, an a-priori bound's name).
    lower_bound_name : str or None
    gap : float
        Relative gap of ``J_s_m`` to ``lower_bound_m`` (:func:`solvers.result.relative_gap`;
        SCIP's own figure for the MISOCP when larger); ``inf`` when unknown.
    solver : str
        The backend (``"CLARABEL"``, ``"SCIP"``, ``"IPOPT"``, ``"BONMIN"``, ``"none"``).
    formulation : str
        ``"tree-socp"``, ``"misocp"``, ``"nlp"`` or ``"minlp"``.
    wall_time_s : float
        The solver's own time (a plan's ``wall_time_s`` is the planner's, which includes it).
    targets : ndarray (n, 3) or None
        The plan; None without one (and in an account read back from JSON).
    connected : bool
        The core's re-check of ``targets``.
    status_before_recheck : Status or None
        The status the solver claimed when the re-check overruled it (then ``infeasible``).
    local_optimum : bool
        True when the plan is only a local optimum (IPOPT).
    log : str
        The solver's log (or a short note when it wrote none).
    details : SolverDetails or None
        The backend's own facts (:class:`TreeSocpDetails`, :class:`MisocpDetails`, ...).

    Examples
    --------
    >>> result = SolverResult(status=Status.TIME_LIMIT, J_s_m=90.0, lower_bound_m=80.0, gap=0.125,
    ...                       solver="SCIP", formulation="misocp", wall_time_s=9.0)
    >>> result.certifies, SolverResult.from_dict(result.to_dict()).J_s_m
    (True, 90.0)
    """

    status: Status
    J_s_m: float
    lower_bound_m: float
    gap: float
    solver: str
    formulation: str
    wall_time_s: float
    lower_bound_name: str | None = None
    targets: np.ndarray | None = None
    connected: bool = False
    status_before_recheck: Status | None = None
    local_optimum: bool = False
    log: str = ""
    details: SolverDetails | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "status", Status(self.status))
        if self.status_before_recheck is not None:
            object.__setattr__(self, "status_before_recheck", Status(self.status_before_recheck))

    def __eq__(self, other: object) -> bool:
        # The numbers and facts, not the arrays' identity: an account read back from JSON (no
        # targets, no log, no large facts) equals the one written.
        if not isinstance(other, SolverResult):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]

    def replace(self, **changes: Any) -> "SolverResult":
        """A copy with ``changes`` (:func:`dataclasses.replace`)."""
        return dataclasses.replace(self, **changes)

    @property
    def certifies(self) -> bool:
        """Whether ``lower_bound_m`` is a proof (the solve ended without an error)."""
        return self.status in (Status.OPTIMAL, Status.FEASIBLE, Status.TIME_LIMIT) and math.isfinite(self.lower_bound_m)

    def to_dict(self, *, include_targets: bool = False, include_log: bool = False,
                include_large: bool = False) -> dict[str, Any]:
        """JSON-ready form (non-finite numbers become ``None``); targets, the log and the large
        details (trees, duals) only when asked."""
        out: dict[str, Any] = {
            "status": self.status.value,
            "J_s_m": to_json_ready(self.J_s_m),
            "lower_bound_m": to_json_ready(self.lower_bound_m),
            "lower_bound_name": self.lower_bound_name,
            "gap": to_json_ready(self.gap),
            "solver": self.solver,
            "formulation": self.formulation,
            "wall_time_s": float(self.wall_time_s),
            "connected": bool(self.connected),
            "status_before_recheck": None if self.status_before_recheck is None else self.status_before_recheck.value,
            "local_optimum": bool(self.local_optimum),
            "details": None if self.details is None else self.details.to_dict(include_large=include_large),
        }
        if include_targets and self.targets is not None:
            out["targets"] = np.asarray(self.targets).tolist()
        if include_log:
            out["log"] = self.log
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "SolverResult":
        """Inverse of :meth:`to_dict` (``None`` numbers read back as ``nan``/``inf``); the keys of
        the last release (``objective_m``, ``lower_bound``, flat details) are read with a warning."""
        data = dict(data)
        old = sorted(set(data) & set(_OLD_RESULT_KEYS))
        if old:
            warn_renamed(f"the stored keys {old}", str(sorted({_OLD_RESULT_KEYS[key] for key in old})))
            for key in old:
                data.setdefault(_OLD_RESULT_KEYS[key], data.pop(key))
        formulation = str(data["formulation"])
        targets = data.get("targets")
        return cls(
            status=Status(str(data["status"])),
            J_s_m=_float(data.get("J_s_m"), math.nan),
            lower_bound_m=_float(data.get("lower_bound_m"), math.nan),
            lower_bound_name=data.get("lower_bound_name"),
            gap=_float(data.get("gap"), math.inf),
            solver=str(data["solver"]),
            formulation=formulation,
            wall_time_s=float(data["wall_time_s"]),
            targets=None if targets is None else np.asarray(targets, dtype=float).reshape(-1, 3),
            connected=bool(data.get("connected", False)),
            status_before_recheck=data.get("status_before_recheck"),
            local_optimum=bool(data.get("local_optimum", False)),
            log=str(data.get("log", "")),
            details=_details_from(formulation, data.get("details")),
        )

    # Deprecated names (one release): see the module's table.
    @property
    def objective(self) -> float:
        """Deprecated: :attr:`J_s_m`."""
        warn_renamed("SolverResult.objective", "SolverResult.J_s_m")
        return self.J_s_m

    @property
    def objective_m(self) -> float:
        """Deprecated: :attr:`J_s_m`."""
        warn_renamed("SolverOutcome.objective_m", "SolverResult.J_s_m")
        return self.J_s_m

    @property
    def lower_bound(self) -> float:
        """Deprecated: :attr:`lower_bound_m`."""
        warn_renamed("SolverResult.lower_bound", "SolverResult.lower_bound_m")
        return self.lower_bound_m

    @property
    def positions(self) -> np.ndarray | None:
        """Deprecated: :attr:`targets`."""
        warn_renamed("SolverResult.positions", "SolverResult.targets")
        return self.targets

    @property
    def info(self) -> Mapping[str, Any]:
        """Deprecated: the last release's flat dict of facts (read-only), from :attr:`details`."""
        warn_renamed("SolverResult.info", "SolverResult.details and the result's named fields")
        flat: dict[str, Any] = {}
        if self.details is not None:
            back = {new: old for old, new in _OLD_DETAIL_KEYS.items()}
            flat = {back.get(key, key): value for key, value in self.details.to_dict().items()}
        if self.lower_bound_name is not None:
            flat["lower_bound_name"] = self.lower_bound_name
        if self.status_before_recheck is not None:
            flat["status_before_recheck"] = self.status_before_recheck.value
        from types import MappingProxyType

        return MappingProxyType(flat)
