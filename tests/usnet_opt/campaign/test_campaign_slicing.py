"""Tests of usnet_opt.campaign.slicing and ``usnet-opt report --slice``."""

from __future__ import annotations

import json
from types import SimpleNamespace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usnet_opt.campaign import ResultStore, Trial
from usnet_opt.campaign.slicing import slice_tag, stratified_slice
from usnet_opt.errors import InvalidParameterError

REGISTRY = {"square": "usnet_opt.campaign.examples:square"}


@settings(max_examples=60, deadline=None)
@given(
    sizes=st.lists(st.integers(1, 30), min_size=1, max_size=6),
    fraction=st.floats(0.01, 1.0),
    shuffle_seed=st.integers(0, 10_000),
)
def test_a_slice_keeps_every_stratum_and_its_lowest_seeds(sizes, fraction, shuffle_seed):
    import math
    import random

    trials = [Trial("sweep", {"stratum": index}, seed=3 * s + 1) for index, n in enumerate(sizes) for s in range(n)]
    random.Random(shuffle_seed).shuffle(trials)
    kept = stratified_slice(trials + trials[:3], fraction)  # duplicates count once
    assert len({t.key for t in kept}) == len(kept)
    assert [t for t in trials if t in kept] == kept  # the campaign's order
    for index, n in enumerate(sizes):
        seeds = sorted(t.seed for t in kept if t.parameters["stratum"] == index)
        expected = max(1, math.ceil(fraction * n - 1e-9))
        assert seeds == [3 * s + 1 for s in range(expected)]
    assert stratified_slice(trials, 1.0) == list(dict.fromkeys(trials))


def test_strata_are_per_experiment_and_version_and_bad_fractions_are_refused():
    trials = ([Trial("a", {"x": 1}, seed=s) for s in range(10)] + [Trial("b", {"x": 1}, seed=s) for s in range(10)]
              + [Trial("a", {"x": 1}, seed=s, version="2") for s in range(10)])
    kept = stratified_slice(trials, 0.3)
    assert [(t.experiment, t.version, t.seed) for t in kept] == [
        ("a", None, 0), ("a", None, 1), ("a", None, 2), ("b", None, 0), ("b", None, 1), ("b", None, 2),
        ("a", "2", 0), ("a", "2", 1), ("a", "2", 2)]
    for bad in (0, -0.5, 1.5, float("nan"), True, "0.5"):
        with pytest.raises(InvalidParameterError, match="'fraction' parameter of stratified_slice"):
            stratified_slice(trials, bad)
    with pytest.raises(InvalidParameterError, match="an iterable of Trial"):
        stratified_slice([("a", 1)], 0.5)
    assert slice_tag("paper [methods: cen]", 0.5) == "paper [methods: cen] [slice 0.5]"


@pytest.fixture
def square_catalogue(monkeypatch):
    """``usnet-opt report`` over 3 strata x 8 seeds of the example ``square`` experiment."""
    import validation.experiments as experiments

    trials = [Trial("square", {"x": x}, seed=s) for x in range(3) for s in range(8)]
    monkeypatch.setattr(experiments, "campaign_trials", lambda profile, only=None, methods=None: list(trials))
    monkeypatch.setattr(experiments, "trial_registry", lambda: dict(REGISTRY))
    monkeypatch.setattr("reports.html.build_report",
                        lambda store, out, profile=None, only=None, **rendering: SimpleNamespace(html=out / "index.html", pdf=None))
    return trials


@pytest.mark.timeout(120)
def test_report_slice_runs_the_slice_under_its_own_tag_then_the_rest(tmp_path, capsys, square_catalogue):
    from usnet_opt.cli import main

    out = tmp_path / "out"
    common = ["report", "--profile", "paper", "--executor", "in-process", "--no-pdf", "--no-progress", "--json",
              "--out", str(out)]
    assert main([*common, "--slice", "0.25"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["tag"] == "paper [slice 0.25]" and summary["campaign"]["n_ok"] == 6
    with ResultStore(out / "results.sqlite") as store:
        assert len(store) == 6 and store.tags() == ["paper [slice 0.25]"]
        assert sorted(len(keys) for keys in store.plan("paper [slice 0.25]").values()) == [6]
    # The whole profile afterwards runs only the trials the slice left out.
    assert main(common) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["tag"] == "paper" and summary["campaign"]["n_ok"] == 18 and summary["campaign"]["n_skipped"] == 6
    # The estimate of a slice prices the slice only.
    assert main(["report", "--profile", "paper", "--estimate", "--slice", "0.5", "--sample-per-experiment", "1",
                 "--no-progress", "--json", "--out", str(tmp_path / "estimate")]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["slice"] == 0.5 and payload["n_trials"] == 12


@pytest.mark.parametrize("argv, message", [
    (["--slice", "0"], "The '--slice' option of usnet-opt report must be a number in (0, 1]"),
    (["--slice", "1.5"], "The '--slice' option of usnet-opt report must be a number in (0, 1]"),
    (["--slice", "nan"], "The '--slice' option of usnet-opt report must be a number in (0, 1]"),
    (["--slice", "0.5", "--compare", "a.sqlite", "b.sqlite"], "'--slice' option of usnet-opt report must be used without --compare"),
])
def test_report_refuses_a_bad_slice_with_exit_status_2(tmp_path, capsys, argv, message):
    from usnet_opt.cli import main

    assert main(["report", *argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()
