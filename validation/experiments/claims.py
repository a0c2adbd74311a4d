"""The claims ledger as campaign trials: one trial per claim of :mod:`validation.claims`.

A claim's check is the same in every profile (its size is the check's own, stated in its
``size_note``), so both profiles plan the same trials and the store runs each once; the quick
profile leaves out the checks that take more than a few CPU seconds (``Claim.quick``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from usnet_opt.campaign import Trial
from validation.experiments.base import Experiment, ExperimentRecord, ExperimentSpec
from validation.experiments.profiles import check_profile

__all__ = ["EXPERIMENT", "Record", "SPECS", "build_trials", "claim_trial", "claims_left_out"]


@dataclass(frozen=True)
class Record(ExperimentRecord):
    """One ledger entry (what :func:`validation.claims.run_claim` returns for a check that ran).

    Attributes
    ----------
    id, source, statement, check : str
        The claim, where the paper makes it, and how it is checked.
    status : str
        "ok" (a crashed check fails its trial instead).
    verdict : str
        One of :data:`validation.claims.VERDICTS`.
    evidence : dict
        The numbers the verdict rests on.
    corrected_statement, size_note : str or None
    verdict_by_setting : dict or None
        The verdict under each CR-MGC setting, for claims that depend on them.
    time_s : float
    """

    schema_name = "claims.Record"

    id: str
    source: str
    statement: str
    check: str
    status: str
    verdict: str
    evidence: dict[str, Any]
    corrected_statement: str | None
    size_note: str | None
    verdict_by_setting: dict[str, str] | None
    time_s: float


SPECS = (
    ExperimentSpec("claims", "ledger", "The claims ledger",
                   "Each checkable statement of the paper, with the section, equation or figure it comes from.",
                   # Version 3: the optimality claims' MISOCP runs randomized merges and a proof
                   # round when its tree search stalls (issue 12). Version 4: SCIP's MPEC
                   # heuristic is off and SCIP's process reports its bounds to the search.
                   # Version 5: CR-MGC's on-line training of issue 30 changes the claims that run it.
                   # Version 6: evidence keys under the one-name table (J_s_m, plan_J_s_m) and the
                   # relay bound among the optimality claims' bounds (issues 29 and 31).
                   "validation.experiments.claims:claim_trial", Record, version="6"),
)


def build_trials(profile: str) -> list[Trial]:
    """One trial per claim of the ledger (the quick profile: the claims whose checks take seconds)."""
    from validation.claims import claim_ids

    check_profile(profile)
    return [SPECS[0].trial({"id": claim_id}, 0) for claim_id in claim_ids(quick_only=profile == "quick")]


def claims_left_out(profile: str) -> list[str]:
    """The ids of the ledger's claims that ``profile`` does not run (the quick profile leaves out the
    checks that take more than a few CPU seconds; the paper profile runs every claim).

    Parameters
    ----------
    profile : str
        One of :data:`~validation.experiments.profiles.PROFILES`.

    Returns
    -------
    list of str
        Claim ids, in the ledger's order.

    Raises
    ------
    InvalidParameterError
        For an unknown profile.

    Examples
    --------
    >>> claims_left_out("paper")
    []
    >>> "fig11-crmgc-fastest" in claims_left_out("quick")
    True
    """
    from validation.claims import claim_ids

    planned = {trial.parameters["id"] for trial in build_trials(check_profile(profile, "claims_left_out"))}
    return [claim_id for claim_id in claim_ids() if claim_id not in planned]


def claim_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """One ledger entry (experiment ``"claims"``).

    Parameters
    ----------
    parameters : dict
        ``id``: the claim's identifier.
    seed : int
        Seeds the check.

    Returns
    -------
    dict
        A :class:`Record` as a dict.

    Raises
    ------
    RuntimeError
        If the check crashed (the campaign stores the trial as failed, with the traceback).
    """
    from validation.claims import run_claim

    record = run_claim(parameters["id"], seed=seed)
    if record["status"] != "ok":
        raise RuntimeError(f"claim check {parameters['id']} crashed: {record.get('error')}\n{record.get('traceback', '')}")
    return Record.from_dict(record).to_dict()


#: The experiment's declaration: what the catalogue, the report and the manifest read of it.
EXPERIMENT = Experiment(
    SPECS,
    build_trials,
    order=120,
    instance_kind="none",
)
