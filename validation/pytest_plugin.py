"""A pytest plugin that runs the toolkit's conformance suite against anyone's restoration method.

Installed with the toolkit (the ``usnet_opt`` entry point of the ``pytest11`` group), it loads in
every pytest run and does nothing until one of its options or fixtures is used:

``--usnet-method SPEC``
    The method under test: ``"module:attribute"`` naming a Planner or Controller class (the
    toolkit's or one of any shape with a ``plan(positions, *, seed)`` method), a factory of one,
    such an instance, or a planning function ``f(positions, *, seed) -> targets``; or the name of
    a registered method (``gco``, ``mst-socp``, ...). With it, pytest also collects
    :mod:`validation.conformance_suite`.
``--usnet-option KEY=VALUE``
    An option of the method's constructor, or a keyword of the planning function (repeatable;
    VALUE is read as JSON when it can be).
``--usnet-time-budget SECONDS``
    The longest one plan may take (default 30 s).
``--usnet-profile {ci,thorough}``
    How hard the properties search: the hypothesis profiles ``usnet-ci`` (25 derandomised
    examples per property) and ``usnet-thorough`` (1000 random ones). They are registered under
    these names so that a project's own ``ci`` profile is left alone.

Fixtures, usable in a project's own tests as well:

``usnet_method``
    A :class:`MethodFactory`; each call builds a fresh :class:`MethodUnderTest`, whose ``plan``
    returns a :class:`CandidatePlan` (the method's answer, re-checked by
    :func:`validation.check.check_plan`).
``usnet_method_spec``, ``usnet_method_options``
    What ``usnet_method`` is built from: the options' values. Override ``usnet_method_spec`` in a
    conftest (returning a spec string or the class or function itself) to test a method without
    the command-line option.
``usnet_time_budget``, ``usnet_hypothesis_settings``, ``usnet_plan_cache``
    The budget in seconds, the chosen hypothesis settings, and the suite's plans of the fixed
    instances (one plan per instance and seed, shared by the checks of one session).

This module imports only pytest at import time; numpy, hypothesis and the toolkit's modules are
imported when a fixture or the suite needs them.

Examples
--------
>>> factory = resolve_method("mst-socp")
>>> plan = factory().plan([[0.0, 0, 0], [300, 0, 0]], seed=0)
>>> plan.claimed_connected, plan.check.connected, round(plan.check.J_s_m, 3), round(plan.check.lower_bound_m, 3)
(True, True, 90.0, 90.0)
"""

from __future__ import annotations

import argparse
import copy
import functools
import importlib
import inspect
import json
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

import pytest

if TYPE_CHECKING:
    import numpy as np
    from hypothesis import settings as HypothesisSettings

    from validation.check import PlanCheck

__all__ = [
    "SUITE_PATH",
    "PROFILES",
    "CandidatePlan",
    "MethodUnderTest",
    "MethodFactory",
    "read_answer",
    "resolve_method",
    "hypothesis_settings",
    "pytest_addoption",
    "pytest_configure",
    "pytest_pycollect_makemodule",
    "pytest_report_header",
    "usnet_method_spec",
    "usnet_method_options",
    "usnet_method",
    "usnet_time_budget",
    "usnet_hypothesis_settings",
    "usnet_plan_cache",
]

#: The suite that ``--usnet-method`` adds to the collection.
SUITE_PATH = Path(__file__).with_name("conformance_suite.py")

#: ``--usnet-profile`` choice -> (hypothesis profile name, max_examples, derandomize).
PROFILES: dict[str, tuple[str, int, bool]] = {
    "ci": ("usnet-ci", 25, True),
    "thorough": ("usnet-thorough", 1000, False),
}

_DEFAULT_TIME_BUDGET_S = 30.0
_FACTORY_KEY = pytest.StashKey["MethodFactory"]()
_OPTIONS_KEY = pytest.StashKey["dict[str, Any]"]()
_PLANS_KEY = pytest.StashKey["dict[tuple, Any]"]()


