"""The pytest plugin (``validation.pytest_plugin``) run with pytester on good, broken and lying
planners, the example of docs/testing-your-planner.md, a user's own tests through the
``usnet_method`` fixture, and bad command lines."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path

import numpy as np
import pytest

from validation import pytest_plugin
from validation.conformance_suite import BAD_INPUTS, INSTANCES
from validation.pytest_plugin import MethodUnderTest, resolve_method

pytest_plugins = ["pytester"]

GUIDE = Path(__file__).resolve().parents[2] / "docs" / "testing-your-planner.md"

#: One test per check and fixed instance, one per bad input, the empty swarm and two properties.
SUITE_SIZE = 7 * len(INSTANCES) + len(BAD_INPUTS) + 3
#: The fixed instances whose input is disconnected (a planner that stays put fails on these).
DISCONNECTED = len(INSTANCES) - 1

PLANNERS = '''
import numpy as np

from solvers.tree_socp import mst_socp
from usnet_opt.links import DEFAULT_LINK_MODEL
from usnet_opt.methods.base import Planner


class TreePlanner:
    """The toolkit's MST tree SOCP behind a plan() of its own (it subclasses nothing)."""

    def __init__(self, *, tag="plain"):
        self.tag = tag

    def plan(self, positions, *, seed=0):
        # Only the targets are returned, and the tree SOCP's targets do not depend on the lower
        # bound it reports (the suite certifies J_s with its own): skip computing that bound.
        return mst_socp(np.asarray(positions), lower_bound=0.0).positions


def returns_input(positions, *, seed=0):
    """Broken: the UAVs stay where they are, and bad inputs go through."""
    return np.array(positions, dtype=float)


class Liar(Planner):
    """Broken: stays put, and reports the plan as connected."""

    name = "liar"

    def _targets(self, positions, *, link_model, seed):
        return positions.copy(), {}

    def plan(self, positions, *, link_model=DEFAULT_LINK_MODEL, seed=0):
        plan = super().plan(positions, link_model=link_model, seed=seed)
        plan.connected = True
        return plan
