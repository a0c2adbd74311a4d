"""Checks of the GCO's hyperparameters (Sec. V-B, Figs. 7-8): the reading of eq. (15) and
the choice eta* = 0.3, epsilon* = 1, from the sweeps of :mod:`usnet_opt.hyperparameters`."""

from __future__ import annotations

from typing import Any

import numpy as np

from validation.claims.ledger import ClaimOutcome, register_claim
from validation.claims.shared import CACHE, destroyed_instances

__all__: list[str] = []

#: Fig. 7 / Fig. 8 grids and the small seeded size of the in-process sweeps (the paper: 100 runs
#: per destroyed count; the tests also run the checks at one repetition).
_ETA_VALUES = [round(0.1 * i, 1) for i in range(11)]
_EPSILON_VALUES = [0.25, 0.5, 0.75, 1.0, 1.25, 1.5]
_SWEEP_COUNTS = (10, 50, 100, 150)
_SWEEP_REPETITIONS = 5
#: A curve "drops" / "grows" when its Spearman rank correlation with the swept value is at most
#: -0.8 / at least 0.8: without a trend, |rho| >= 0.8 has probability about 2% for the 8 points
#: beyond eta = 0.3 and 0.5% for 11 points (permutation estimate).
_TREND_RHO = 0.8
#: The authors' code's virtual distance: d_v = d_min + 0.25 (d_max - d_min).
_CODE_D_MIN_SHARE = 0.25


def _sweep(parameter: str, seed: int, eta_reading: str):
    """Fig. 7 (``parameter="eta"``, epsilon = 1) or Fig. 8 (``"epsilon"``, eta = 0.3) under
    ``eta_reading`` of eq. (15), from :mod:`usnet_opt.hyperparameters`, cached per seed."""
    from usnet_opt.hyperparameters import epsilon_study, eta_study

    # The size is part of the key: a check run at another size must not reuse these sweeps.
    key = f"{parameter}-sweep-{seed}-{eta_reading}-{_SWEEP_COUNTS}x{_SWEEP_REPETITIONS}"
    if key not in CACHE:
        study, values, fixed = (eta_study, _ETA_VALUES, {"epsilon": 1.0}) if parameter == "eta" else (
            epsilon_study, _EPSILON_VALUES, {"eta": 0.3})
        CACHE[key] = study(
            values, destroyed=_SWEEP_COUNTS, repetitions=_SWEEP_REPETITIONS, seed=seed, eta_reading=eta_reading, **fixed
        )
    return CACHE[key]


def _eta_curve_facts(study) -> dict[str, Any]:
    """The shape of one Fig. 7 sweep, in the terms of Sec. V-B's text."""
    from validation.claim_helpers import column_means, is_non_decreasing, spearman

    etas = study.values
    k_star = column_means(study.k_star_mean)
    l_max = column_means(study.L_max_mean)
    beyond = [i for i, eta in enumerate(etas) if eta >= 0.3]
    up_to = [i for i, eta in enumerate(etas) if eta <= 0.3]
    known = [(v, eta) for v, eta in zip(l_max, etas) if v is not None]
    best_value, best_eta = min(known) if known else (None, None)
    rho_k = spearman(etas, k_star)
    rho_beyond = spearman([etas[i] for i in beyond], [l_max[i] for i in beyond])
    at = {eta: i for i, eta in enumerate(etas)}
    return {
        "mean_k_star": k_star,
        "mean_L_max_m": l_max,
        "spearman_k_star_vs_eta": rho_k,
        "k_star_drops_with_eta": rho_k is not None and rho_k <= -_TREND_RHO,
        "spearman_L_max_vs_eta_beyond_0.3": rho_beyond,
        "L_max_grows_beyond_0.3": rho_beyond is not None and rho_beyond >= _TREND_RHO,
        "L_max_non_decreasing_beyond_0.3": is_non_decreasing([l_max[i] for i in beyond]),
        "L_max_non_increasing_up_to_0.3": is_non_decreasing([-l_max[i] if l_max[i] is not None else None for i in up_to]),
        "eta_minimising_mean_L_max": best_eta,
        "L_max_at_0.3_over_minimum": (l_max[at[0.3]] / best_value) if best_value and l_max[at[0.3]] is not None else None,
        "etas_within_10_percent_of_minimum_L_max": [
            eta for v, eta in zip(l_max, etas) if v is not None and best_value and v <= 1.1 * best_value
        ],
        "smallest_converged_share": float(np.min(study.converged_share)),
    }


