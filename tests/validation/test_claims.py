"""Tests of the claims ledger (validation.claims) and ``usnet-opt verify``."""

from __future__ import annotations

import json

import pytest

from usnet_opt.cli import main
from usnet_opt.errors import InvalidParameterError
from validation import claims
from validation.claim_helpers import verdict_over_settings
from validation.claims import CLAIMS, ClaimOutcome, run_claim, run_ledger
from validation.claims import gcn as claims_gcn
from validation.claims.settings import crmgc_options
from validation.claims.shared import destroyed_instances

REQUIRED = {
    "link-range-120m", "small-scale-negligible", "algorithm-1-minimal", "proposition-1-contraction",
    "proposition-1-fixed-point", "epsilon-range", "eta-epsilon-choice", "proposition-2", "k-star-exists",
    "centre-bound", "fig11-crmgc-fastest", "fig10-meta-initialisation", "jc-ratio-98", "fig17-online-time",
    "crmgc-minimises-js", "eigen-count-equals-clusters", "fig6-vrg-connects-at-c1", "fig9-meta-loss",
    "eta-reading", "cluster-term-zero-gradient", "one-network-for-every-n",
}
#: Claims about CR-MGC / CR-MGCM, each judged under several settings (issue 16).
SETTING_CLAIMS = {
    "fig9-meta-loss", "fig10-meta-initialisation", "fig11-crmgc-fastest", "fig17-online-time", "jc-ratio-98",
    "crmgc-minimises-js",
}


def test_every_required_claim_is_in_the_ledger():
    assert REQUIRED <= set(CLAIMS)
    for claim in CLAIMS.values():
        assert claim.source and claim.statement and claim.check


def test_the_ledger_lists_claims_as_their_modules_declare_them():
    # Each check module's claims form one run, in the module's own order, the modules in the
    # paper's order of validation.claims' imports: no second list of ids to keep in step.
    import inspect

    order = ["system_model", "gco", "hyperparameters", "monitoring", "gcn", "meta_learning", "comparisons",
             "optimality", "benchmark_n1000"]
    modules = [inspect.getmodule(claim.function).__name__.rsplit(".", 1)[1] for claim in CLAIMS.values()]
    runs = [module for index, module in enumerate(modules) if index == 0 or modules[index - 1] != module]
    assert runs == order
    for name in order:
        module = getattr(claims, name)
        declared = [claim_id for claim_id, claim in CLAIMS.items() if claim.function.__module__ == module.__name__]
        lines = [inspect.getsourcelines(CLAIMS[claim_id].function)[1] for claim_id in declared]
        assert lines == sorted(lines), name


def test_claims_cite_equations_by_number_not_by_latex_label():
    """The report prints each claim's source, statement and check: "eq. (equ:center)" or "eq. CL"
    (the paper source's labels) mean nothing to a reader; the paper numbers its equations."""
    import re

    label = re.compile(r"\(equ:|\beqs?\.\s*\(?[A-Za-z_*]")
    for claim in CLAIMS.values():
        for text in (claim.source, claim.statement, claim.check):
            assert not label.search(text), (claim.id, text)
    assert CLAIMS["centre-bound"].source == "Sec. IV-C, eq. (34)"


def test_link_range_evidence_matches_the_channel_maths():
    record = run_claim("link-range-120m")
    assert record["status"] == "ok" and record["verdict"] == "holds with correction"
    evidence = record["evidence"]
    assert evidence["range_without_small_scale_m"] == pytest.approx(114.736, abs=1e-3)
    assert evidence["range_paper_approximation_m"] == pytest.approx(120.15, abs=0.01)
    assert evidence["range_as_printed_m"] < 1.0


def test_proposition_1_counterexample_is_the_two_node_swap():
    record = run_claim("proposition-1-contraction")
    assert record["verdict"] == "fails"
    assert record["evidence"]["delta_appendix_metric"]["two nodes"] == pytest.approx(1.0)
    evidence = record["evidence"]
    # Sparse VRGs (the settled reading at eta = 0.3) have rows with more than n/2 zeros: factor 1
    # in the appendix's row-sum metric; the nearly complete VRGs of the printed reading contract.
    assert all(delta == pytest.approx(1.0) for delta in evidence["delta_on_uav_vrgs_appendix_metric"])
    assert all(delta < 1 for delta in evidence["delta_on_uav_vrgs_appendix_metric_printed_eta_reading"])
    assert all(delta < 1 for delta in evidence["delta_on_uav_vrgs_spectral_metric"])


