"""The ledger's evidence in readable form (reports/evidence.py)."""

from __future__ import annotations

import json

import pytest

from reports.evidence import raw_evidence, readable_evidence, split_unit, value_text


def _tables(blocks: list[dict]) -> dict[str, dict]:
    return {block["title"]: block for block in blocks if block["kind"] == "table"}


def _bullets(blocks: list[dict]) -> list[str]:
    return [item for block in blocks if block["kind"] == "bullets" for item in block["items"]]


@pytest.mark.parametrize(
    ("key", "expected"),
    [
        ("range_as_printed_m", ("range as printed", "m")),
        ("time_s", ("time", "s")),
        ("mean_J_s_steps", ("mean J_s", "steps")),
        ("link_budget_db", ("link budget", "dB")),
        ("L_max_at_0.3_over_minimum", ("L_max at 0.3 over minimum", None)),
        ("planner_runs", ("planner runs", None)),  # "_s" only as a suffix of its own
        ("J_c_G_crmgcm_glob", ("J_c_G crmgcm glob", None)),
    ],
)
def test_units_from_key_suffixes(key, expected):
    assert split_unit(key) == expected


def test_scalars_are_bullets_with_units():
    blocks = readable_evidence({"range_rician_form_m": 114.7361172547982, "link_budget_db": 40.62, "instances": 6,
                                "holds": False, "note": "as printed"})
    assert blocks == [{"kind": "bullets", "items": ["range rician form: 114.7 m", "link budget: 40.62 dB",
                                                    "instances: 6", "holds: no", "note: as printed"]}]


def test_per_setting_dict_is_a_table_with_settings_as_columns():
    evidence = {"settings": {
        "fair": {"crmgc_mean_time_per_step_s": 0.1235, "setting": {"preset": "fair", "width": 128}},
        "paper": {"crmgc_mean_time_per_step_s": 0.03199, "setting": {"preset": "paper", "width": 128},
                  "extra": True},
    }}
    (table,) = readable_evidence(evidence)
    assert table["columns"] == ["", "fair", "paper"]
    rows = {row[0]: row[1:] for row in table["rows"]}
    assert rows["crmgc mean time per step [s]"] == ["0.1235", "0.03199"]
    assert rows["preset"] == ["fair", "paper"]  # a setting's facts shrink to its preset's name
    assert rows["extra"] == ["\u2013", "yes"]  # a row one setting lacks
    assert not any("width" in label for label in rows)


def test_per_count_dicts_are_tables_with_counts_as_rows():
    evidence = {
        "baselines_mean_steps_to_connect": {"cen": {"10": 25.0, "100": 192.5}, "hero": {"100": 450.0, "10": 17.5}},
        "fastest_baseline_per_count": {"100": "cen", "10": "hero"},
    }
    tables = _tables(readable_evidence(evidence))
    by_method = tables["baselines mean steps to connect"]
    assert by_method["columns"] == ["", "cen", "hero"]
    assert by_method["rows"] == [["10", "25", "17.5"], ["100", "192.5", "450"]]  # counts sorted as numbers
    assert tables["fastest baseline per count"]["rows"] == [["10", "hero"], ["100", "cen"]]


def test_long_lists_are_summarised_and_short_ones_kept():
    bullets = _bullets(readable_evidence({"mean_L_max_m": [403.2, 302.4, 319.3, 302.1, 322.1, 383.7, 441.1, 676.8],
                                          "k_star": [2, 1, 2]}))
    assert bullets == ["mean L_max: 8 values, 302.1 .. 676.8 m (first 403.2, last 676.8)", "k star: [2, 1, 2]"]


def test_many_cases_are_min_median_max_and_few_are_columns():
    cases = [{"J_s_m": float(v), "connected": True, "seed": i} for i, v in enumerate((300, 100, 200, 400))]
    (many,) = readable_evidence({"cases": cases})
    assert many["columns"] == ["", "min", "median", "max"]
    assert dict((row[0], row[1:]) for row in many["rows"])["J_s [m]"] == ["100", "250", "400"]
    (few,) = readable_evidence({"cases": cases[:2]})
    assert few["columns"] == ["", "1", "2"] and ["J_s [m]", "300", "100"] in few["rows"]


def test_tables_are_cut_and_say_how_much_is_left():
    (table,) = readable_evidence({"settings": {"fair": {f"value_{i}": i for i in range(20)}}})
    assert len(table["rows"]) == 10 and table["note"] == "10 more rows in the raw JSON"


def test_setting_facts_shrink_to_the_preset_and_long_cells_are_cut():
    facts = {"preset": "paper", "meta_update": "gradient", "width": 128}
    (table,) = readable_evidence({"settings": {"paper": facts, "fair": {**facts, "preset": "fair"}}})
    assert table["rows"] == [["preset", "paper", "fair"]]
    (table,) = readable_evidence({"settings": {"paper": {"source": "x" * 100}}})
    assert table["rows"][0][1] == "x" * 77 + "..."


def test_none_and_strings():
    assert readable_evidence(None) == []
    assert readable_evidence("no evidence") == [{"kind": "bullets", "items": ["no evidence"]}]
    assert value_text(None) == "none" and value_text(8.580000000317038e-05, "s") == "8.58e-05 s"


def test_raw_evidence_is_the_whole_json():
    evidence = {"b": {"nested": [1, 2, {"deep": None}]}, "a": 1.5}
    assert json.loads(raw_evidence(evidence)) == evidence
    assert raw_evidence(evidence).index('"a"') < raw_evidence(evidence).index('"b"')  # keys sorted


def test_numbers_and_empty_values_read_as_words():
    # "1.648e+04" broke across a narrow cell; "failures: []" is Python, not English (issue 32)
    bullets = _bullets(readable_evidence({"ratio": 16480.2, "failures": [], "counts": {}, "tiny": 2.5e-5, "big": 3.2e7}))
    assert bullets == ["ratio: 16480", "failures: none", "counts: none", "tiny: 2.5e-05", "big: 3.2e+07"]