@dataclass(frozen=True)
class CandidatePlan:
    """One answer of the method under test, as returned and as re-checked.

    Attributes
    ----------
    method : str
        The method's label (its spec).
    positions : ndarray (n, 3)
        The input, as it was before the call.
    targets : ndarray
        The method's targets as a float array, whatever their shape.
    claimed_connected : bool or None
        What the method said of its plan's connectivity (``None`` when it returned bare targets).
    wall_time_s : float
        The call's wall time.
    input_change_m : float
        The largest change the call made to the array it was given (0 when it left it alone;
        ``nan`` when it wrote a NaN into it).
    """

    method: str
    positions: np.ndarray
    targets: np.ndarray
    claimed_connected: bool | None
    wall_time_s: float
    input_change_m: float

    @property
    def n(self) -> int:
        """Number of UAVs of the input."""
        return int(self.positions.shape[0])

    @property
    def input_changed(self) -> bool:
        """Whether the call wrote to the array it was given (a NaN written counts)."""
        return self.input_change_m != 0.0

    @cached_property
    def problem(self) -> str | None:
        """Why the targets cannot be a plan of the positions (shape, non-finite rows), or None."""
        import numpy as np

        if self.targets.shape != self.positions.shape:
            return f"the targets have shape {self.targets.shape} instead of the input's {self.positions.shape}"
        bad = np.flatnonzero(~np.isfinite(self.targets).all(axis=1))
        if bad.size:
            return f"the targets of UAVs {bad.tolist()} (rows, counted from 0) are not finite"
        return None

    @cached_property
    def check(self) -> PlanCheck | None:
        """The plan re-checked by :func:`validation.check.check_plan` (None when :attr:`problem`)."""
        from validation.check import check_plan

        return None if self.problem is not None else check_plan(self.positions, self.targets)


class MethodUnderTest:
    """One instance of the method under test, planned with one call whatever its kind.

    Parameters
    ----------
    label : str
        How messages name the method.
    method : object
        The instance (or planning function) itself.

    Notes
    -----
    A toolkit :class:`~usnet_opt.methods.base.Planner` or ``Controller`` plans through
    :func:`usnet_opt.sim.planning.plan_with` (which calls a planner's own ``plan``, so a plan
    that claims more than its targets show is seen as the method made it); any other object
    through its ``plan(positions, seed=seed)``; a function as ``f(positions, seed=seed)``.
    """

    def __init__(self, label: str, method: Any) -> None:
        self.label = label
        self.method = method
        self._call = _planning_call(method, label)

    def __repr__(self) -> str:
        return f"MethodUnderTest({self.label!r})"

    def call(self, positions: Any, *, seed: int | None = 0) -> Any:
        """The method's raw answer for ``positions`` (no copy, no check: for bad inputs)."""
        return self._call(positions, seed)

    def plan(self, positions: Any, *, seed: int | None = 0) -> CandidatePlan:
        """Plan ``positions`` (n, 3) on a copy, timing the call and watching the copy for writes."""
        import numpy as np

        original = np.array(positions, dtype=float)
        given = original.copy()
        start = time.perf_counter()
        answer = self._call(given, seed)
        wall_time_s = time.perf_counter() - start
        targets, claimed = read_answer(answer, self.label)
        if np.array_equal(given, original, equal_nan=True):
            change = 0.0
        else:
            change = float(np.max(np.abs(given - original)))
        return CandidatePlan(self.label, original, targets, claimed, wall_time_s, change)