def test_fast_claims_run_with_known_verdicts():
    expected = {
        "small-scale-negligible": "holds with correction",
        "algorithm-1-minimal": "holds",
        "fig6-vrg-connects-at-c1": "holds",
        "eigen-count-equals-clusters": "holds with correction",
    }
    records = run_ledger(only=list(expected))
    assert [record["id"] for record in records] == list(expected)
    for record in records:
        assert record["status"] == "ok", record.get("traceback")
    assert {record["id"]: record["verdict"] for record in records} == expected


#: Runs in a fresh interpreter where importing hypothesis fails, as without the ``test`` extra.
_WITHOUT_HYPOTHESIS = r"""
import importlib.abc, sys

class _NoHypothesis(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "hypothesis" or name.startswith("hypothesis."):
            raise ModuleNotFoundError(f"No module named {name!r} (blocked by the test)")
        return None

sys.meta_path.insert(0, _NoHypothesis())
from validation import claims
records = claims.run_ledger(only=["proposition-1-contraction", "epsilon-range"])
assert [r["status"] for r in records] == ["ok", "ok"], [r.get("traceback") for r in records]
assert not [m for m in sys.modules if m.split(".")[0] == "hypothesis"]
print("ok")
"""


def test_claims_import_and_run_without_hypothesis():
    import subprocess
    import sys

    completed = subprocess.run(
        [sys.executable, "-c", _WITHOUT_HYPOTHESIS], capture_output=True, text=True, timeout=300
    )
    assert completed.returncode == 0, completed.stderr
    assert completed.stdout.strip() == "ok"


def test_unknown_claim_is_refused():
    with pytest.raises(InvalidParameterError, match="'only'"):
        run_ledger(only=["no-such-claim"])


def test_a_crashing_check_is_recorded_and_verify_exits_non_zero(monkeypatch, tmp_path, capsys):
    def broken(seed: int) -> ClaimOutcome:
        raise RuntimeError("boom")

    original = CLAIMS["link-range-120m"]
    monkeypatch.setitem(CLAIMS, "link-range-120m", claims.Claim(original.id, original.source, original.statement, original.check, broken))
    record = run_claim("link-range-120m")
    assert record["status"] == "crashed" and "boom" in record["error"]
    out = tmp_path / "ledger.json"
    status = main(["verify", "--only", "link-range-120m", "--json", "--out", str(out)])
    assert status == 1
    payload = json.loads(capsys.readouterr().out)
    assert payload["crashed"] == ["link-range-120m"]
    assert json.loads(out.read_text())["claims"][0]["status"] == "crashed"


def test_verify_prints_a_table_and_exits_zero(tmp_path, capsys):
    status = main(["verify", "--only", "fig6-vrg-connects-at-c1", "--no-progress", "--out", str(tmp_path / "c.json")])
    out = capsys.readouterr().out
    assert status == 0 and "fig6-vrg-connects-at-c1" in out and "holds" in out


# --------------------------------------------------------------------------- eq. (d_range)


#: The sweeps' repetitions per destroyed count: the claim's own (5), slow; one in the default run,
#: where the trends and the mirror image hold as well.
SWEEP_REPETITIONS = [pytest.param(5, marks=pytest.mark.slow, id="claim"), pytest.param(1, id="small")]


@pytest.mark.parametrize("repetitions", SWEEP_REPETITIONS)
def test_eta_reading_swapped_reproduces_the_text_and_printed_does_not(repetitions, monkeypatch):
    from validation.claims import hyperparameters

    monkeypatch.setattr(hyperparameters, "_SWEEP_REPETITIONS", repetitions)
    record = run_claim("eta-reading")
    assert f"x {repetitions} seeded one-off UEDs" in record["size_note"]
    assert record["status"] == "ok", record.get("traceback")
    assert record["verdict"] == "holds with correction"
    assert record["verdict_by_setting"] is None
    evidence = record["evidence"]
    swapped, printed = evidence["swapped"], evidence["printed"]
    k_swapped = swapped["mean_k_star"]
    # Sec. V-B: k* drops as eta grows -- only in the swapped reading.
    assert swapped["spearman_k_star_vs_eta"] <= -0.8 and k_swapped[0] > k_swapped[3] > k_swapped[-1]
    assert printed["spearman_k_star_vs_eta"] >= 0.8 and printed["mean_k_star"][0] < printed["mean_k_star"][-1]
    l_swapped = swapped["mean_L_max_m"]
    assert swapped["L_max_grows_beyond_0.3"] and l_swapped[-1] > l_swapped[3]
    assert not printed["L_max_grows_beyond_0.3"]
    assert evidence["reading_reproduces_the_text"] == {"printed": False, "swapped": True}
    # The two readings are mirror images: printed at eta is swapped at 1 - eta.
    assert evidence["largest_k_star_difference_printed_eta_vs_swapped_1_minus_eta"] == pytest.approx(0.0, abs=1e-9)
    assert printed["mean_L_max_m"] == pytest.approx(l_swapped[::-1])
    assert evidence["authors_code_eta"]["swapped"] == pytest.approx(0.25)
    assert evidence["authors_code_eta"]["printed"] == pytest.approx(0.75)
    assert "(1 - eta) d_min + eta d_max" in record["corrected_statement"]


