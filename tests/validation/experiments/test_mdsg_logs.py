"""The mdsg experiment: its trials, a real trial's record, and the report's table and figure."""

import pytest

from reports.mdsg_figures import mdsg_figure
from reports.mdsg_tables import comparison_note, mdsg_comparison
from validation.experiments.mdsg_logs import QUICK_CASES, QUICK_LABELS, Record, build_trials, logged_step, mdsg_trial


def test_trials_cover_every_label_and_case_in_paper_and_a_cheap_slice_in_quick():
    quick = build_trials("quick")
    assert {t.parameters["label"] for t in quick} == set(QUICK_LABELS) and len(quick) == len(QUICK_LABELS) * QUICK_CASES
    trials = build_trials("paper", counts=(10,))
    cases = {}
    for trial in trials:
        cases.setdefault(trial.parameters["label"], []).append(trial.seed)
    assert len(cases) == 9 and {len(found) for label, found in cases.items() if label != "demd"} == {17}
    # DEMD (a width-512 GCN per case) runs the first 10 cases, which every other label runs too.
    assert cases["demd"] == cases["cen"][:10] and len(trials) == 8 * 17 + 10


def test_a_real_trial_matches_its_logged_convention_and_feeds_the_table():
    trial = build_trials("paper", ("mdsg-apf",), counts=(10,), max_cases=1)[0]
    metrics = mdsg_trial(trial.parameters, trial.seed)
    record = Record.from_dict(metrics)
    assert record.healed and record.logged_steps == record.steps_to_connect and record.case == 26
    table = mdsg_comparison([{"experiment": "mdsg", "status": "ok", "metrics": metrics}])
    row = table.iloc[0]
    assert row["logs_capped_mean"] == 11  # MDSG-APF's logged step on case 26 at 10 destroyed
    assert row["toolkit_capped_mean"] == record.logged_steps and comparison_note(table)
    assert mdsg_figure(table) is not None


def test_logged_step_caps_at_the_horizon():
    assert logged_step(None, 500) == 499 and logged_step(1, 500) == 1 and logged_step(500, 500) == 499


@pytest.mark.parametrize(("destroyed", "case", "logged"), [(10, 26, 149), (50, 0, 187), (150, 0, 251)])
def test_cen_reproduces_the_logged_steps_exactly(destroyed, case, logged):
    # CEN is the same deterministic rule in both codes: the cross-implementation check's anchor.
    metrics = mdsg_trial({"method": "cen", "label": "cen", "destroyed": destroyed}, case)
    assert metrics["logged_steps"] == metrics["log_steps_same_case"] == logged


def test_an_unknown_case_is_refused():
    with pytest.raises(ValueError):
        mdsg_trial({"method": "cen", "destroyed": 10}, 0)