def _code_eta(seed: int) -> dict[str, float]:
    """The eta of each reading of eq. (15) that gives the authors' code's d_v on a seeded UED."""
    from usnet_opt.graph import max_virtual_distance, min_virtual_distance, virtual_distance
    from validation.claim_helpers import linear_coefficient

    _, _, remaining = destroyed_instances([100], 1, seed)[0]
    d_min, d_max = min_virtual_distance(remaining), max_virtual_distance(remaining)
    code_d_v = d_min + _CODE_D_MIN_SHARE * (d_max - d_min)
    # Both readings are linear in eta, so two evaluations of the toolkit's own formula fix it.
    return {
        reading: linear_coefficient(
            virtual_distance(d_min, d_max, 0.0, eta_reading=reading),  # type: ignore[arg-type]
            virtual_distance(d_min, d_max, 1.0, eta_reading=reading),  # type: ignore[arg-type]
            code_d_v,
        )
        for reading in ("printed", "swapped")
    }


def _sweep_size() -> str:
    """The size note of the sweeps at the current size."""
    return (
        f"Fig. 7 / Fig. 8 sweeps by usnet_opt.hyperparameters.eta_study / epsilon_study: destroyed "
        f"{', '.join(map(str, _SWEEP_COUNTS))} x {_SWEEP_REPETITIONS} seeded one-off UEDs of fresh seeded 200-UAV "
        f"swarms (the paper: 100 each), eta = 0, 0.1, ..., 1 at epsilon = 1; epsilon = "
        f"{', '.join(map(str, _EPSILON_VALUES))} at eta = 0.3."
    )


@register_claim(
    "eta-reading",
    "Sec. V-B (text on Fig. 7), eq. (15), Fig. 7",
    "With d_v = eta d_min + (1 - eta) d_max (eq. (15) as printed), the average k* drops as eta grows, while the "
    "average L_max slightly decreases for eta <= 0.3 and continuously increases for eta > 0.3.",
    "Run the Fig. 7 sweep under both readings of eq. (15), as printed and with eta and 1 - eta swapped "
    "(d_v = (1 - eta) d_min + eta d_max), and test the text's trends on each: the Spearman correlation of mean k* "
    "with eta, and of mean L_max with eta beyond 0.3; express the authors' code's d_v in each reading's eta.",
)
def _eta_reading(seed: int) -> ClaimOutcome:
    facts = {reading: _eta_curve_facts(_sweep("eta", seed, reading)) for reading in ("printed", "swapped")}
    matches = {reading: f["k_star_drops_with_eta"] and f["L_max_grows_beyond_0.3"] for reading, f in facts.items()}
    printed, swapped = _sweep("eta", seed, "printed"), _sweep("eta", seed, "swapped")
    # The readings are mirror images (eta <-> 1 - eta), so the two sweeps must agree point for point.
    mirror = max(
        abs(a - b)
        for row_p, row_s in zip(printed.k_star_mean, swapped.k_star_mean)
        for a, b in zip(row_p, reversed(row_s))
        if a is not None and b is not None
    )
    code_eta = _code_eta(seed)
    evidence = {
        "eta_values": _ETA_VALUES,
        "printed": facts["printed"],
        "swapped": facts["swapped"],
        "reading_reproduces_the_text": matches,
        "largest_k_star_difference_printed_eta_vs_swapped_1_minus_eta": mirror,
        "authors_code_eta": code_eta,
        "paper_eta_star": 0.3,
    }
    s = facts["swapped"]
    p = facts["printed"]
    if matches["printed"]:
        verdict, corrected = "holds", None
    elif matches["swapped"]:
        verdict = "holds with correction"
        corrected = (
            f"Sec. V-B's trends hold only for eq. (15) with eta and 1 - eta swapped, d_v = (1 - eta) d_min + "
            f"eta d_max: then k* drops with eta (Spearman rho = {s['spearman_k_star_vs_eta']:.2f}) and L_max grows "
            f"beyond 0.3 (rho = {s['spearman_L_max_vs_eta_beyond_0.3']:.2f}). As printed, k* grows with eta "
            f"(rho = {p['spearman_k_star_vs_eta']:+.2f}) and L_max falls until eta = {p['eta_minimising_mean_L_max']}. "
            f"In the swapped reading the authors' code (d_v = d_min + 0.25 (d_max - d_min)) is eta = "
            f"{code_eta['swapped']:.2f}, next to eta* = 0.3 (eta = {code_eta['printed']:.2f} as printed). At this size "
            "the mean L_max is smallest at "
            + ("eta = 0.3 itself" if s["eta_minimising_mean_L_max"] == 0.3 else
               f"eta = {s['eta_minimising_mean_L_max']} (L_max at 0.3: {100 * (s['L_max_at_0.3_over_minimum'] - 1):.0f}% "
               "above it)")
            + f" and within 10% of its minimum for eta in {s['etas_within_10_percent_of_minimum_L_max']}."
        )
    else:
        verdict = "not reproducible"
        corrected = "Neither reading of eq. (15) reproduces both trends of Sec. V-B at this size; see the curves."
    return ClaimOutcome(verdict, evidence, corrected, size_note=_sweep_size() + " Both readings.")