@pytest.mark.parametrize("repetitions", SWEEP_REPETITIONS)
def test_eta_epsilon_choice_runs_under_the_settled_reading(repetitions, monkeypatch):
    from usnet_opt.params import DEFAULT_ETA_READING
    from validation.claims import hyperparameters

    monkeypatch.setattr(hyperparameters, "_SWEEP_REPETITIONS", repetitions)
    record = run_claim("eta-epsilon-choice")
    assert record["status"] == "ok", record.get("traceback")
    evidence = record["evidence"]
    assert evidence["eta_reading"] == DEFAULT_ETA_READING == "swapped"
    assert "swapped" in record["size_note"] and "settled reading" in CLAIMS["eta-epsilon-choice"].check
    # The same sweep as the swapped half of eta-reading.
    assert evidence["mean_k_star_vs_eta"] == pytest.approx(run_claim("eta-reading")["evidence"]["swapped"]["mean_k_star"])
    assert evidence["spearman_k_star_vs_eta"] <= -0.8
    assert evidence["trends"]["k_star_drops_with_epsilon"] and evidence["trends"]["L_max_grows_with_epsilon"]
    assert record["verdict"] in ("holds", "holds with correction")


# --------------------------------------------------------------------------- the loss's cluster term


def _small_case():
    from usnet_opt.gcn.model import build_model
    from usnet_opt.gcn.presets import gcn_settings

    # The fair network itself (a narrow 2-layer one saturates its tanh on raw metre inputs and has
    # no gradient at all, which would prove nothing).
    settings = gcn_settings("fair")
    _, trial_seed, remaining = destroyed_instances([190], 1, 0)[0]
    return settings, build_model(settings, seed=trial_seed), remaining, trial_seed


def test_cluster_term_facts_are_exactly_zero_gradient_next_to_a_nonzero_displacement_gradient():
    settings, model, remaining, trial_seed = _small_case()
    facts = claims_gcn._cluster_term_facts(model, remaining, settings, trial_seed, trials=5, scale=1e-3)
    assert facts["largest_abs_cluster_term_gradient"] == 0.0
    assert facts["tensors_with_nonzero_cluster_term_gradient"] == 0
    assert facts["parameter_tensors"] == 16
    assert facts["displacement_term_gradient_norm"] > 0
    assert facts["mean_abs_change_of_max_displacement_m"] > 0  # the perturbations do move the output


def test_cluster_term_check_detects_a_differentiable_cluster_term(monkeypatch):
    """A loss whose tau-term had a gradient would be caught (the check is not a tautology)."""
    from usnet_opt.gcn import loss

    original = loss.restoration_loss

    def differentiable(targets, positions, *, tau=1000.0, **kwargs):
        terms = original(targets, positions, tau=tau, **kwargs)
        terms.total = terms.total + tau * 1e-6 * (targets**2).mean()
        return terms

    monkeypatch.setattr(loss, "restoration_loss", differentiable)
    settings, model, remaining, trial_seed = _small_case()
    facts = claims_gcn._cluster_term_facts(model, remaining, settings, trial_seed, trials=2, scale=1e-3)
    assert facts["largest_abs_cluster_term_gradient"] > 0
    assert facts["tensors_with_nonzero_cluster_term_gradient"] == facts["parameter_tensors"]


@pytest.mark.parametrize("counts", [pytest.param([50, 100, 150], marks=pytest.mark.slow), [150]], ids=["claim", "small"])
def test_cluster_term_claim_holds_on_fresh_trained_and_split_networks(counts, monkeypatch):
    # The small size: one UED (n = 50 remaining), which has a split on-line iterate too.
    monkeypatch.setattr(claims_gcn, "CLUSTER_TERM_COUNTS", counts)
    record = run_claim("cluster-term-zero-gradient")
    assert record["status"] == "ok", record.get("traceback")
    assert [c["destroyed"] for c in record["evidence"]["cases"] if c["network"] == "fresh"] == counts
    assert record["verdict"] == "holds"
    evidence = record["evidence"]
    cases = evidence["cases"]
    assert {c["network"].split(" ")[0] for c in cases} >= {"fresh", "trained"}
    assert all(c["largest_abs_cluster_term_gradient"] == 0.0 for c in cases)
    assert all(c["displacement_term_gradient_norm"] > 0 for c in cases)
    # The interesting case: a split output whose cluster term is tau (C - 1) >= tau, still without gradient.
    split = [c for c in cases if c["clusters_C_Q"] > 1]
    assert split and all(c["cluster_term_value"] >= 1000.0 for c in split)
    unchanged = sum(c["trials_with_C_Q_unchanged"] for c in cases)
    assert unchanged >= 0.9 * sum(c["perturbation_trials"] for c in cases)


