"""Checks of the monitoring mechanism: the bound on the incomplete centre (Sec. IV-C, eq. (34))
and what monitoring costs CR-MGCM against global information (Sec. V-E, Figs. 15-16)."""

from __future__ import annotations

import numpy as np

from validation.claims.ledger import ClaimOutcome, register_claim
from validation.claims.settings import SETTING_LABELS, crmgc_options, settings_outcome
# The ratio is the fig15_16 experiment's reading of its records, shared with the report's Figs. 15-16.
from validation.experiments.general_ued import JC_RATIO_TOLERANCE, PAPER_JC_RATIO, close_to_paper_ratio, jc_ratio

__all__ = ["PAPER_JC_RATIO", "JC_RATIO_TOLERANCE", "jc_ratio", "close_to_paper_ratio"]

def _monitoring_run(seed: int):
    from usnet_opt.sim.ued import DestructionEvent, Scenario
    from usnet_opt.swarm import generate_connected_swarm

    swarm = generate_connected_swarm(60, box=(500.0, 500.0, 100.0), seed=seed)
    scenario = Scenario("ledger", (DestructionEvent(step=2, count=15), DestructionEvent(step=40, count=8)), horizon=120)
    return swarm, scenario


@register_claim(
    "centre-bound",
    "Sec. IV-C, eq. (34)",
    "The distance between the incomplete centre (from a UAV's database) and the complete centre is at most b1 + b2, "
    "and I_t is a subset of every IISR.",
    "Run CEN with the monitoring mechanism under a small general UED and evaluate varpi, b1, b2 and the subset "
    "relation for every UAV at every step.",
)
def _centre_bound(seed: int) -> ClaimOutcome:
    from usnet_opt.graph import cluster_labels
    from usnet_opt.methods.cen import CEN
    from usnet_opt.methods.base import Controller
    from validation.properties import check_centre_bound

    swarm, scenario = _monitoring_run(seed)
    checks = {"steps": 0, "paper_bound_violations": 0, "corrected_bound_violations": 0, "subset_violations": 0}
    worst = {"ratio": 0.0}

    class Probe(Controller):
        name = "cen-probe"

        def __init__(self) -> None:
            self.inner = CEN()

        def velocities(self, observation):
            databases = observation.databases
            alive = observation.alive
            _, labels = cluster_labels(observation.positions[alive])
            full_labels = np.full(alive.size, -1)
            full_labels[alive] = labels
            checks["steps"] += 1
            for i in np.flatnonzero(alive):
                believed = databases.iisr[i]
                if np.any(alive & ~believed):
                    checks["subset_violations"] += 1
                verdict = check_centre_bound(observation.positions, databases.known_positions[i], alive, believed, full_labels == full_labels[i])
                checks["paper_bound_violations"] += int(not verdict.holds)
                checks["corrected_bound_violations"] += int(not verdict.details["corrected_holds"])
                bound = verdict.details["paper_bound"]
                if bound > 0 and verdict.details["varpi"] / bound > worst["ratio"]:
                    worst.update(ratio=verdict.details["varpi"] / bound, step=observation.step, uav=int(i), **dict(verdict.details))
            return self.inner.velocities(observation)

    from usnet_opt.sim.simulator import simulate

    simulate(swarm, Probe(), scenario=scenario, seed=seed, information="monitoring")
    # A hand-made counterexample: three RUAVs known exactly, one destroyed UAV at the origin still
    # in the IISR. b1 = 0 (no stale positions) and b2 = ||p_hat_ghost|| / 4 = 0, yet the centres
    # differ by 50 m: the bound depends on where the origin is.
    true_positions = np.array([[100.0, 0, 0], [200.0, 0, 0], [300.0, 0, 0], [0.0, 0, 0]])
    alive = np.array([True, True, True, False])
    believed = np.ones(4, dtype=bool)
    cluster = alive.copy()
    counter = check_centre_bound(true_positions, true_positions, alive, believed, cluster)
    simulated_ok = checks["paper_bound_violations"] == 0 and checks["subset_violations"] == 0
    verdict = "fails" if not counter.holds or not simulated_ok else "holds"
    return ClaimOutcome(
        verdict,
        {**checks, "worst_varpi_over_bound": worst, "counterexample": counter.to_dict()},
        None if verdict == "holds" else "The bound b1 + b2 is not translation invariant (b2 is the norm of a sum of "
        "positions) and fails when a destroyed UAV believed alive sits near the origin. The exact identity "
        "c_hat - c = (1/|I_hat|)[sum_I (p_hat - p) + sum_{I_hat \\ I} (p_hat - c)] gives the bound "
        "(|I \\ C| b1 + sum_{I_hat \\ I} ||p_hat - c||) / |I_hat|, which always holds. I_t is a subset of "
        "every IISR at every simulated step.",
        size_note="60 UAVs in 500 x 500 x 100 m, two destructions (15 at step 2, 8 at step 40), 120 steps, CEN with "
        "monitoring; plus the 4-UAV counterexample.",
    )