def read_answer(answer: Any, label: str) -> tuple[np.ndarray, bool | None]:
    """The targets (as a float array, copied) and the claimed connectivity of a method's answer.

    An answer is a plan object with ``targets`` (and perhaps ``connected``), a mapping with those
    keys, or the targets themselves.

    Raises
    ------
    TypeError
        When the targets cannot be read as an array of numbers.
    """
    import numpy as np

    if isinstance(answer, Mapping) and "targets" in answer:
        targets, claimed = answer["targets"], answer.get("connected")
    elif hasattr(answer, "targets"):
        targets, claimed = answer.targets, getattr(answer, "connected", None)
    else:
        targets, claimed = answer, None
    try:
        array = np.array(targets, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"The answer of {label} must be target positions (an (n, 3) array, or an object or mapping with "
            f"'targets'). Got {type(answer).__name__} instead."
        ) from exc
    return array, None if claimed is None else bool(claimed)


def _planning_call(method: Any, label: str) -> Callable[[Any, int | None], Any]:
    from usnet_opt.methods.base import RestorationMethod

    if isinstance(method, RestorationMethod):
        from usnet_opt.sim.planning import plan_with

        return lambda positions, seed: plan_with(method, positions, seed=seed)
    plan = getattr(method, "plan", None)
    if callable(plan):
        return lambda positions, seed: plan(positions, seed=seed)
    if callable(method):
        return lambda positions, seed: method(positions, seed=seed)
    raise TypeError(
        f"The method {label} must build a Planner or Controller, an object with a plan() method or a planning "
        f"function f(positions, *, seed). Got {type(method).__name__} instead."
    )


def _takes_positions(function: Callable[..., Any]) -> bool:
    # A planning function needs the positions; a factory is called with keyword options only.
    try:
        parameters = inspect.signature(function).parameters.values()
    except (TypeError, ValueError):  # no signature to read: call it as a planning function
        return True
    positional = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    return any(p.kind in positional and p.default is inspect.Parameter.empty for p in parameters)


def _is_method_object(target: Any) -> bool:
    from usnet_opt.methods.base import RestorationMethod

    return isinstance(target, RestorationMethod) or callable(getattr(target, "plan", None))


@dataclass(frozen=True)
class MethodFactory:
    """Builds fresh instances of the method under test (one per call).

    Attributes
    ----------
    label : str
        The spec, as messages name the method.
    build : callable
        Makes one new method object.
    options : dict
        Keyword options of the constructor or the planning function (already bound in ``build``).
    """

    label: str
    build: Callable[[], Any] = field(repr=False, compare=False)
    options: Mapping[str, Any] = field(default_factory=dict)

    def __call__(self) -> MethodUnderTest:
        """A fresh :class:`MethodUnderTest`."""
        return MethodUnderTest(self.label, self.build())

    @property
    def key(self) -> tuple[str, str]:
        """What identifies this method and its options (for caches)."""
        return self.label, json.dumps(dict(self.options), sort_keys=True, default=repr)


def _import_attribute(spec: str) -> Any:
    module_name, _, attribute = spec.partition(":")
    from usnet_opt.errors import NoSuchMethodError

    try:
        target: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise NoSuchMethodError(
            f"The method {spec!r} cannot be imported: {exc}. Is its folder on sys.path? Run `python -m pytest` "
            "from it, install its package, or set `pythonpath` in the pytest configuration."
        ) from exc
    for part in attribute.split("."):
        try:
            target = getattr(target, part)
        except AttributeError:
            raise NoSuchMethodError(f"The method {spec!r} names {part!r}, which {module_name} does not define.") from None
    return target


def _label(target: Any) -> str:
    return f"{getattr(target, '__module__', '?')}:{getattr(target, '__qualname__', type(target).__qualname__)}"