@register_claim(
    "eta-epsilon-choice",
    "Sec. V-B, Figs. 7-8",
    "k* drops as eta grows while L_max decreases slightly up to eta = 0.3 and grows beyond; with eta = 0.3, k* drops "
    "and L_max grows with epsilon: eta* = 0.3 and epsilon* = 1 balance both.",
    "Run the Fig. 7 and Fig. 8 sweeps at a small size under the settled reading of eq. (15) (swapped: "
    "d_v = (1 - eta) d_min + eta d_max, see claim eta-reading) and compare the shapes of the mean curves.",
)
def _eta_epsilon(seed: int) -> ClaimOutcome:
    from usnet_opt.params import DEFAULT_ETA_READING
    from validation.claim_helpers import column_means, spearman

    reading = DEFAULT_ETA_READING
    eta_facts = _eta_curve_facts(_sweep("eta", seed, reading))
    eps = _sweep("epsilon", seed, reading)
    k_eps = column_means(eps.k_star_mean)
    l_eps = column_means(eps.L_max_mean)
    rho_k_eps, rho_l_eps = spearman(eps.values, k_eps), spearman(eps.values, l_eps)
    trends = {
        "k_star_drops_with_eta": eta_facts["k_star_drops_with_eta"],
        "L_max_grows_beyond_eta_0.3": eta_facts["L_max_grows_beyond_0.3"],
        "k_star_drops_with_epsilon": rho_k_eps is not None and rho_k_eps <= -_TREND_RHO,
        "L_max_grows_with_epsilon": rho_l_eps is not None and rho_l_eps >= _TREND_RHO,
    }
    best_eta = eta_facts["eta_minimising_mean_L_max"]
    eta_shape = best_eta is not None and 0.2 <= best_eta <= 0.4
    k_star = eta_facts["mean_k_star"]
    evidence = {
        "eta_reading": reading,
        "eta_values": _ETA_VALUES,
        "mean_L_max_vs_eta_m": eta_facts["mean_L_max_m"],
        "mean_k_star_vs_eta": k_star,
        "spearman_k_star_vs_eta": eta_facts["spearman_k_star_vs_eta"],
        "spearman_L_max_vs_eta_beyond_0.3": eta_facts["spearman_L_max_vs_eta_beyond_0.3"],
        "eta_minimising_mean_L_max": best_eta,
        "L_max_at_eta_0.3_over_minimum": eta_facts["L_max_at_0.3_over_minimum"],
        "epsilon_values": _EPSILON_VALUES,
        "mean_k_star_vs_epsilon": k_eps,
        "mean_L_max_vs_epsilon_m": l_eps,
        "spearman_k_star_vs_epsilon": rho_k_eps,
        "spearman_L_max_vs_epsilon": rho_l_eps,
        "trends": trends,
    }
    if all(trends.values()) and eta_shape:
        verdict, corrected = "holds", None
    elif all(trends.values()):
        at_best, at_03 = k_star[_ETA_VALUES.index(best_eta)], k_star[_ETA_VALUES.index(0.3)]
        verdict = "holds with correction"
        corrected = (
            f"Under the settled reading of eq. (15) (d_v = (1 - eta) d_min + eta d_max) every trend of Sec. V-B "
            f"holds, but the mean L_max is smallest at eta = {best_eta}, not at 0.3: eta* = 0.3 accepts an L_max "
            f"{100 * (eta_facts['L_max_at_0.3_over_minimum'] - 1):.0f}% above that minimum for fewer GCO iterations "
            f"(mean k* {at_03:.1f} against {at_best:.1f}). With eta = 0.3, k* drops and L_max grows with epsilon, so "
            "epsilon* = 1 is a balance as the paper says."
        )
    else:
        verdict = "not reproducible"
        failed = [name for name, ok in trends.items() if not ok]
        corrected = f"Under the settled reading of eq. (15) these trends of Sec. V-B do not hold at this size: {failed}."
    return ClaimOutcome(verdict, evidence, corrected, size_note=_sweep_size() + f" Reading of eq. (15): {reading}.")
