"""The options of the exact MISOCP of problem P1, as one frozen, validated object.

:class:`MisocpOptions` holds every setting of :func:`solvers.misocp.solve_misocp` (the time and
gap limits, the formulation, the bound-raising rounds, the tree search, the parallel member and
SCIP's own parameters). It is checked once, in ``__post_init__``, and then travels whole: from
the planner (:class:`solvers.planners.MISOCPPlanner`, whose ``describe()`` is its
:meth:`MisocpOptions.to_dict`) to the orchestrator, the rounds and SCIP's spawned process.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from usnet_opt._validation import check_in_range, check_int, check_positive
from usnet_opt.errors import InvalidParameterError, parameter_message

from solvers.result import OPTIMALITY_GAP

__all__ = ["MisocpOptions", "CONNECTIVITIES", "CUTS"]

#: Connectivity formulations of :func:`solvers.misocp.build_misocp`.
CONNECTIVITIES = ("cuts", "single-flow", "multi-flow")

#: Valid inequalities of :func:`solvers.misocp.build_misocp` that ``cuts`` may name.
CUTS = ("two-hop", "coupled-cones")

_OWNER = "MisocpOptions"
_FLAGS = ("prune", "warm_start", "use_bounds", "shortcut", "bisection", "propagate", "proof_restarts", "proof_race", "verbose")


@dataclass(frozen=True)
class MisocpOptions:
    """Settings of :func:`solvers.misocp.solve_misocp` (problem P1, eq. optimization_single).

    Parameters
    ----------
    time_limit : float
        Seconds (> 0) for the whole call, SCIP's process start-up and model building included;
        it returns within 10% of it or 0.5 s, whichever is larger (:mod:`solvers.misocp.solve`).
        SCIP gets what the bounds and the heuristic leave.
    gap_limit : float
        Relative gap in [0, 1] at which the search stops (SCIP's ``limits/gap``).
    prune : bool
        Leave out the pairs farther apart than R + 2U (:func:`solvers.misocp.candidate_pairs`).
    warm_start : bool
        Hand the best plan known to SCIP's full-model rounds.
    use_bounds : bool
        Add t >= LB with the a-priori bound of :mod:`solvers.bounds` (U is always used).
    shortcut : bool
        Return the heuristic plan without calling SCIP when the a-priori bound already proves it
        optimal (gap <= ``gap_limit``).
    connectivity : {"single-flow", "multi-flow", "cuts"}
        Connectivity formulation (:func:`solvers.misocp.build_misocp`).
    cuts : tuple of {"two-hop", "coupled-cones"}
        Valid inequalities of :func:`solvers.misocp.build_misocp`. Default ("two-hop",): with
        bound raising, the two-hop inequalities let the restricted rounds (t <= tau) prove
        infeasibility or find better plans much sooner (benchmarks/bench_solvers.py, n = 20,
        60 s: 3/5 instances proven optimal instead of 2/5, 4/5 within 5% instead of 2/5).
        ``cuts=()`` is the earlier model; "coupled-cones" slowed SCIP down without raising its
        bound. A single name is read as a one-name tuple.
    bisection : bool
        Raise the lower bound first (:mod:`solvers.misocp.rounds`): rounds on the model
        restricted to t <= tau = LB + s (U - LB) after a first round of 10% of the time on the
        full model, until 75% of the time limit; without it, one round on the full model.
    tree_search : float
        In [0, 0.95]. 0: SCIP only. Otherwise the branch and bound over spanning trees of
        :mod:`solvers.tree_search` runs too: side by side with SCIP for the whole time
        (two processes), or first, for this share of the time (one process).
    merges : float
        In [0, 0.9]. When the tree search stalls (no 1% of its gap closed in 10% of the time,
        at most 6 s), randomized greedy merges of components (:mod:`solvers.merge_heuristic`)
        look for better plans for at most this share of the time limit; with two processes
        SCIP's rounds are told of each at once and the search's process then runs SCIP's proof
        round (:func:`solvers.misocp.rounds.proof_round`); with one, SCIP's rounds follow.
        0: never.
    seed : int
        Seed of the randomized merges (>= 0): the same seed gives the same constructions.
    propagate : bool
        Give SCIP the forest propagator (:func:`solvers.misocp.plugins.attach_forest_propagator`).
        On the n = 20 instance seed 14 of the benchmark, the round restricted to t <= 160 is
        proven infeasible in 5.0 s and 119 nodes instead of 12.5 s and 805 nodes, and the round
        t <= 170 is solved (168.76) in 23 s where it timed out at 30 s without.
    proof_restarts : bool
        Start the proof round again on each plan it finds 0.1% better
        (:func:`solvers.misocp.rounds.proof_round`). Off by default: faster on the hard instances
        measured alone, but not better over a whole benchmark run (:mod:`solvers.misocp.solve`,
        "Restarts of the proof round").
    proof_race : bool
        With two processes, SCIP's process leaves its bisection for a proof round of its own
        (another random seed of SCIP's) when this process starts its proof round; the first to
        finish ends both. SCIP's time to a proof varies several-fold with its seed
        (:mod:`solvers.misocp.solve`, "Why the ruins and the race").
    workers : {None, 1, 2}
        2: the tree search (in this process) and SCIP's rounds (in a spawned process) run side
        by side; 1: one after the other. None: 2 where two cores are available, unless this is a
        daemonic process or ``USNET_OPT_SOLVER_PROCESSES=1`` (campaign workers set it); see
        :func:`solvers.misocp.parallel.parallel_workers`.
    scip_params : mapping of str to scalar, optional
        Extra SCIP parameters, applied after :data:`solvers.misocp.SCIP_DEFAULTS`. Stored as a
        sorted tuple of (name, value) pairs so that the options stay immutable and hashable;
        :attr:`scip_parameters` gives them back as a dict. Names and values are checked against
        SCIP when a solve starts (that needs PySCIPOpt).
    verbose : bool
        Print SCIP's log (it is always kept in ``result.log``).

    Raises
    ------
    InvalidParameterError
        A value outside its range, naming the parameter.

    Examples
    --------
    >>> options = MisocpOptions(time_limit=10, tree_search=0)
    >>> options.time_limit, options.cuts
    (10.0, ('two-hop',))
    >>> MisocpOptions.from_dict(options.to_dict()) == options
    True
    >>> options.with_changes(gap_limit=0.01).gap_limit
    0.01
    """

    time_limit: float = 60.0
    gap_limit: float = OPTIMALITY_GAP
    prune: bool = True
    warm_start: bool = True
    use_bounds: bool = True
    shortcut: bool = True
    connectivity: str = "single-flow"
    cuts: tuple[str, ...] = ("two-hop",)
    bisection: bool = True
    tree_search: float = 0.5
    merges: float = 0.2
    seed: int = 0
    propagate: bool = True
    proof_restarts: bool = False
    proof_race: bool = True
    workers: int | None = None
    scip_params: tuple[tuple[str, Any], ...] = ()
    verbose: bool = False

    def __post_init__(self) -> None:
        # A frozen dataclass normalises its own fields through object.__setattr__.
        normalised = {
            "time_limit": check_positive(self.time_limit, "time_limit", _OWNER),
            "gap_limit": check_in_range(self.gap_limit, "gap_limit", _OWNER, 0.0, 1.0),
            "tree_search": check_in_range(self.tree_search, "tree_search", _OWNER, 0.0, 0.95),
            "merges": check_in_range(self.merges, "merges", _OWNER, 0.0, 0.9),
            "seed": check_int(self.seed, "seed", _OWNER, minimum=0),
            "connectivity": _check_connectivity(self.connectivity),
            "cuts": _check_cuts(self.cuts),
            "workers": _check_workers(self.workers),
            "scip_params": _check_scip_params(self.scip_params),
            **{name: _check_flag(getattr(self, name), name) for name in _FLAGS},
        }
        for name, value in normalised.items():
            object.__setattr__(self, name, value)

    @property
    def scip_parameters(self) -> dict[str, Any]:
        """``scip_params`` as the dict PySCIPOpt's ``setParams`` takes."""
        return dict(self.scip_params)

    def with_changes(self, **changes: Any) -> MisocpOptions:
        """A copy with some fields changed (validated again); unknown names are refused."""
        _check_names(changes)
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of every field (``cuts`` as a list, ``scip_params`` as a dict)."""
        out = {field.name: getattr(self, field.name) for field in dataclasses.fields(self)}
        out["cuts"] = list(self.cuts)
        out["scip_params"] = self.scip_parameters
        return out

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> MisocpOptions:
        """The options of a :meth:`to_dict` dict (or any subset of its keys)."""
        if not isinstance(values, Mapping):
            raise InvalidParameterError(parameter_message("values", f"{_OWNER}.from_dict", "a mapping", values))
        _check_names(values)
        return cls(**dict(values))


def _field_names() -> tuple[str, ...]:
    return tuple(field.name for field in dataclasses.fields(MisocpOptions))


def _check_names(values: Mapping[str, Any]) -> None:
    unknown = sorted(set(values) - set(_field_names()))
    if unknown:
        raise InvalidParameterError(
            parameter_message(unknown[0], _OWNER, f"one of the option names {list(_field_names())}", unknown[0])
        )


def _check_flag(value: Any, name: str) -> bool:
    # Strict: bool("false") is True, so a string or a number is refused rather than read.
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise InvalidParameterError(parameter_message(name, _OWNER, "True or False", value))


def _check_connectivity(value: Any) -> str:
    if isinstance(value, str) and value in CONNECTIVITIES:
        return value
    raise InvalidParameterError(parameter_message("connectivity", _OWNER, "'cuts', 'multi-flow' or 'single-flow'", value))


def _check_cuts(value: Any) -> tuple[str, ...]:
    # One name on the command line (--option cuts=two-hop) arrives as a string.
    names = (value,) if isinstance(value, str) else value
    try:
        names = tuple(names)
    except TypeError as exc:
        raise InvalidParameterError(parameter_message("cuts", _OWNER, f"a subset of {CUTS}", value)) from exc
    if not all(isinstance(name, str) and name in CUTS for name in names):
        raise InvalidParameterError(parameter_message("cuts", _OWNER, f"a subset of {CUTS}", value))
    return names


def _check_workers(value: Any) -> int | None:
    if value is None:
        return None
    # True == 1 in Python; a flag is not a process count.
    if not isinstance(value, bool) and isinstance(value, (int, np.integer)) and int(value) in (1, 2):
        return int(value)
    if isinstance(value, float) and value in (1.0, 2.0):
        return int(value)
    raise InvalidParameterError(parameter_message("workers", _OWNER, "None, 1 or 2", value))


def _check_scip_params(value: Any) -> tuple[tuple[str, Any], ...]:
    if value is None:
        return ()
    try:
        pairs = list(value.items()) if isinstance(value, Mapping) else [tuple(pair) for pair in value]
    except TypeError as exc:
        raise InvalidParameterError(
            parameter_message("scip_params", _OWNER, "a mapping of SCIP parameter names to values", value)
        ) from exc
    for pair in pairs:
        valid_value = len(pair) == 2 and isinstance(pair[1], (bool, int, float, str, np.generic))
        if not (valid_value and isinstance(pair[0], str)) or (isinstance(pair[1], float) and math.isnan(pair[1])):
            raise InvalidParameterError(
                parameter_message("scip_params", _OWNER, "a mapping of SCIP parameter names to numbers, flags or strings", value)
            )
    # numpy scalars become Python ones so that to_dict is JSON-ready.
    return tuple(sorted((name, item.item() if isinstance(item, np.generic) else item) for name, item in pairs))