def resolve_method(spec: Any, options: Mapping[str, Any] | None = None) -> MethodFactory:
    """The factory of fresh instances of the method that ``spec`` names.

    Parameters
    ----------
    spec : str or object
        ``"module:attribute"`` (dotted attributes allowed), the name of a registered method, or the
        class, factory, instance or planning function itself.
    options : mapping, optional
        Keyword options of the constructor or factory, or of the planning function.

    Returns
    -------
    MethodFactory
        A class or factory is called with ``options`` for each instance; an instance is deep-copied
        (it takes no options); a planning function (one with a required positional parameter)
        gets ``options`` as keywords.

    Raises
    ------
    NoSuchMethodError
        When ``spec`` cannot be imported or is not a registered name.
    TypeError
        When it names nothing that plans, or an instance is given options.
    """
    options = dict(options or {})
    if isinstance(spec, str):
        if ":" in spec:
            label, target = spec, _import_attribute(spec)
        else:
            from usnet_opt.methods.registry import method_entry

            label, target = spec, method_entry(spec)
    else:
        label, target = _label(spec), spec

    if isinstance(target, type):
        build: Callable[[], Any] = functools.partial(target, **options)
    elif _is_method_object(target):
        if options:
            raise TypeError(
                f"The method {label} is an instance, so it takes no options. Got {sorted(options)}; name its class "
                "instead."
            )
        build = functools.partial(copy.deepcopy, target)
    elif callable(target) and _takes_positions(target):
        planner = functools.partial(target, **options) if options else target

        def build() -> Any:  # a function holds no state: every "instance" is the function
            return planner

    elif callable(target):
        build = functools.partial(target, **options)
    else:
        raise TypeError(
            f"The method {label} must be a class, a factory, an instance with a plan() method or a planning "
            f"function. Got {type(target).__name__} instead."
        )
    return MethodFactory(label=label, build=build, options=options)


def hypothesis_settings(profile: str = "ci") -> HypothesisSettings:
    """The hypothesis settings of ``--usnet-profile`` ``profile`` (registering both profiles).

    Every setting that matters is given, so that whichever profile a project loads, the suite
    searches as hard as its own profile says.
    """
    from hypothesis import HealthCheck, Phase, settings
    from hypothesis.errors import InvalidArgument

    name = PROFILES[profile][0]
    try:
        return settings.get_profile(name)
    except InvalidArgument:
        for each, examples, derandomize in PROFILES.values():
            # A derandomised run replays the same examples anyway: it needs no database.
            database = {"database": None} if derandomize else {}
            settings.register_profile(
                each,
                max_examples=examples,
                derandomize=derandomize,
                deadline=None,  # the time budget is checked per plan, with its own message
                print_blob=True,
                # Without the explain phase: it traces every line of the method under test (and of
                # numpy) while replaying a failure, which took 4 of the 6 s of a failing property.
                phases=[phase for phase in Phase if phase is not Phase.explain],
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
                **database,
            )
        return settings.get_profile(name)


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a number of seconds > 0. Got {text!r} instead")
    return value


