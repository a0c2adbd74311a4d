"""The conformance suite of a restoration method: what ``pytest --usnet-method SPEC`` runs.

Every check is one test (and one public ``check_*`` function, for a project's own tests) whose
failure message names the method, the instance, its n and the numbers:

* the targets have the input's shape (n, 3) and are finite;
* a plan the method reports as connected is connected, re-checked under the 120 m link model
  (:func:`validation.check.check_plan`, which uses :func:`usnet_opt.graph.is_connected`);
* the plan heals the swarm: its targets are connected;
* J_s is at least the best certified lower bound (:func:`solvers.bounds.best_lower_bound`), less
  1e-6 m: a plan below it cannot be connected, whatever it claims;
* two fresh instances with the same seed give the same plan (to 1e-6 m);
* the input array is left as it was;
* bad inputs (a NaN or infinite coordinate, an (n, 2) array, an empty 1-D array) raise an
  exception, and an empty swarm (0, 3) gives an exception or an empty plan;
* one plan takes at most the time budget (``--usnet-time-budget``).

The fixed instances are :data:`INSTANCES`; two properties run the checks on disconnected swarms
of 2 to 12 UAVs drawn by :func:`disconnected_swarms` (from :mod:`validation.strategies`), as many
as ``--usnet-profile`` says.

The module is not named ``test_*.py``, so a project's own runs collect only its doctests;
:mod:`validation.pytest_plugin` adds it to the collection when ``--usnet-method`` is given. A test
module of one's own runs it with ``from validation.conformance_suite import *`` and a
``usnet_method_spec`` fixture (see the plugin).

Examples
--------
A plan that leaves the UAVs where they are:

>>> positions = INSTANCES["two-apart"]
>>> plan = CandidatePlan("stay-put", positions, positions.copy(), None, wall_time_s=0.01, input_change_m=0.0)
>>> try:
...     check_heals(plan, describe(plan, "two-apart"))
... except pytest.fail.Exception as failure:
...     print(failure.msg)  # doctest: +ELLIPSIS
the plan of stay-put on instance 'two-apart' (n=2) is not connected: 2 components under the 120 m link model; ...
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import pytest
from hypothesis import given
from hypothesis import settings as HypothesisSettings
from hypothesis import strategies as st

from usnet_opt.graph import is_connected
from validation.check import PlanCheck
from validation.instances import PAPER_BOX
from validation.pytest_plugin import CandidatePlan, MethodFactory, MethodUnderTest, read_answer
from validation.strategies import clustered_positions, swarm_positions

__all__ = [
    "SEED",
    "BOUND_TOLERANCE_M",
    "SAME_PLAN_TOLERANCE_M",
    "INSTANCES",
    "BAD_INPUTS",
    "disconnected_swarms",
    "describe",
    "plan_or_fail",
    "check_shape",
    "check_reported_connection",
    "check_heals",
    "check_bound",
    "check_input_untouched",
    "check_time_budget",
    "check_same_plan",
    "check_rejects",
    "check_plan_properties",
    "test_targets_have_the_input_shape",
    "test_reported_connected_plans_are_connected",
    "test_plan_heals_the_swarm",
    "test_js_is_at_least_the_certified_bound",
    "test_same_seed_gives_the_same_plan",
    "test_input_is_not_mutated",
    "test_plan_stays_within_the_time_budget",
    "test_bad_input_raises",
    "test_empty_swarm_gives_an_error_or_an_empty_plan",
    "test_drawn_disconnected_swarms_heal",
    "test_drawn_swarms_same_seed_same_plan",
]

#: The seed of every plan of the suite.
SEED = 0
#: How far below the certified lower bound a J_s may lie (rounding of the bounds and solvers).
BOUND_TOLERANCE_M = 1e-6
#: How far two plans of the same seed may differ, per coordinate.
SAME_PLAN_TOLERANCE_M = 1e-6

#: Named disconnected (and one connected) swarms, metres; every group spans well under 120 m.
INSTANCES: dict[str, np.ndarray] = {
    "two-apart": np.array([[0.0, 0, 50], [300, 0, 50]]),
    "broken-line": np.array([[0.0, 0, 50], [110, 0, 50], [220, 0, 50], [460, 0, 50], [570, 0, 50]]),
    "two-clusters": np.array(
        [[20.0, 30, 40], [80, 40, 55], [50, 90, 45], [60, 60, 70],
         [470, 80, 50], [530, 110, 60], [500, 150, 40], [520, 60, 45]]
    ),
    "three-groups-3d": np.array(
        [[0.0, 0, 10], [40, 30, 20], [20, -50, 15],
         [400, 300, 90], [360, 330, 80], [430, 260, 95],
         [-300, 500, 50], [-260, 540, 60], [-330, 470, 40]]
    ),
    # Coincident UAVs: zero distances and ties.
    "coincident": np.array([[100.0, 100, 50], [100, 100, 50], [100, 100, 50], [600, 100, 50]]),
    # Already connected: a method must not break it (the optimal J_s is 0).
    "already-connected": np.array([[0.0, 0, 50], [100, 0, 50], [200, 0, 50], [200, 100, 50]]),
}

#: Inputs no plan may be made of: name -> (positions, what is wrong with them).
BAD_INPUTS: dict[str, tuple[np.ndarray, str]] = {
    "nan": (np.array([[0.0, 0, 50], [np.nan, 0, 50], [300, 0, 50]]), "a NaN coordinate"),
    "inf": (np.array([[0.0, 0, 50], [300, np.inf, 50]]), "an infinite coordinate"),
    "two-columns": (np.array([[0.0, 0], [300, 0], [600, 0]]), "two columns (shape (3, 2))"),
    "flat-empty": (np.array([]), "no rows at all (an empty 1-D array)"),
}


# Shared by every test of a session: no check may write to them.
for _positions in [*INSTANCES.values(), *(bad for bad, _ in BAD_INPUTS.values())]:
    _positions.setflags(write=False)
del _positions


def _fail(message: str) -> None:
    # The message is the whole story: no traceback through the suite's own code.
    __tracebackhide__ = True
    pytest.fail(message, pytrace=False)


def _raised(label: str, exc: Exception, where: str) -> None:
    # Here the traceback is the story: it runs through the method's own code.
    __tracebackhide__ = True
    raise pytest.fail.Exception(f"{label} raised {type(exc).__name__} on {where} instead of returning a plan: {exc}") from exc


def disconnected_swarms(*, max_n: int = 12) -> st.SearchStrategy[np.ndarray]:
    """Disconnected swarms of 2 to ``max_n`` UAVs: tight groups far apart, or UAVs scattered
    in the paper's box (the rare connected draw rejected)."""
    scattered = swarm_positions(min_n=2, max_n=max_n, box=PAPER_BOX).filter(lambda positions: not is_connected(positions))
    per_cluster = max(1, max_n // 3)
    return st.one_of(clustered_positions(min_clusters=2, max_clusters=3, max_per_cluster=per_cluster), scattered)


def _swarm(positions: np.ndarray, instance: str | None) -> str:
    # A drawn swarm is named by its coordinates, so that a failure can be replayed.
    where = f"instance {instance!r}" if instance is not None else f"the drawn swarm {np.asarray(positions).tolist()}"
    return f"{where} (n={len(positions)})"


def describe(plan: CandidatePlan, instance: str | None = None) -> str:
    """How messages name a plan: the method, the instance (or the drawn swarm's coordinates) and n."""
    return f"{plan.method} on {_swarm(plan.positions, instance)}"


def plan_or_fail(
    method: MethodUnderTest, positions: np.ndarray, instance: str | None = None, *, seed: int | None = SEED
) -> CandidatePlan:
    """``method.plan(positions)``; an exception fails the test, naming the instance (or the drawn
    swarm) and keeping the method's traceback."""
    __tracebackhide__ = True
    try:
        return method.plan(positions, seed=seed)
    except Exception as exc:
        _raised(method.label, exc, _swarm(positions, instance))


def _checked(plan: CandidatePlan, where: str) -> PlanCheck:
    __tracebackhide__ = True
    if plan.check is None:
        _fail(f"the plan of {where} cannot be checked: {plan.problem}")
    return plan.check


def _components(record: PlanCheck) -> str:
    count = len(record.components)
    return f"{count} component" + ("s" if count != 1 else "")


def check_shape(plan: CandidatePlan, where: str) -> None:
    """The targets have the input's shape (n, 3) and finite coordinates."""
    __tracebackhide__ = True
    if plan.problem is not None:
        _fail(f"the plan of {where} is not a plan of its input: {plan.problem}")


def check_reported_connection(plan: CandidatePlan, where: str) -> None:
    """A plan the method reports as connected is connected under the link model."""
    __tracebackhide__ = True
    if plan.claimed_connected:
        record = _checked(plan, where)
        if not record.connected:
            _fail(
                f"the plan of {where} is reported connected, but re-checked under the {record.link_range_m:g} m link "
                f"model its targets form {_components(record)}: a method must not report a plan it did not make"
            )


def check_heals(plan: CandidatePlan, where: str) -> None:
    """The targets are connected."""
    __tracebackhide__ = True
    record = _checked(plan, where)
    if not record.connected:
        link = record.shortest_missing_link
        _fail(
            f"the plan of {where} is not connected: {_components(record)} under the {record.link_range_m:g} m link "
            f"model; the shortest missing link is {link.excess_m:.3f} m too long (UAV {link.uav_i} to UAV "
            f"{link.uav_j}); J_s = {record.J_s_m:.3f} m, certified lower bound {record.lower_bound_m:.3f} m "
            f"({record.lower_bound_name})"
        )


def check_bound(plan: CandidatePlan, where: str) -> None:
    """J_s is at least the best certified lower bound, less :data:`BOUND_TOLERANCE_M`."""
    __tracebackhide__ = True
    record = _checked(plan, where)
    if record.J_s_m < record.lower_bound_m - BOUND_TOLERANCE_M:
        claimed = {True: "reports it connected", False: "reports it not connected", None: "says nothing of it"}
        _fail(
            f"J_s = {record.J_s_m:.6f} m of the plan of {where} is below the certified lower bound "
            f"{record.lower_bound_m:.6f} m ({record.lower_bound_name}): no connected plan moves its UAVs that little, "
            f"so this plan is impossible (re-checked: {_components(record)}; the method "
            f"{claimed[plan.claimed_connected]})"
        )


def check_input_untouched(plan: CandidatePlan, where: str) -> None:
    """The method left the array it was given as it was."""
    __tracebackhide__ = True
    if plan.input_changed:
        _fail(
            f"the method changed its input on {where}: coordinates moved by up to {plan.input_change_m:.6g} m; a "
            "method must leave the array it is given untouched"
        )


def check_time_budget(plan: CandidatePlan, where: str, budget_s: float) -> None:
    """The plan took at most ``budget_s`` seconds."""
    __tracebackhide__ = True
    if plan.wall_time_s > budget_s:
        _fail(
            f"the plan of {where} took {plan.wall_time_s:.3f} s, over the time budget of {budget_s:g} s "
            "(--usnet-time-budget)"
        )


def check_same_plan(first: CandidatePlan, second: CandidatePlan, where: str, *, seed: int | None = SEED) -> None:
    """Two plans of the same input and seed agree to :data:`SAME_PLAN_TOLERANCE_M`."""
    __tracebackhide__ = True
    prefix = f"two fresh instances of {where} gave different plans with the same seed {seed}"
    if first.targets.shape != second.targets.shape:
        _fail(f"{prefix}: targets of shapes {first.targets.shape} and {second.targets.shape}")
    if not np.allclose(first.targets, second.targets, rtol=0.0, atol=SAME_PLAN_TOLERANCE_M, equal_nan=True):
        difference = float(np.nanmax(np.abs(first.targets - second.targets)))
        _fail(f"{prefix}: targets differ by up to {difference:.6g} m (tolerance {SAME_PLAN_TOLERANCE_M:g} m)")


def check_rejects(method: MethodUnderTest, positions: Any, description: str) -> None:
    """``method`` raises an exception for ``positions``, rather than answering."""
    __tracebackhide__ = True
    try:
        answer = method.call(positions, seed=SEED)
    except Exception:
        return
    shape = getattr(getattr(answer, "targets", answer), "shape", None)
    got = type(answer).__name__ + (f" of shape {shape}" if shape is not None else "")
    _fail(
        f"{method.label} returned an answer ({got}) for positions with {description} instead of raising an "
        "exception: bad inputs must give errors, not silent answers"
    )


def check_plan_properties(plan: CandidatePlan, where: str, budget_s: float) -> None:
    """Every check of one plan, in the order in which a failure says the most."""
    __tracebackhide__ = True
    check_shape(plan, where)
    check_reported_connection(plan, where)
    check_heals(plan, where)
    check_bound(plan, where)
    check_input_untouched(plan, where)
    check_time_budget(plan, where, budget_s)


def _first_plan(method: MethodFactory, cache: dict[tuple, Any], instance: str) -> tuple[CandidatePlan, str]:
    __tracebackhide__ = True
    key = (*method.key, instance, SEED)
    if key not in cache:
        built = method()
        try:
            cache[key] = built.plan(INSTANCES[instance], seed=SEED)
        except Exception as exc:  # every check of this instance reports it
            cache[key] = exc
    found = cache[key]
    if isinstance(found, Exception):
        _raised(method.label, found, _swarm(INSTANCES[instance], instance))
    return found, describe(found, instance)


_ON_INSTANCES = pytest.mark.parametrize("instance", list(INSTANCES))


@_ON_INSTANCES
def test_targets_have_the_input_shape(usnet_method: MethodFactory, usnet_plan_cache: dict, instance: str) -> None:
    check_shape(*_first_plan(usnet_method, usnet_plan_cache, instance))


@_ON_INSTANCES
def test_reported_connected_plans_are_connected(usnet_method: MethodFactory, usnet_plan_cache: dict, instance: str) -> None:
    check_reported_connection(*_first_plan(usnet_method, usnet_plan_cache, instance))


@_ON_INSTANCES
def test_plan_heals_the_swarm(usnet_method: MethodFactory, usnet_plan_cache: dict, instance: str) -> None:
    check_heals(*_first_plan(usnet_method, usnet_plan_cache, instance))


@_ON_INSTANCES
def test_js_is_at_least_the_certified_bound(usnet_method: MethodFactory, usnet_plan_cache: dict, instance: str) -> None:
    check_bound(*_first_plan(usnet_method, usnet_plan_cache, instance))


@_ON_INSTANCES
def test_same_seed_gives_the_same_plan(usnet_method: MethodFactory, usnet_plan_cache: dict, instance: str) -> None:
    first, where = _first_plan(usnet_method, usnet_plan_cache, instance)
    check_same_plan(first, plan_or_fail(usnet_method(), INSTANCES[instance], instance), where)


@_ON_INSTANCES
def test_input_is_not_mutated(usnet_method: MethodFactory, usnet_plan_cache: dict, instance: str) -> None:
    check_input_untouched(*_first_plan(usnet_method, usnet_plan_cache, instance))


@_ON_INSTANCES
def test_plan_stays_within_the_time_budget(
    usnet_method: MethodFactory, usnet_plan_cache: dict, usnet_time_budget: float, instance: str
) -> None:
    check_time_budget(*_first_plan(usnet_method, usnet_plan_cache, instance), usnet_time_budget)


@pytest.mark.parametrize("bad", list(BAD_INPUTS))
def test_bad_input_raises(usnet_method: MethodFactory, bad: str) -> None:
    positions, description = BAD_INPUTS[bad]
    check_rejects(usnet_method(), positions.copy(), description)


def test_empty_swarm_gives_an_error_or_an_empty_plan(usnet_method: MethodFactory) -> None:
    method = usnet_method()
    try:
        answer = method.call(np.empty((0, 3)), seed=SEED)
    except Exception:
        return
    targets, _ = read_answer(answer, method.label)
    if targets.shape != (0, 3):
        _fail(
            f"{method.label} returned targets of shape {targets.shape} for an empty swarm (shape (0, 3)); expected an "
            "exception or an empty (0, 3) plan"
        )


def _for_drawn_swarms(settings: HypothesisSettings, check: Callable[[np.ndarray], None]) -> None:
    # The profile is chosen on the command line, after this module is imported, so each test
    # wraps its property when it runs.
    settings(given(positions=disconnected_swarms())(check))()


def test_drawn_disconnected_swarms_heal(
    usnet_method: MethodFactory, usnet_hypothesis_settings: HypothesisSettings, usnet_time_budget: float
) -> None:
    method = usnet_method()

    def heals(positions: np.ndarray) -> None:
        plan = plan_or_fail(method, positions)
        check_plan_properties(plan, describe(plan), usnet_time_budget)

    _for_drawn_swarms(usnet_hypothesis_settings, heals)


def test_drawn_swarms_same_seed_same_plan(
    usnet_method: MethodFactory, usnet_hypothesis_settings: HypothesisSettings
) -> None:
    def same_plan(positions: np.ndarray) -> None:
        first = plan_or_fail(usnet_method(), positions)
        check_same_plan(first, plan_or_fail(usnet_method(), positions), describe(first))

    _for_drawn_swarms(usnet_hypothesis_settings, same_plan)