# --------------------------------------------------------------------------- one network for every n


def _parameters(width: int, layers: int = 8) -> int:
    # 3 -> width -> ... -> width -> 3, each layer a weight and a (1, out) bias.
    return (3 * width + width) + (layers - 2) * (width * width + width) + (width * 3 + 3)


def test_one_network_for_every_n_small(monkeypatch):
    monkeypatch.setattr(claims_gcn, "_SHARING_COUNTS", [150, 190])
    monkeypatch.setattr(claims_gcn, "_SHARING_REPS", 1)
    monkeypatch.setattr(claims_gcn, "_SHARING_META_EPISODES", 3)
    record = run_claim("one-network-for-every-n")
    assert record["status"] == "ok", record.get("traceback")
    evidence = record["evidence"]
    assert evidence["parameter_shapes_identical_for_every_n"]
    assert evidence["networks_with_these_shapes"] == ["n = 10", "n = 50", "shared"]
    assert evidence["networks_with_other_shapes"] == {}
    assert evidence["parameter_shapes"]["layers.0.weight"] == [3, 128]
    # One network, inputs of two sizes: an output row per UAV each time.
    assert [c["shared_output_shape"] for c in evidence["cases"]] == [[50, 3], [10, 3]]
    storage = evidence["storage"]
    assert storage["width 500"]["parameters_per_network"] == _parameters(500) == 1_506_503
    assert storage["width 500"]["per_n_megabytes_float32"] == pytest.approx(199 * 4 * 1_506_503 / 1e6)
    assert storage["width 128"]["parameters_per_network"] == _parameters(128)
    gap = evidence["shared_minus_per_n_over_per_n"]
    as_good = gap <= evidence["tolerance"] and evidence["connected_outputs"]["shared"] >= evidence["connected_outputs"]["per_n"]
    assert record["verdict"] == ("holds" if as_good else "holds with correction")


@pytest.mark.slow
def test_one_network_for_every_n_default_size():
    record = run_claim("one-network-for-every-n")
    assert record["status"] == "ok", record.get("traceback")
    evidence = record["evidence"]
    assert evidence["cases_compared"] == 10
    assert evidence["n_values_served_by_the_shared_network"] == [10, 50, 100, 150, 190]
    assert record["verdict"] in ("holds", "holds with correction")


# --------------------------------------------------------------------------- CR-MGC settings


def test_every_crmgc_claim_names_its_settings_in_the_check():
    for claim_id in SETTING_CLAIMS:
        check = CLAIMS[claim_id].check
        assert "authors' code" in check or "reference" in check, claim_id


def test_verdict_by_setting_is_recorded_and_validated(monkeypatch):
    original = CLAIMS["link-range-120m"]

    def by_setting(seed: int) -> ClaimOutcome:
        return ClaimOutcome("holds with correction", {"x": 1}, "c", verdict_by_setting={"paper": "fails", "reference-code": "holds"})

    def bad(seed: int) -> ClaimOutcome:
        return ClaimOutcome("fails", {}, verdict_by_setting={"paper": "kind of"})

    monkeypatch.setitem(CLAIMS, "link-range-120m", claims.Claim(original.id, original.source, original.statement, original.check, by_setting))
    record = run_claim("link-range-120m")
    assert record["verdict_by_setting"] == {"paper": "fails", "reference-code": "holds"}
    assert record["evidence"]["verdict_by_setting"] == record["verdict_by_setting"]
    json.dumps(record)
    monkeypatch.setitem(CLAIMS, "link-range-120m", claims.Claim(original.id, original.source, original.statement, original.check, bad))
    record = run_claim("link-range-120m")
    assert record["status"] == "crashed" and "kind of" in record["error"]