def pytest_addoption(parser: pytest.Parser) -> None:
    """The ``--usnet-*`` options."""
    group = parser.getgroup("usnet-opt", "usnet-opt: conformance suite of a restoration method")
    group.addoption(
        "--usnet-method",
        metavar="SPEC",
        default=None,
        help="run the conformance suite on this method: module:attribute (a Planner or Controller class, factory, "
        "instance or planning function f(positions, *, seed)) or a registered name such as gco",
    )
    group.addoption(
        "--usnet-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="constructor option of the method, or keyword of its planning function (repeatable; VALUE read as "
        "JSON when it can be)",
    )
    group.addoption(
        "--usnet-time-budget",
        type=_seconds,
        default=_DEFAULT_TIME_BUDGET_S,
        metavar="SECONDS",
        help=f"the longest one plan may take (default {_DEFAULT_TIME_BUDGET_S:g})",
    )
    group.addoption(
        "--usnet-profile",
        choices=sorted(PROFILES),
        default="ci",
        help="hypothesis profile of the properties: ci (25 derandomised examples, default) or thorough (1000)",
    )


def pytest_configure(config: pytest.Config) -> None:
    """With ``--usnet-method``: check the method builds, and add the suite to the collection."""
    pairs = config.getoption("usnet_option")
    if pairs:
        from usnet_opt.commands._methods import parse_options
        from usnet_opt.errors import InvalidParameterError

        options: dict[str, Any] = {}
        for pair in pairs:  # one at a time, so that the message names the bad one
            try:
                options.update(parse_options([pair]))
            except InvalidParameterError:
                raise pytest.UsageError(f"The '--usnet-option' option must be KEY=VALUE. Got {pair!r} instead.") from None
        config.stash[_OPTIONS_KEY] = options
    spec = config.getoption("usnet_method")
    if spec is None:
        return
    options = config.stash.get(_OPTIONS_KEY, {})
    try:
        factory = resolve_method(spec, options)
        factory()  # fails now, once, rather than in every test
    except Exception as exc:
        raise pytest.UsageError(f"--usnet-method {spec}: {type(exc).__name__}: {exc}") from exc
    config.stash[_FACTORY_KEY] = factory
    # The suite is not named test_*.py (a project's own runs must not collect it); an explicit
    # argument is collected whatever its name, and pytest drops it if it overlaps another one.
    config.args.append(str(SUITE_PATH))


@pytest.hookimpl(tryfirst=True)
def pytest_pycollect_makemodule(module_path: Path, parent: pytest.Collector) -> pytest.Module | None:
    """Give the suite the node id ``validation/conformance_suite.py`` when it lies outside the
    rootdir (pytest would give it an empty one, and its tests ids like ``::test_plan_heals...``)."""
    if module_path.name != SUITE_PATH.name or module_path.resolve() != SUITE_PATH.resolve():
        return None
    if module_path.resolve().is_relative_to(parent.config.rootpath.resolve()):
        return None
    return pytest.Module.from_parent(parent, path=module_path, nodeid=f"{SUITE_PATH.parent.name}/{SUITE_PATH.name}")


def pytest_report_header(config: pytest.Config) -> str | None:
    """One header line naming the method under test, when there is one."""
    factory = config.stash.get(_FACTORY_KEY, None)
    if factory is None:
        return None
    return (
        f"usnet-opt conformance suite: {factory.label} options={dict(factory.options)} "
        f"profile=usnet-{config.getoption('usnet_profile')} time budget={config.getoption('usnet_time_budget'):g} s"
    )


@pytest.fixture
def usnet_method_spec(request: pytest.FixtureRequest) -> Any:
    """The method under test: ``--usnet-method``'s value (override to name one in a conftest)."""
    spec = request.config.getoption("usnet_method")
    if spec is None:
        pytest.skip("no method under test: pass --usnet-method SPEC, or override the usnet_method_spec fixture")
    return spec


@pytest.fixture
def usnet_method_options(request: pytest.FixtureRequest) -> dict[str, Any]:
    """The ``--usnet-option`` values, as keyword options."""
    return dict(request.config.stash.get(_OPTIONS_KEY, {}))


@pytest.fixture
def usnet_method(usnet_method_spec: Any, usnet_method_options: dict[str, Any]) -> MethodFactory:
    """A factory of fresh instances of the method under test (call it for each instance)."""
    return resolve_method(usnet_method_spec, usnet_method_options)


@pytest.fixture
def usnet_time_budget(request: pytest.FixtureRequest) -> float:
    """Seconds one plan may take (``--usnet-time-budget``)."""
    return float(request.config.getoption("usnet_time_budget"))


@pytest.fixture
def usnet_hypothesis_settings(request: pytest.FixtureRequest) -> HypothesisSettings:
    """The hypothesis settings of ``--usnet-profile``."""
    return hypothesis_settings(request.config.getoption("usnet_profile"))


@pytest.fixture
def usnet_plan_cache(request: pytest.FixtureRequest) -> dict[tuple, Any]:
    """The session's plans (or errors) of the suite's fixed instances, keyed by method, instance
    and seed, so that each check of an instance reads one plan instead of making its own."""
    return request.config.stash.setdefault(_PLANS_KEY, {})
