"""The ledger's machinery: the claim types, the registry, the verdicts, running the checks.

Every entry has an identifier, where it comes from (section, equation, figure), the statement,
how it is checked, and a check function returning a verdict in :data:`VERDICTS` with the numbers
it rests on (a minimal counterexample and the corrected statement where the paper is wrong).
Checks that need a campaign run it in-process at a small, seeded size and say so in
``size_note``. The checks live in the other modules of :mod:`validation.claims` and register
themselves with :func:`register_claim` when the package is imported.

Use :func:`run_ledger` (or ``usnet-opt verify``); a check that raises is recorded as
``crashed`` with its traceback, which makes ``usnet-opt verify`` exit non-zero.
"""

from __future__ import annotations

import time
import traceback
from dataclasses import dataclass, field
from typing import Any, Callable

from usnet_opt.json_ready import to_json_ready

__all__ = [
    "VERDICTS",
    "Claim",
    "ClaimOutcome",
    "CLAIMS",
    "register_claim",
    "claim_ids",
    "run_claim",
    "run_ledger",
]

VERDICTS = ("holds", "holds with correction", "fails", "not reproducible", "not checkable")


@dataclass
class ClaimOutcome:
    """What a check found.

    Attributes
    ----------
    verdict : str
        One of :data:`VERDICTS`; for a claim checked under several CR-MGC settings, the
        combination of ``verdict_by_setting`` by the fairness rule
        (:func:`validation.claim_helpers.verdict_over_settings`).
    evidence : dict
        The numbers the verdict rests on (JSON-ready after :func:`run_claim`).
    corrected_statement : str, optional
    size_note : str, optional
        Size of the in-process check (instances, episodes, seeds).
    verdict_by_setting : dict, optional
        Setting name ("paper", "reference-code", "fair") -> the verdict under that setting alone;
        None for claims that do not depend on the CR-MGC settings.
    """

    verdict: str
    evidence: dict[str, Any]
    corrected_statement: str | None = None
    size_note: str | None = None
    verdict_by_setting: dict[str, str] | None = None


@dataclass(frozen=True)
class Claim:
    """One checkable statement of the paper.

    ``quick`` is False for a check that takes more than a few CPU seconds (flights of the
    1,000-UAV benchmark, a small campaign or meta-training of its own: 10 s to minutes): the quick
    profile's campaign leaves it out, the paper profile and ``usnet-opt verify`` run it.
    """

    id: str
    source: str
    statement: str
    check: str
    function: Callable[[int], ClaimOutcome] = field(repr=False, compare=False)
    quick: bool = True


#: Every claim, by id, in the order the check modules declare them (:mod:`validation.claims`).
CLAIMS: dict[str, Claim] = {}


def register_claim(id: str, source: str, statement: str, check: str, *, quick: bool = True):
    """Decorator: register the check function it wraps in :data:`CLAIMS` under ``id`` (``quick``:
    whether the quick profile's campaign runs it, :class:`Claim`)."""

    def register(function: Callable[[int], ClaimOutcome]) -> Callable[[int], ClaimOutcome]:
        CLAIMS[id] = Claim(id, source, statement, check, function, quick)
        return function

    return register


def claim_ids(*, quick_only: bool = False) -> list[str]:
    """The claim ids in the ledger's order (``quick_only``: those the quick profile runs)."""
    return [claim_id for claim_id, claim in CLAIMS.items() if claim.quick or not quick_only]


def run_claim(claim_id: str, *, seed: int = 0) -> dict[str, Any]:
    """Run one check; the record says ``status`` ok or crashed (with the traceback).

    The record (JSON-ready) holds ``id, source, statement, check, status, verdict, evidence,
    corrected_statement, size_note, verdict_by_setting, time_s``; ``verdict_by_setting`` is None
    for claims that do not depend on the CR-MGC settings.
    """
    claim = CLAIMS[claim_id]
    start = time.perf_counter()
    record: dict[str, Any] = {"id": claim.id, "source": claim.source, "statement": claim.statement, "check": claim.check}
    try:
        outcome = claim.function(seed)
        by_setting = outcome.verdict_by_setting
        for verdict in [outcome.verdict, *(by_setting or {}).values()]:
            if verdict not in VERDICTS:
                raise ValueError(f"check {claim.id} returned the unknown verdict {verdict!r}")
        evidence = to_json_ready(outcome.evidence)
        if by_setting is not None:
            # Also inside the evidence, so that reports showing only the evidence show it too.
            evidence["verdict_by_setting"] = dict(by_setting)
        record.update(
            status="ok",
            verdict=outcome.verdict,
            evidence=evidence,
            corrected_statement=outcome.corrected_statement,
            size_note=outcome.size_note,
            verdict_by_setting=dict(by_setting) if by_setting is not None else None,
        )
    except Exception as exc:  # recorded, and makes `usnet-opt verify` exit non-zero
        record.update(status="crashed", verdict=None, evidence={}, verdict_by_setting=None, error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc())
    record["time_s"] = time.perf_counter() - start
    return record


def run_ledger(*, only: list[str] | None = None, seed: int = 0, progress: bool = False) -> list[dict[str, Any]]:
    """Run the ledger (all claims, or those in ``only``)."""
    from usnet_opt.errors import InvalidParameterError, parameter_message

    ids = claim_ids() if not only else list(only)
    unknown = [i for i in ids if i not in CLAIMS]
    if unknown:
        raise InvalidParameterError(parameter_message("only", "run_ledger", f"claim ids from {claim_ids()}", unknown))
    iterator = ids
    if progress:
        from tqdm import tqdm

        iterator = tqdm(ids, desc="claims", unit="claim")
    return [run_claim(claim_id, seed=seed) for claim_id in iterator]
