"""MisocpOptions: validation with the toolkit's message template, round trips, the planner's describe()."""

import dataclasses
import json
import pickle

import numpy as np
import pytest

from solvers.misocp import MisocpOptions, solve_misocp
from solvers.planners import MISOCPPlanner
from usnet_opt.errors import InvalidParameterError
from usnet_opt.methods.registry import get_method

from tests.solvers.conftest import ANSWER_TOLERANCE, KNOWN_ANSWERS

FIELDS = [field.name for field in dataclasses.fields(MisocpOptions)]


@pytest.mark.parametrize(
    "name, value",
    [
        ("time_limit", 0),
        ("time_limit", -1.0),
        ("time_limit", float("inf")),
        ("gap_limit", 2.0),
        ("gap_limit", float("nan")),
        ("tree_search", 1.5),
        ("tree_search", "half"),
        ("connectivity", "magic"),
        ("cuts", ("magic",)),
        ("cuts", 3),
        ("workers", 3),
        ("workers", True),
        ("scip_params", {"limits/nodes": [1, 2]}),
        ("scip_params", "limits/nodes=1"),
        ("prune", "false"),
        ("warm_start", 1),
        ("verbose", None),
    ],
)
def test_bad_value_names_the_parameter(name, value):
    with pytest.raises(InvalidParameterError, match=rf"^The '{name}' parameter of MisocpOptions must be .* Got .* instead\.$"):
        MisocpOptions(**{name: value})


def test_unknown_option_is_refused_by_name_everywhere():
    for build in (
        lambda: MisocpOptions.from_dict({"time_limit": 5, "no_such": 1}),
        lambda: MisocpOptions().with_changes(no_such=1),
        lambda: MISOCPPlanner(no_such=1),
        lambda: solve_misocp(KNOWN_ANSWERS["two-points"][0], no_such=1),
    ):
        with pytest.raises(InvalidParameterError, match="'no_such'"):
            build()


def test_defaults_are_the_documented_ones_and_frozen():
    options = MisocpOptions()
    assert options.to_dict() == {
        "time_limit": 60.0, "gap_limit": 1e-4, "prune": True, "warm_start": True, "use_bounds": True,
        "shortcut": True, "connectivity": "single-flow", "cuts": ["two-hop"], "bisection": True,
        "tree_search": 0.5, "merges": 0.2, "seed": 0, "propagate": True, "proof_restarts": False, "proof_race": True, "workers": None,
        "scip_params": {},
        "verbose": False,
    }
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.time_limit = 1.0  # type: ignore[misc]


def test_values_are_normalised():
    options = MisocpOptions(time_limit=5, cuts="two-hop", workers=np.int64(2), scip_params={"limits/nodes": np.int64(7)},
                            prune=np.bool_(False))
    assert options.time_limit == 5.0 and isinstance(options.time_limit, float)
    assert options.cuts == ("two-hop",)
    assert options.workers == 2 and type(options.workers) is int
    assert options.scip_params == (("limits/nodes", 7),) and options.scip_parameters == {"limits/nodes": 7}
    assert options.prune is False
    hash(options)  # immutable all the way down, so usable as a key


def test_round_trip_through_dict_json_and_pickle():
    options = MisocpOptions(
        time_limit=12.5, gap_limit=0.01, prune=False, warm_start=False, use_bounds=False, shortcut=False,
        connectivity="cuts", cuts=(), bisection=False, tree_search=0.0, propagate=False, workers=1,
        scip_params={"limits/nodes": 10, "display/verblevel": 0}, verbose=True,
    )
    payload = options.to_dict()
    assert sorted(payload) == sorted(FIELDS)
    assert MisocpOptions.from_dict(payload) == options
    assert MisocpOptions.from_dict(json.loads(json.dumps(payload))) == options
    # The options travel whole to SCIP's spawned process.
    assert pickle.loads(pickle.dumps(options)) == options
    assert MisocpOptions.from_dict({"tree_search": 0}) == MisocpOptions(tree_search=0.0)


def test_with_changes_validates_again():
    options = MisocpOptions(time_limit=5)
    assert options.with_changes(connectivity="multi-flow").connectivity == "multi-flow"
    assert options.with_changes(connectivity="multi-flow").time_limit == 5.0
    with pytest.raises(InvalidParameterError, match="'gap_limit'"):
        options.with_changes(gap_limit=-1)


def test_planner_describe_shows_every_option():
    planner = MISOCPPlanner(time_limit=20, connectivity="cuts", cuts=["two-hop", "coupled-cones"], workers=1)
    described = planner.describe()
    assert described["name"] == "misocp" and described["kind"] == "planner"
    assert {key: described[key] for key in FIELDS} == planner.options.to_dict()
    assert described["time_limit"] == 20.0 and described["connectivity"] == "cuts"
    assert described["cuts"] == ["two-hop", "coupled-cones"] and described["workers"] == 1
    json.dumps(described, allow_nan=False)


def test_planner_takes_an_options_object_with_overrides():
    base = MisocpOptions(time_limit=10, tree_search=0)
    planner = MISOCPPlanner(options=base, gap_limit=0.01)
    assert planner.options == base.with_changes(gap_limit=0.01)
    assert get_method("misocp", options=base).options is base
    with pytest.raises(InvalidParameterError, match="'options'"):
        MISOCPPlanner(options={"time_limit": 10})


def test_planner_keyword_arguments_of_before_still_work():
    planner = get_method("misocp", time_limit=15.0, gap_limit=1e-3, prune=False, warm_start=False, tree_search=0.2)
    options = planner.options
    assert (options.time_limit, options.gap_limit, options.prune, options.warm_start, options.tree_search) == (
        15.0, 1e-3, False, False, 0.2
    )


@pytest.mark.solver
def test_options_object_and_keywords_give_the_same_solve():
    positions, optimum = KNOWN_ANSWERS["three-collinear"]
    options = MisocpOptions(time_limit=30, tree_search=0, shortcut=False, connectivity="cuts")
    by_object = solve_misocp(positions, options=options)
    by_keywords = solve_misocp(positions, time_limit=30, tree_search=0, shortcut=False, connectivity="cuts")
    assert by_object.J_s_m == pytest.approx(optimum, abs=ANSWER_TOLERANCE)
    assert by_keywords.J_s_m == pytest.approx(by_object.J_s_m, abs=1e-9)
    assert by_object.details.options == options.to_dict() == by_keywords.details.options
