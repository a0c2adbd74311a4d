"""Tests of the claims ledger (validation.claims) and ``usnet-opt verify``."""

from __future__ import annotations

import json

import pytest

from usnet_opt.cli import main
from usnet_opt.errors import InvalidParameterError
from validation import claims
from validation.claims import CLAIMS, VERDICTS, ClaimOutcome, run_claim, run_ledger

REQUIRED = {
    "link-range-120m", "small-scale-negligible", "algorithm-1-minimal", "proposition-1-contraction",
    "proposition-1-fixed-point", "epsilon-range", "eta-epsilon-choice", "proposition-2", "k-star-exists",
    "centre-bound", "fig11-crmgc-fastest", "fig10-meta-initialisation", "jc-ratio-98", "fig17-online-time",
    "crmgc-minimises-js", "eigen-count-equals-clusters", "fig6-vrg-connects-at-c1", "fig9-meta-loss",
}


def test_every_required_claim_is_in_the_ledger():
    assert REQUIRED <= set(CLAIMS)
    for claim in CLAIMS.values():
        assert claim.source and claim.statement and claim.check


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
    for record in run_ledger(only=["small-scale-negligible", "algorithm-1-minimal", "fig6-vrg-connects-at-c1", "eigen-count-equals-clusters"]):
        assert record["status"] == "ok", record.get("traceback")
        assert record["verdict"] in VERDICTS
    assert run_claim("algorithm-1-minimal")["verdict"] == "holds"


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
