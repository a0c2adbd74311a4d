"""The ledger of the paper's checkable claims, each with a verdict and its evidence.

The machinery is in :mod:`~validation.claims.ledger`; the checks, one module per part of the
paper, register themselves when this package is imported:

==============================================  ====================================================
module                                          the paper
==============================================  ====================================================
:mod:`~validation.claims.ledger`                claim types, registry, verdicts, :func:`run_ledger`
:mod:`~validation.claims.system_model`          Sec. II-A and V (link range, channel), Sec. II-B
                                                (clusters), Algorithm 1 and Fig. 6 (Sec. V-A)
:mod:`~validation.claims.gco`                   Sec. III-A, Propositions 1-2, Appendices B-C
:mod:`~validation.claims.hyperparameters`       Sec. V-B, Figs. 7-8, the reading of eq. (15)
:mod:`~validation.claims.monitoring`            Sec. IV-C (eq. (34)), Sec. V-E (Figs. 15-16)
:mod:`~validation.claims.gcn`                   Sec. III-B and Algorithm 2: the loss, one network
:mod:`~validation.claims.meta_learning`         Sec. V-C, Figs. 9-10
:mod:`~validation.claims.comparisons`           Sec. V-D (Fig. 11) and V-F (Fig. 17), the baselines
:mod:`~validation.claims.optimality`            P1 (Sec. III-B) against the exact MISOCP
:mod:`~validation.claims.benchmark_n1000`       the field's N = 1,000 benchmark (MORPHICA's table)
                                                and its physical limit
==============================================  ====================================================

Two helper modules serve the checks: :mod:`~validation.claims.shared` (the seeded one-off UEDs of
the paper's swarm and the per-run cache) and :mod:`~validation.claims.settings` (the CR-MGC
settings every claim about CR-MGC or CR-MGCM is judged under, with
:mod:`validation.claim_helpers` for the fairness rule).

Use :func:`run_ledger` (or ``usnet-opt verify``); a check that raises is recorded as
``crashed`` with its traceback, which makes ``usnet-opt verify`` exit non-zero.
"""

from __future__ import annotations

# Importing a check module registers its claims.
from validation.claims import (  # noqa: F401
    benchmark_n1000,
    comparisons,
    gcn,
    gco,
    hyperparameters,
    meta_learning,
    monitoring,
    optimality,
    system_model,
)
from validation.claims.ledger import CLAIMS, VERDICTS, Claim, ClaimOutcome, claim_ids, order_claims, run_claim, run_ledger

__all__ = ["VERDICTS", "Claim", "ClaimOutcome", "CLAIMS", "claim_ids", "run_claim", "run_ledger"]

#: The ledger's order (``usnet-opt verify`` and the reports list claims in it); it interleaves
#: the modules above. Every registered claim must be named once.
_LEDGER_ORDER = (
    "link-range-120m",  # system_model
    "small-scale-negligible",  # system_model
    "algorithm-1-minimal",  # system_model
    "eigen-count-equals-clusters",  # system_model
    "proposition-1-contraction",  # gco
    "proposition-1-fixed-point",  # gco
    "epsilon-range",  # gco
    "eta-reading",  # hyperparameters
    "eta-epsilon-choice",  # hyperparameters
    "proposition-2",  # gco
    "k-star-exists",  # gco
    "centre-bound",  # monitoring
    "cluster-term-zero-gradient",  # gcn
    "one-network-for-every-n",  # gcn
    "fig11-crmgc-fastest",  # comparisons
    "fig17-online-time",  # comparisons
    "fig10-meta-initialisation",  # meta_learning
    "fig9-meta-loss",  # meta_learning
    "jc-ratio-98",  # monitoring
    "crmgc-minimises-js",  # optimality
    "fig6-vrg-connects-at-c1",  # system_model
    "n1000-morphica-never-fails",  # benchmark_n1000
    "n1000-crmgc-fails-a-third",  # benchmark_n1000
    "n1000-best-method-near-the-limit",  # benchmark_n1000
)
order_claims(_LEDGER_ORDER)
