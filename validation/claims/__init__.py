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

# Importing a check module registers its claims, in the order it declares them; the ledger
# (``usnet-opt verify`` and the reports) lists them in that order, the modules in the paper's.
# isort: off
from validation.claims import system_model  # noqa: F401  (Sec. II, Algorithm 1, Fig. 6)
from validation.claims import gco  # noqa: F401  (Sec. III-A, Propositions 1-2)
from validation.claims import hyperparameters  # noqa: F401  (Sec. V-B, Figs. 7-8)
from validation.claims import monitoring  # noqa: F401  (Sec. IV-C, V-E)
from validation.claims import gcn  # noqa: F401  (Sec. III-B, Algorithm 2)
from validation.claims import meta_learning  # noqa: F401  (Sec. V-C, Figs. 9-10)
from validation.claims import comparisons  # noqa: F401  (Sec. V-D, V-F)
from validation.claims import optimality  # noqa: F401  (P1 against the exact MISOCP)
from validation.claims import benchmark_n1000  # noqa: F401  (the field's N = 1,000 benchmark)
# isort: on
from validation.claims.ledger import CLAIMS, VERDICTS, Claim, ClaimOutcome, claim_ids, run_claim, run_ledger

__all__ = ["VERDICTS", "Claim", "ClaimOutcome", "CLAIMS", "claim_ids", "run_claim", "run_ledger"]