'''


@pytest.fixture
def planners(pytester: pytest.Pytester) -> pytest.Pytester:
    pytester.makepyfile(planners=PLANNERS)
    pytester.syspathinsert()
    return pytester


def _guide_example() -> tuple[str, list[str]]:
    """The guide's example planner and the pytest arguments of its command."""
    section = GUIDE.read_text()
    code = re.search(r"```python\n(.*?)```", section, flags=re.S).group(1)
    command = re.search(r"```bash\n(.*?)```", section, flags=re.S).group(1)
    words = shlex.split(command, comments=True)
    return code, words[words.index("pytest") + 1 :]


def test_the_entry_point_names_the_plugin():
    names = {entry.name: entry.value for entry in entry_points(group="pytest11")}
    assert names.get("usnet_opt") == "validation.pytest_plugin"


def test_a_good_planner_passes_every_check(planners):
    result = planners.runpytest("--usnet-method", "planners:TreePlanner", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=SUITE_SIZE)
    result.stdout.fnmatch_lines(["usnet-opt conformance suite: planners:TreePlanner options={} profile=usnet-ci*"])


def test_the_guide_example_passes_under_both_import_modes(pytester):
    code, arguments = _guide_example()
    module = arguments[arguments.index("--usnet-method") + 1].split(":")[0]
    pytester.makepyfile(**{module: code})
    pytester.syspathinsert()
    for mode in ("prepend", "importlib"):
        result = pytester.runpytest(*arguments, f"--import-mode={mode}", "-p", "no:cacheprovider")
        result.assert_outcomes(passed=SUITE_SIZE)


def test_a_planner_that_stays_put_fails_with_clear_messages(planners):
    result = planners.runpytest("--usnet-method", "planners:returns_input", "-p", "no:cacheprovider")
    # Heal and bound on each disconnected instance, the four bad inputs, and the heal property.
    failed = 2 * DISCONNECTED + len(BAD_INPUTS) + 1
    result.assert_outcomes(failed=failed, passed=SUITE_SIZE - failed)
    result.stdout.fnmatch_lines(
        [
            "the plan of planners:returns_input on instance 'two-clusters' (n=8) is not connected: 2 components under "
            "the 120 m link model; the shortest missing link is 272.078 m too long (UAV 1 to UAV 4); J_s = 0.000 m, "
            "certified lower bound 136.039 m (mst-bottleneck)",
            "J_s = 0.000000 m of the plan of planners:returns_input on instance 'two-apart' (n=2) is below the "
            "certified lower bound 90.000000 m (mst-bottleneck): no connected plan moves its UAVs that little, so "
            "this plan is impossible*",
            "planners:returns_input returned an answer (ndarray of shape (3, 3)) for positions with a NaN coordinate "
            "instead of raising an exception: bad inputs must give errors, not silent answers",
            "the plan of planners:returns_input on the drawn swarm * (n=*) is not connected: *",
            "FAILED validation/conformance_suite.py::test_plan_heals_the_swarm?three-groups-3d?*",
        ]
    )
    # The connected instance is healed by staying put; nothing is reported about the others' checks.
    result.stdout.no_fnmatch_line("*already-connected*")
    result.stdout.no_fnmatch_line("*changed its input*")


def test_a_planner_that_lies_about_connectivity_is_caught(planners):
    result = planners.runpytest(
        "--usnet-method", "planners:Liar", "-p", "no:cacheprovider", "-k", "reported or drawn_disconnected"
    )
    result.assert_outcomes(failed=DISCONNECTED + 1, passed=1)
    result.stdout.fnmatch_lines(
        [
            "the plan of planners:Liar on instance 'coincident' (n=4) is reported connected, but re-checked under the "
            "120 m link model its targets form 2 components: a method must not report a plan it did not make",
            "the plan of planners:Liar on the drawn swarm * is reported connected, but *",
        ]
    )


def test_a_slow_plan_fails_the_time_budget(planners):
    result = planners.runpytest(
        "--usnet-method", "planners:TreePlanner", "--usnet-time-budget", "1e-9", "-k", "time_budget",
        "-p", "no:cacheprovider",
    )
    result.assert_outcomes(failed=len(INSTANCES))
    result.stdout.fnmatch_lines(
        ["the plan of planners:TreePlanner on instance 'two-apart' (n=2) took * s, over the time budget of 1e-09 s "
         "(--usnet-time-budget)"]
    )


def test_own_tests_use_the_fixture_and_the_suite(planners):
    code, _ = _guide_example()
    planners.makepyfile(my_planner=code)
    planners.makeconftest(
        """
        import pytest

        @pytest.fixture
        def usnet_method_spec():
            return "my_planner:shrink"
        """
    )
    planners.makepyfile(
        test_mine="""
        from validation.conformance_suite import INSTANCES, check_heals, describe, plan_or_fail

        def test_two_fresh_instances(usnet_method):
            first, second = usnet_method(), usnet_method()
            plan = plan_or_fail(first, INSTANCES["two-apart"])
            check_heals(plan, describe(plan, "two-apart"))
            assert plan.targets.tolist() == second.plan(INSTANCES["two-apart"]).targets.tolist()
        """,
        test_suite_here="from validation.conformance_suite import *\n",
    )
    result = planners.runpytest("-p", "no:cacheprovider")
    result.assert_outcomes(passed=SUITE_SIZE + 1)


def test_options_reach_the_constructor(planners):
    planners.makepyfile(
        test_options="""
        def test_tag(usnet_method, usnet_time_budget):
            assert usnet_method().method.tag == {"a": 1}
            assert usnet_time_budget == 2.5
        """
    )
    result = planners.runpytest(
        "--usnet-method", "planners:TreePlanner", "--usnet-option", 'tag={"a": 1}', "--usnet-time-budget", "2.5",
        "-p", "no:cacheprovider", "test_options.py", "-k", "test_tag",
    )
    result.assert_outcomes(passed=1)


def test_without_its_options_the_plugin_is_inert(pytester):
    pytester.makepyfile(
        test_plain="""
        def test_plain():
            pass

        def test_needs_a_method(usnet_method):
            pass
        """
    )
    result = pytester.runpytest("-p", "no:cacheprovider", "-rs")
    result.assert_outcomes(passed=1, skipped=1)
    result.stdout.fnmatch_lines(["*no method under test: pass --usnet-method SPEC, or override the usnet_method_spec*"])
    result.stdout.no_fnmatch_line("*conformance*")


def test_importing_the_plugin_imports_only_pytest():
    # The validation package itself is imported first: only what the plugin adds is measured.
    script = (
        "import sys, validation; before = set(sys.modules); import validation.pytest_plugin; "
        "print(*sorted({m.split('.')[0] for m in set(sys.modules) - before}))"
    )
    added = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout.split()
    assert not {"hypothesis", "torch", "solvers", "cvxpy"} & set(added), added


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--usnet-method", "nowhere_at_all:Planner"], "*'nowhere_at_all:Planner' cannot be imported*sys.path*"),
        (["--usnet-method", "planners:Nothing"], "*'planners:Nothing' names 'Nothing', which planners does not define*"),
        (["--usnet-method", "no-such-method"], "*must be one of [[]*'gco'*Got 'no-such-method' instead*"),
        (["--usnet-method", "planners:TreePlanner", "--usnet-option", "tag"], "*'--usnet-option' option must be KEY=VALUE. Got 'tag'*"),
        (["--usnet-method", "planners:TreePlanner", "--usnet-option", "colour=red"], "*TypeError*colour*"),
        (["--usnet-time-budget", "-1"], "*--usnet-time-budget: must be a number of seconds > 0. Got '-1' instead*"),
    ],
)
def test_a_bad_command_line_is_a_usage_error(planners, arguments, message):
    result = planners.runpytest(*arguments, "-p", "no:cacheprovider")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    result.stderr.fnmatch_lines([message])


def test_resolve_takes_classes_instances_functions_and_registered_names():
    two_apart = INSTANCES["two-apart"]

    def stay(positions, *, seed=0, offset=0.0):
        return np.asarray(positions) + offset

    moved = resolve_method(stay, {"offset": 1.0})().plan(two_apart)
    assert moved.targets.tolist() == (two_apart + 1.0).tolist() and moved.claimed_connected is None

    cen = resolve_method("cen")  # a controller, flown until the swarm connects
    plan = cen().plan(two_apart)
    assert plan.claimed_connected and plan.check.connected and plan.wall_time_s > 0

    from usnet_opt.methods.cen import CEN

    instance = CEN()
    copies = resolve_method(instance)
    assert copies().method is not instance and copies().method is not copies().method
    with pytest.raises(TypeError, match="is an instance, so it takes no options"):
        resolve_method(instance, {"speed": 1})
    with pytest.raises(TypeError, match="must be a class, a factory"):
        resolve_method(3)
    with pytest.raises(TypeError, match="must build a Planner or Controller"):
        MethodUnderTest("nothing", 3)


def test_a_plan_that_writes_to_its_input_is_seen():
    def scribble(positions, *, seed=0):
        positions[0, 0] = np.nan
        return positions

    plan = resolve_method(scribble)().plan(INSTANCES["two-apart"])
    assert plan.input_changed and np.isnan(plan.input_change_m)
    assert plan.problem == "the targets of UAVs [0] (rows, counted from 0) are not finite" and plan.check is None


def test_both_profiles_are_registered_under_their_own_names():
    from hypothesis import settings

    assert pytest_plugin.hypothesis_settings("thorough").max_examples == 1000
    ci = settings.get_profile("usnet-ci")
    assert (ci.max_examples, ci.derandomize, ci.deadline, ci.database) == (25, True, None, None)
    assert pytest_plugin.SUITE_PATH.is_file()