@pytest.mark.parametrize("size", [pytest.param((100, 40), marks=pytest.mark.slow), (20, 5)], ids=["claim", "small"])
def test_fig9_is_judged_under_the_paper_and_the_reference_code(size, monkeypatch):
    from validation.claims import meta_learning

    monkeypatch.setattr(meta_learning, "FIG9_SIZE", size)
    record = run_claim("fig9-meta-loss")
    assert record["evidence"]["n"] == size[0]
    assert record["status"] == "ok", record.get("traceback")
    by_setting = record["verdict_by_setting"]
    assert set(by_setting) == {"paper", "reference-code"}
    assert record["verdict"] == verdict_over_settings(by_setting)
    blocks = record["evidence"]["settings"]
    assert blocks["paper"]["setting"]["width"] == 128 and blocks["reference-code"]["setting"]["width"] == 500
    assert blocks["paper"]["setting"]["meta_update"] == "gradient"
    assert blocks["reference-code"]["setting"]["meta_update"] == "adam-delta"
    # Different meta updates give different curves: the blocks are not copies of one run.
    assert blocks["paper"]["first_tenth_mean"] != blocks["reference-code"]["first_tenth_mean"]
    for setting, block in blocks.items():
        reproduced = block["last_tenth_mean"] <= 0.6 * block["first_tenth_mean"]
        assert by_setting[setting] == ("holds" if reproduced else "not reproducible")


def test_paper_setting_uses_meta_parameters_and_says_which():
    options, facts = crmgc_options("paper")
    assert options["preset"] == "paper" and "meta_store" in options
    assert "shipped" in facts["meta_parameters"] or "trained inside the check" in facts["meta_parameters"]
    from usnet_opt.methods.crmgc import CRMGC

    state, how = CRMGC(**options).initial_state(57)
    assert how == "meta" and state is not None
    ref_options, ref_facts = crmgc_options("reference-code")
    assert ref_options == {"preset": "reference-code"} and ref_facts["width"] == 500


@pytest.mark.slow
def test_fig10_blocks_per_setting():
    record = run_claim("fig10-meta-initialisation")
    assert record["status"] == "ok", record.get("traceback")
    by_setting = record["verdict_by_setting"]
    assert set(by_setting) == {"paper", "reference-code"}
    assert record["verdict"] == verdict_over_settings(by_setting)
    for block in record["evidence"]["settings"].values():
        assert set(block["curves"]) == {"meta", "pretrained", "random"}


@pytest.mark.slow
def test_one_off_claims_are_judged_under_three_settings():
    for claim_id in ("fig11-crmgc-fastest", "fig17-online-time"):
        record = run_claim(claim_id)
        assert record["status"] == "ok", record.get("traceback")
        by_setting = record["verdict_by_setting"]
        assert set(by_setting) == {"paper", "reference-code", "fair"}
        assert record["verdict"] == verdict_over_settings(by_setting)
        blocks = record["evidence"]["settings"]
        assert blocks["paper"]["setting"]["meta_parameters"] and blocks["fair"]["setting"]["meta_parameters"] is None
    fig11 = run_claim("fig11-crmgc-fastest")["evidence"]
    for setting, block in fig11["settings"].items():
        fastest = all(block["crmgc_fastest_per_count"].values())
        assert fig11["verdict_by_setting"][setting] == ("holds" if fastest else "fails")


@pytest.mark.slow
@pytest.mark.solver
def test_crmgc_minimises_js_per_setting():
    record = run_claim("crmgc-minimises-js")
    assert record["status"] == "ok", record.get("traceback")
    by_setting = record["verdict_by_setting"]
    assert set(by_setting) == {"paper", "reference-code", "fair"}
    assert record["verdict"] == verdict_over_settings(by_setting)
    instances = record["evidence"]["instances"]
    assert all(i["paper"]["initialisation"] == "meta" and i["reference-code"]["initialisation"] == "random" for i in instances)
    for setting in by_setting:
        worse = any(i[setting]["J_s_m"] > i["misocp_J_s_m"] * (1 + 1e-3) + 1e-6 for i in instances if i["misocp_status"] == "optimal")
        assert by_setting[setting] == ("fails" if worse else "holds")


@pytest.mark.slow
def test_jc_ratio_per_setting():
    record = run_claim("jc-ratio-98")
    assert record["status"] == "ok", record.get("traceback")
    by_setting = record["verdict_by_setting"]
    assert set(by_setting) == {"paper", "reference-code"}
    assert record["verdict"] == verdict_over_settings(by_setting)
    blocks = record["evidence"]["settings"]
    assert blocks["reference-code"]["mechanisms_not_run"] == ["Algorithm 3 as printed"]
    assert blocks["paper"]["mechanisms_not_run"] == []
    for setting, block in blocks.items():
        close = block["ratio_within_0.05"]
        expected = "holds" if close.get("paper") else ("holds with correction" if close.get("published") else "not reproducible")
        assert by_setting[setting] == expected