@register_claim(
    "jc-ratio-98",
    "Sec. V-E, Figs. 15-16",
    "J_c with CR-MGCM (monitoring) over J_c^G with CR-MGCM_glob (global information) is 0.311 / 0.317 = 98.11%.",
    "Run CR-MGCM and CR-MGCM_glob on general UED 1 (seed 0) and compare J_c, with CR-MGC under the paper's settings "
    "(Algorithm 3 as printed and the published comparison's mechanism) and the authors' code's (the published "
    "mechanism).",
    quick=False,
)
def _jc_ratio(seed: int) -> ClaimOutcome:
    from validation.experiments.general_ued import general_ued_trial

    base = {"n_uavs": 200, "swarm_seed": 0, "scenario": "general-01"}
    paper_ratio = PAPER_JC_RATIO
    # The authors' code is the published comparison; Algorithm 3 as printed with its width-500
    # network would add about 35 s here, so it runs under the paper's settings only.
    runs = {"paper": ("paper", "published"), "reference-code": ("published",)}
    names = {"paper": "Algorithm 3 as printed", "published": "the published comparison's mechanism"}
    monitoring_options = {"paper": None, "published": {"ghost_relays": True}}
    blocks, by_setting = {}, {}
    for setting, variants in runs.items():
        options, facts = crmgc_options(setting)
        values, ratios = {}, {}
        for variant in variants:
            method_options = {"variant": variant, **options}
            monitored = general_ued_trial({**base, "method": "crmgcm", "options": method_options, "information": "monitoring",
                                           "monitoring_options": monitoring_options[variant]}, seed)
            global_ = general_ued_trial({**base, "method": "crmgcm-glob", "options": method_options, "information": "global"}, seed)
            values[variant] = {"J_c_crmgcm": monitored["J_c"], "J_c_G_crmgcm_glob": global_["J_c"],
                               "planner_runs_crmgcm": monitored["method_info"].get("planner_runs")}
            ratios[variant] = jc_ratio([monitored["J_c"]], [global_["J_c"]])
        close = {variant: close_to_paper_ratio(ratio) for variant, ratio in ratios.items()}
        by_setting[setting] = "holds" if close.get("paper") else ("holds with correction" if close.get("published") else "not reproducible")
        blocks[setting] = {"setting": facts, "values": values, "ratio": ratios, "ratio_within_0.05": close,
                           "mechanisms_not_run": [names[v] for v in ("paper", "published") if v not in variants]}
    detail = "Ratios J_c / J_c^G: " + "; ".join(
        f"{SETTING_LABELS[setting]}: " + ", ".join(
            f"{names[variant]} {ratio:.3f}" if ratio is not None else f"{names[variant]} undefined (J_c^G = 0)"
            for variant, ratio in block["ratio"].items())
        for setting, block in blocks.items()
    ) + f" (the paper: {paper_ratio:.4f})."
    if not all(block["ratio_within_0.05"].get("paper", True) for block in blocks.values()):
        detail += (
            " Where Algorithm 3 as printed falls short (each UAV stops when its own, possibly stale, view is connected; "
            "no ghost relays), stale positions of other clusters make views look connected while the swarm is split; "
            "the published mechanism (destroyed UAVs still relay broadcasts, an oracle stop on true positions) makes "
            "information nearly global, which brings the ratio to 1."
        )
    verdict, corrected = settings_outcome(by_setting, detail)
    return ClaimOutcome(
        verdict,
        {"paper_ratio": paper_ratio, "settings": blocks},
        corrected,
        size_note="One scenario (general-01), seed 0 (the paper: ten scenarios); CR-MGC with its setting's M (paper: "
        "50 with meta parameters; reference-code: up to 1000 with early stop, width 500, published mechanism only). "
        "The fair default is not run here (about 25 s more).",
        verdict_by_setting=by_setting,
    )
