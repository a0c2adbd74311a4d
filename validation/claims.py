"""The ledger of the paper's checkable claims, each with a verdict and its evidence.

Every entry has an identifier, where it comes from (section, equation, figure), the statement,
how it is checked, and a check function returning a verdict in :data:`VERDICTS` with the numbers
it rests on (a minimal counterexample and the corrected statement where the paper is wrong).
Checks that need a campaign run it in-process at a small, seeded size and say so in
``size_note``.

Claims about CR-MGC or CR-MGCM are checked under several settings of the network: the paper's
(preset ``paper`` with meta parameters: the shipped store when ``CRMGC(meta_store="shipped")``
accepts it, otherwise meta parameters trained inside the check, and the evidence says which),
the authors' code's (preset ``reference-code``) and, where cheap, the toolkit's fair default
(preset ``fair``). Their evidence holds one block per setting, their record a
``verdict_by_setting``, and the overall verdict follows the fairness rule: a claim that CR-MGC
fails must fail with CR-MGC at its best, i.e. under every setting
(:func:`validation.claim_helpers.verdict_over_settings`).

Use :func:`run_ledger` (or ``usnet-opt verify``); a check that raises is recorded as
``crashed`` with its traceback, which makes ``usnet-opt verify`` exit non-zero.
"""

from __future__ import annotations

import math
import time
import traceback
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from usnet_opt.json_ready import to_json_ready
from usnet_opt.params import DEFAULT_HORIZON_STEPS

__all__ = ["VERDICTS", "Claim", "ClaimOutcome", "CLAIMS", "claim_ids", "run_claim", "run_ledger"]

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
    """One checkable statement of the paper."""

    id: str
    source: str
    statement: str
    check: str
    function: Callable[[int], ClaimOutcome] = field(repr=False, compare=False)


CLAIMS: dict[str, Claim] = {}


def _claim(id: str, source: str, statement: str, check: str):
    def register(function: Callable[[int], ClaimOutcome]) -> Callable[[int], ClaimOutcome]:
        CLAIMS[id] = Claim(id, source, statement, check, function)
        return function

    return register


#: Results shared by several checks of one ledger run (campaigns, sweeps, meta parameters), by seed.
_CACHE: dict[str, Any] = {}


def _paper_swarm():
    from usnet_opt.swarm import generate_connected_swarm

    return generate_connected_swarm(200, seed=0)


def _destroyed_instances(counts: list[int], reps: int, seed: int) -> list[tuple[int, int, np.ndarray]]:
    """Remaining positions after seeded breaking one-off UEDs of the seed-0 paper swarm."""
    from usnet_opt.sim.ued import destroy_breaking

    swarm = _paper_swarm()
    instances = []
    for k in counts:
        for rep in range(reps):
            trial_seed = seed * 1000 + rep
            destroyed = destroy_breaking(swarm, k, seed=trial_seed)
            instances.append((k, trial_seed, np.delete(swarm, destroyed, axis=0)))
    return instances


# --------------------------------------------------------------------------- system model


@_claim(
    "link-range-120m",
    "Sec. V, the CLEC with Table II (after eq. CL)",
    "With Table II's values the CLEC reduces to 10 log10(96 l) <= 40.62, so two UAVs link iff l <= 120 m.",
    "Evaluate eq. (CL) exactly (overflow-safe) and find its range by root finding, with the small-scale term "
    "dropped, in the standard Rician form, and as printed.",
)
def _link_range(seed: int) -> ClaimOutcome:
    from usnet_opt.channel import clec_link_range, path_loss_only_range
    from usnet_opt.params import ChannelParameters

    params = ChannelParameters()
    coefficient = 4 * math.pi * params.carrier_frequency_hz / params.speed_of_light_m_s
    evidence = {
        "link_budget_db": params.link_budget_db,
        "path_loss_coefficient_4pi_fc_over_vc": coefficient,
        "paper_coefficient": 96.0,
        "range_paper_approximation_m": 10 ** (params.link_budget_db / 10) / 96.0,
        "range_without_small_scale_m": path_loss_only_range(params),
        "range_rician_form_m": clec_link_range(params, form="rician"),
        "range_as_printed_m": clec_link_range(params, form="printed"),
    }
    return ClaimOutcome(
        "holds with correction",
        evidence,
        "4 pi f_c / v_c = 32 pi = 100.5, not 96: the exact CLEC (without the small-scale term, or with it in the "
        "standard Rician form) gives a link range of 114.7 m; 120 m follows only from the rounding. With the "
        "small-scale term exactly as printed the range is 0.86 m. The toolkit keeps 120 m as the paper's "
        "simplification (default link model) and offers the exact CLEC as CLECLink.",
    )


@_claim(
    "small-scale-negligible",
    "Sec. V (the '≈' after eq. CL), eq. (cl_4)",
    "The small-scale fading term of the CLEC is negligible, so the CLEC is approximately the path-loss condition.",
    "Evaluate the small-scale term on 0..200 m in log space, as printed (I0(2 K l)) and in the standard Rician "
    "form (I0(l rho / sigma_0^2)).",
)
def _small_term(seed: int) -> ClaimOutcome:
    from usnet_opt.channel import small_scale_term_db, small_scale_term_log

    grid = np.linspace(0.01, 200.0, 20_000)
    printed_log = small_scale_term_log(grid, form="printed")
    rician = small_scale_term_db(grid, form="rician")
    evidence = {
        "printed_max_natural_log": float(printed_log.max()),
        "printed_argmax_m": float(grid[np.argmax(printed_log)]),
        "printed_value_at_100m_natural_log": float(small_scale_term_log(100.0, form="printed")),
        "rician_max_db": float(rician.max()),
        "rician_argmax_m": float(grid[np.argmax(rician)]),
        "rician_at_120m_db": float(small_scale_term_db(120.0, form="rician")),
    }
    return ClaimOutcome(
        "holds with correction",
        evidence,
        "Negligible only in the standard Rician form (at most 0.18 dB, near 10 m, and 0 at the link range). As "
        "printed, the term is about exp(990) at 100 m and dominates the CLEC completely.",
    )


# --------------------------------------------------------------------------- RUAV graph


@_claim(
    "algorithm-1-minimal",
    "Algorithm 1, Sec. V-A (Fig. 6)",
    "Algorithm 1 returns the minimum virtual distance d_min that makes the VRG a CCN.",
    "Run Algorithm 1 literally (sorted distances, eigenvalue count) and compare with the bottleneck edge of a "
    "Euclidean MST on seeded one-off UEDs; check the VRG is connected at d_min and not just below.",
)
def _algorithm_1(seed: int) -> ClaimOutcome:
    from validation.properties import check_algorithm_1

    verdicts = [check_algorithm_1(remaining) for _, _, remaining in _destroyed_instances([100, 150, 180], 1, seed)]
    failures = [v.to_dict() for v in verdicts if not v.holds]
    return ClaimOutcome(
        "holds" if not failures else "fails",
        {
            "instances": len(verdicts),
            "failures": failures[:1],
            "d_min_literal_m": [v.details.get("literal") for v in verdicts],
            "d_min_mst_m": [v.details.get("mst_bottleneck") for v in verdicts],
            "max_difference_m": max(v.details.get("difference", 0.0) for v in verdicts),
        },
        size_note="3 seeded one-off UEDs (100, 150, 180 destroyed) of the seed-0 200-UAV swarm; 20 more random "
        "instances per test run in tests/validation.",
    )


@_claim(
    "eigen-count-equals-clusters",
    "Sec. II-B (Omega(lambda = 0 | L_t) = C_t)",
    "The multiplicity of the zero eigenvalue of the Laplacian equals the number of clusters, and the code counts "
    "eigenvalues below 1e-6.",
    "Compare the eigenvalue count with connected components on seeded swarms; find the smallest path graph whose "
    "algebraic connectivity drops below the 1e-6 tolerance (tridiagonal eigensolver).",
)
def _eigen_count(seed: int) -> ClaimOutcome:
    from scipy.linalg import eigh_tridiagonal

    from usnet_opt.graph import adjacency, eigen_cluster_count, number_of_clusters
    from validation.properties import path_eigen_break_size

    agree = 0
    instances = _destroyed_instances([50, 150], 3, seed)
    for _, _, remaining in instances:
        agree += int(eigen_cluster_count(adjacency(remaining)) == number_of_clusters(remaining))
    m = path_eigen_break_size(1e-6)
    diagonal = np.full(m, 2.0)
    diagonal[[0, -1]] = 1.0
    eigenvalues = eigh_tridiagonal(diagonal, -np.ones(m - 1), eigvals_only=True)
    counted = int(np.count_nonzero(np.abs(eigenvalues) < 1e-6))
    return ClaimOutcome(
        "holds with correction",
        {
            "instances_agreeing": agree,
            "instances": len(instances),
            "smallest_miscounted_path_uavs": m,
            "eigenvalues_below_tolerance_for_that_path": counted,
            "lambda_2_of_that_path": float(np.sort(eigenvalues)[1]),
        },
        f"Exact for the multiplicity; the numerical count with tolerance 1e-6 is right only while every cluster's "
        f"algebraic connectivity exceeds 1e-6 (fails for a path of {m} UAVs). usnet-opt counts clusters by "
        f"connected components.",
    )


# --------------------------------------------------------------------------- GCO theory


def _adversarial_graphs() -> dict[str, np.ndarray]:
    from validation.instances import complete_bipartite_adjacency, cycle_adjacency, path_adjacency, star_adjacency, two_node_adjacency

    return {
        "two nodes": two_node_adjacency(),
        "cycle C4": cycle_adjacency(4),
        "cycle C6": cycle_adjacency(6),
        "K_3,3": complete_bipartite_adjacency(3, 3),
        "star S5": star_adjacency(5),
        "path P4": path_adjacency(4),
    }


def _vrgs(seed: int, eta_reading: str = "swapped"):
    """VRGs at the paper's eta* = 0.3 of seeded UEDs, under the settled reading of eq. (d_range)."""
    from usnet_opt.graph import virtual_graph

    return [
        virtual_graph(remaining, 0.3, eta_reading=eta_reading)  # type: ignore[arg-type]
        for _, _, remaining in _destroyed_instances([50, 150], 2, seed)
    ]


@_claim(
    "proposition-1-contraction",
    "Proposition 1, Appendix B",
    "On the mean-constrained space the GCO is a contraction mapping for 0 < H <= 1/||A_v||_inf.",
    "Compute the exact contraction factor of I - H L_v on the mean-zero subspace (in the appendix's metric) at "
    "H = 1/||A_v||_inf for adversarial small graphs and for VRGs of seeded UEDs; apply the GCO to the witness pair.",
)
def _proposition_1(seed: int) -> ClaimOutcome:
    from validation.properties import check_strict_contraction

    graphs = _adversarial_graphs()
    adversarial = {name: check_strict_contraction(a, epsilon=1.0, metric="paper") for name, a in graphs.items()}
    frobenius = {name: check_strict_contraction(a, epsilon=1.0, metric="frobenius") for name, a in graphs.items()}
    swarm_verdicts = [check_strict_contraction(g, epsilon=1.0) for g in _vrgs(seed)]
    printed_verdicts = [check_strict_contraction(g, epsilon=1.0) for g in _vrgs(seed, "printed")]
    spectral = [check_strict_contraction(g, epsilon=1.0, metric="spectral") for g in _vrgs(seed)]
    failing = {name: v.details.get("delta") for name, v in adversarial.items() if not v.holds}
    two_nodes = adversarial["two nodes"]
    return ClaimOutcome(
        "fails" if failing else "holds",
        {
            "delta_appendix_metric": {name: v.details.get("delta") for name, v in adversarial.items()},
            "delta_frobenius_metric": {name: v.details.get("delta") for name, v in frobenius.items()},
            "failing_graphs": failing,
            "delta_on_uav_vrgs_appendix_metric": [v.details.get("delta") for v in swarm_verdicts],
            "delta_on_uav_vrgs_appendix_metric_printed_eta_reading": [v.details.get("delta") for v in printed_verdicts],
            "delta_on_uav_vrgs_spectral_metric": [v.details.get("delta") for v in spectral],
            "minimal_counterexample": two_nodes.to_dict().get("counterexample") if not two_nodes.holds else None,
        },
        "I - H L_v is a strict contraction on the mean-zero space iff the VRG is connected and "
        "0 < H < 2 / lambda_max(L_v) in the 2-norm; at H = 1/||A_v||_inf it is only non-expansive for regular "
        "bipartite graphs (two nodes, even cycles, K_m,m: factor exactly 1). In the appendix's metric (the largest "
        "row 1-norm) the factor is exactly 1 on every VRG with a UAV of degree below n/2, which is the case on the "
        "VRGs of real UEDs at eta* = 0.3 under the settled reading of eq. (d_range); only the nearly complete VRGs "
        "of the printed reading give a factor below 1 there. In the 2-norm the factor is below 1 on all of them.",
        size_note="6 adversarial graphs and 4 VRGs of seeded UEDs (50 and 150 destroyed), eta = 0.3 under both "
        "readings of eq. (d_range).",
    )


@_claim(
    "proposition-1-fixed-point",
    "Proposition 1, Appendix B",
    "There is exactly one fixed point X_bar = G(X_bar) = lim G^k(X) and all its rows equal the centroid c.",
    "Iterate the GCO on adversarial graphs and UAV VRGs and compare with the centroid; check uniqueness through "
    "the null space of L_v.",
)
def _fixed_point(seed: int) -> ClaimOutcome:
    from validation.properties import check_convergence

    rng = np.random.default_rng(seed)
    results = {}
    for name, adjacency_matrix in _adversarial_graphs().items():
        signal = rng.uniform(0, 500, (adjacency_matrix.shape[0], 3))
        results[name] = check_convergence(adjacency_matrix, signal, epsilon=1.0).to_dict()["details"]
    swarm = [check_convergence(g, rng.uniform(0, 500, (g.n, 3)), epsilon=1.0).details["converged"] for g in _vrgs(seed)]
    failing = [name for name, r in results.items() if not r["converged"]]
    return ClaimOutcome(
        "holds with correction" if failing else "holds",
        {
            "converges_at_epsilon_1": {name: r["converged"] for name, r in results.items()},
            "predicted_by_spectrum": {name: r["predicted_converges"] for name, r in results.items()},
            "uav_vrgs_converge": swarm,
            "not_converging": failing,
        },
        "The fixed point in the mean-constrained space is unique (the VRG is connected, so the null space of L_v is "
        "the constant vectors), but lim G^k X need not exist at epsilon = 1: on regular bipartite VRGs the "
        "iteration oscillates forever (two nodes swap places).",
    )


@_claim(
    "epsilon-range",
    "Sec. III-A (H = epsilon / ||A_v||_inf, range (0, 1]) and Sec. V-B (Fig. 8)",
    "The theoretical convergence range of epsilon is (0, 1]; the GCO diverges for epsilon > 1.5.",
    "Compute the exact bound epsilon < 2 ||A_v||_inf / lambda_max(L_v) on VRGs of seeded UEDs and adversarial "
    "graphs; iterate the GCO on a grid of epsilon.",
)
def _epsilon_range(seed: int) -> ClaimOutcome:
    from usnet_opt.gco import iterate_to_connected
    from validation.properties import epsilon_upper_bound

    bounds = [float(epsilon_upper_bound(g)) for g in _vrgs(seed)]
    adversarial = {name: float(epsilon_upper_bound(a)) for name, a in _adversarial_graphs().items()}
    grid = [1.0, 1.25, 1.5, 1.75, 1.9, 2.0, 2.1, 2.5]
    outcome = {}
    for k, trial_seed, remaining in _destroyed_instances([50, 150], 1, seed):
        outcome[f"{k} destroyed (seed {trial_seed})"] = {
            str(eps): iterate_to_connected(remaining, eta=0.3, epsilon=eps, max_iterations=2000).reason for eps in grid
        }
    return ClaimOutcome(
        "holds with correction",
        {"epsilon_bound_on_uav_vrgs": bounds, "epsilon_bound_adversarial": adversarial, "iteration_outcome": outcome},
        "The GCO converges for every X iff 0 < epsilon < 2 ||A_v||_inf / lambda_max(L_v). That bound is at least 1 "
        "on every graph and equals 1 on regular bipartite graphs (so epsilon = 1 is not always convergent); on the "
        "VRGs of UAV swarms it is close to 2, so the divergence seen beyond ~1.5-2 is the spectral bound, and k* can "
        "still be found before divergence.",
        size_note="4 VRGs of seeded UEDs; the grid of epsilon on 2 UEDs.",
    )


#: Fig. 7 / Fig. 8 grids and the small seeded size of the in-process sweeps (the paper: 100 runs
#: per destroyed count).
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
    ``eta_reading`` of eq. (d_range), from :mod:`usnet_opt.hyperparameters`, cached per seed."""
    from usnet_opt.hyperparameters import epsilon_study, eta_study

    key = f"{parameter}-sweep-{seed}-{eta_reading}"
    if key not in _CACHE:
        study, values, fixed = (eta_study, _ETA_VALUES, {"epsilon": 1.0}) if parameter == "eta" else (
            epsilon_study, _EPSILON_VALUES, {"eta": 0.3})
        _CACHE[key] = study(
            values, destroyed=_SWEEP_COUNTS, repetitions=_SWEEP_REPETITIONS, seed=seed, eta_reading=eta_reading, **fixed
        )
    return _CACHE[key]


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
    """The eta of each reading of eq. (d_range) that gives the authors' code's d_v on a seeded UED."""
    from usnet_opt.graph import max_virtual_distance, min_virtual_distance, virtual_distance
    from validation.claim_helpers import linear_coefficient

    _, _, remaining = _destroyed_instances([100], 1, seed)[0]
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


_SWEEP_SIZE = (
    f"Fig. 7 / Fig. 8 sweeps by usnet_opt.hyperparameters.eta_study / epsilon_study: destroyed "
    f"{', '.join(map(str, _SWEEP_COUNTS))} x {_SWEEP_REPETITIONS} seeded one-off UEDs of fresh seeded 200-UAV swarms "
    f"(the paper: 100 each), eta = 0, 0.1, ..., 1 at epsilon = 1; epsilon = {', '.join(map(str, _EPSILON_VALUES))} "
    "at eta = 0.3."
)


@_claim(
    "eta-reading",
    "Sec. V-B (text on Fig. 7), eq. (d_range), Fig. 7",
    "With d_v = eta d_min + (1 - eta) d_max (eq. d_range as printed), the average k* drops as eta grows, while the "
    "average L_max slightly decreases for eta <= 0.3 and continuously increases for eta > 0.3.",
    "Run the Fig. 7 sweep under both readings of eq. (d_range), as printed and with eta and 1 - eta swapped "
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
            f"Sec. V-B's trends hold only for eq. (d_range) with eta and 1 - eta swapped, d_v = (1 - eta) d_min + "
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
        corrected = "Neither reading of eq. (d_range) reproduces both trends of Sec. V-B at this size; see the curves."
    return ClaimOutcome(verdict, evidence, corrected, size_note=_SWEEP_SIZE + " Both readings.")


@_claim(
    "eta-epsilon-choice",
    "Sec. V-B, Figs. 7-8",
    "k* drops as eta grows while L_max decreases slightly up to eta = 0.3 and grows beyond; with eta = 0.3, k* drops "
    "and L_max grows with epsilon: eta* = 0.3 and epsilon* = 1 balance both.",
    "Run the Fig. 7 and Fig. 8 sweeps at a small size under the settled reading of eq. (d_range) (swapped: "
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
            f"Under the settled reading of eq. (d_range) (d_v = (1 - eta) d_min + eta d_max) every trend of Sec. V-B "
            f"holds, but the mean L_max is smallest at eta = {best_eta}, not at 0.3: eta* = 0.3 accepts an L_max "
            f"{100 * (eta_facts['L_max_at_0.3_over_minimum'] - 1):.0f}% above that minimum for fewer GCO iterations "
            f"(mean k* {at_03:.1f} against {at_best:.1f}). With eta = 0.3, k* drops and L_max grows with epsilon, so "
            "epsilon* = 1 is a balance as the paper says."
        )
    else:
        verdict = "not reproducible"
        failed = [name for name, ok in trends.items() if not ok]
        corrected = f"Under the settled reading of eq. (d_range) these trends of Sec. V-B do not hold at this size: {failed}."
    return ClaimOutcome(verdict, evidence, corrected, size_note=_SWEEP_SIZE + f" Reading of eq. (d_range): {reading}.")


@_claim(
    "proposition-2",
    "Proposition 2, Appendix C",
    "When applying the GCO, the positions of all RUAVs move towards their centre.",
    "Check the form the appendix proves (the largest distance to the centre does not grow) and the natural "
    "per-UAV reading (each distance to the centre shrinks) on adversarial graphs and UAV VRGs.",
)
def _proposition_2(seed: int) -> ClaimOutcome:
    from validation.properties import check_individual_distances, check_max_distance_to_centre

    rng = np.random.default_rng(seed)
    graphs = {**_adversarial_graphs(), **{f"uav VRG {i}": g for i, g in enumerate(_vrgs(seed))}}
    proven, individual = {}, {}
    example = None
    for name, graph in graphs.items():
        n = graph.shape[0] if isinstance(graph, np.ndarray) else graph.n
        signal = rng.uniform(0, 500, (n, 3))
        proven[name] = check_max_distance_to_centre(graph, signal, epsilon=1.0).holds
        verdict = check_individual_distances(graph, signal, epsilon=1.0)
        individual[name] = verdict.holds
        if not verdict.holds and example is None:
            example = {"graph": name, **verdict.to_dict()["details"]}
    all_proven = all(proven.values())
    return ClaimOutcome(
        "holds with correction" if all_proven and not all(individual.values()) else ("holds" if all_proven else "fails"),
        {"max_distance_non_increasing": proven, "every_distance_decreasing": individual, "individual_counterexample": example},
        "What the appendix proves is that the largest distance to the (fixed) centroid does not grow; individual "
        "RUAVs can move away from the centre at some iterations.",
    )


@_claim(
    "k-star-exists",
    "Sec. III-A (eq. q*)",
    "There must exist a k* at which X^{k*} makes the RUAV graph a CCN.",
    "Iterate the GCO to k* on seeded UEDs (eta = 0.3, epsilon = 1) and on the two-node counterexample.",
)
def _k_star(seed: int) -> ClaimOutcome:
    from validation.properties import check_k_star

    verdicts = [check_k_star(remaining) for _, _, remaining in _destroyed_instances([10, 100, 190], 2, seed)]
    two_nodes = check_k_star(np.array([[0.0, 0, 0], [500.0, 0, 0]]), eta=0.3, epsilon=1.0, max_iterations=1000)
    return ClaimOutcome(
        "holds with correction" if all(v.holds for v in verdicts) and not two_nodes.holds else ("holds" if two_nodes.holds else "fails"),
        {"uav_instances_with_k_star": sum(v.holds for v in verdicts), "uav_instances": len(verdicts),
         "k_star": [v.details.get("k_star") for v in verdicts], "two_nodes_epsilon_1": two_nodes.to_dict()["details"]},
        "k* exists whenever the GCO converges (0 < epsilon < 2 ||A_v||_inf / lambda_max); with epsilon = 1 on two "
        "RUAVs farther apart than the link range they swap places forever and no k* exists.",
    )


# --------------------------------------------------------------------------- monitoring


def _monitoring_run(seed: int):
    from usnet_opt.sim.ued import DestructionEvent, Scenario
    from usnet_opt.swarm import generate_connected_swarm

    swarm = generate_connected_swarm(60, box=(500.0, 500.0, 100.0), seed=seed)
    scenario = Scenario("ledger", (DestructionEvent(step=2, count=15), DestructionEvent(step=40, count=8)), horizon=120)
    return swarm, scenario


@_claim(
    "centre-bound",
    "Sec. IV-C, eq. (equ:center)",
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


# --------------------------------------------------------------------------- CR-MGC settings

#: Every claim about CR-MGC or CR-MGCM is checked under these settings (issue 16's fairness rule:
#: a verdict that a method fails must hold with the method at its best, so the claim fails only
#: if it fails under each; validation.claim_helpers.verdict_over_settings). "paper": the paper's
#: printed settings (preset ``paper``, M = 50) WITH meta parameters Gamma*_n, as the paper runs
#: CR-MGC; "reference-code": the authors' code (preset ``reference-code``), randomly initialised
#: like their code run without its meta parameters; "fair": the toolkit's default (preset
#: ``fair``), reported beside them where it is cheap.
_SETTING_PRESETS = {"paper": "paper", "reference-code": "reference-code", "fair": "fair"}
_SETTING_LABELS = {
    "paper": "the paper's settings (preset paper with meta parameters)",
    "reference-code": "the authors' code (preset reference-code)",
    "fair": "the toolkit's fair default (preset fair)",
}
#: The n of a shared initialisation trained inside a check (drawn from 2..200 per episode).
_SHARED_N = list(range(2, 201))


def _setting_facts(setting: str) -> dict[str, Any]:
    """The knobs that tell the settings apart (usnet_opt.gcn.presets)."""
    from usnet_opt.gcn.presets import gcn_settings

    s = gcn_settings(_SETTING_PRESETS[setting])
    return {
        "preset": s.name, "eta": s.eta, "epsilon": s.epsilon, "eta_reading": s.eta_reading, "width": s.width,
        "layers": s.layers, "optimizer": s.optimizer, "learning_rate": s.learning_rate,
        "online_episodes_M": s.episodes, "early_stop": s.early_stop, "meta_update": s.meta_update,
        "meta_episodes_U0": s.meta_episodes,
    }


def _shipped_meta_state(n: int) -> dict[str, Any] | None:
    """Gamma*_n of the meta initialisation shipped with the package, for preset ``paper`` (None
    for an n it does not cover)."""
    from usnet_opt.methods.crmgc import CRMGC

    state, how = CRMGC(preset="paper", meta_store="shipped").initial_state(n)
    return state if how == "meta" else None


def _shipped_store_facts() -> dict[str, Any]:
    """What the shipped store's manifest says it is (preset, mode, width, seed, command)."""
    from usnet_opt.gcn.store import MetaStore, shipped_store_path

    manifest = MetaStore.open(shipped_store_path()).manifest
    return {f"shipped_store_{key}": manifest.get(key) for key in ("preset", "mode", "width", "seed", "command")}


def _crmgc_options(setting: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """(CR-MGC constructor options, facts about the setting) for ``setting``; the paper's setting
    takes its meta parameters from the shipped store."""
    facts = _setting_facts(setting)
    options: dict[str, Any] = {"preset": _SETTING_PRESETS[setting]}
    if setting == "paper":
        meta_facts = {"meta_parameters": "the shipped meta initialisation (CRMGC(meta_store='shipped'))",
                      **_shipped_store_facts()}
        return {**options, "meta_store": "shipped"}, {**facts, **meta_facts}
    return options, {**facts, "meta_parameters": None, "initialisation": "random (seeded)"}


def _settings_outcome(by_setting: dict[str, str], detail: str | None) -> tuple[str, str | None]:
    """Overall verdict by the fairness rule and a corrected statement naming where the claim holds."""
    from validation.claim_helpers import settings_sentence, verdict_over_settings

    verdict = verdict_over_settings(by_setting)
    if verdict == "holds":
        return verdict, None
    sentence = settings_sentence(by_setting, _SETTING_LABELS)
    return verdict, f"{sentence} {detail}" if detail else sentence


def _same_but(a, b, *fields: str) -> bool:
    """Whether two GCNSettings differ at most in ``fields`` (and their names)."""
    return a.with_changes(name=b.name, **{f: getattr(b, f) for f in fields}) == b


# --------------------------------------------------------------------------- CR-MGC network


def _disconnected_iterate(remaining: np.ndarray, settings, seed: int):
    """The first on-line iterate whose output is split (C^Q > 1), as a trained network; or None."""
    import torch

    from usnet_opt.gcn.online import prepare_propagation, train_online
    from usnet_opt.graph import number_of_clusters

    losses = train_online(remaining, settings=settings, seed=seed).losses
    matrix, _ = prepare_propagation(remaining, eta=settings.eta, epsilon=settings.epsilon, eta_reading=settings.eta_reading)
    x = torch.from_numpy(remaining).to(torch.float32)
    # A loss above tau flags a candidate (C^Q >= 2, or a displacement above tau): re-train that far
    # (training is deterministic, and the network after e updates gives iterate e) and count the
    # clusters of that network's output.
    for episode in [e for e, loss in enumerate(losses) if e > 0 and loss > settings.tau][:3]:
        model = train_online(remaining, settings=settings, seed=seed, episodes=episode).model
        with torch.no_grad():
            split = model is not None and number_of_clusters(model(x, matrix).double().numpy()) > 1
        if split:
            return episode, model
    return None


def _cluster_term_facts(model, remaining: np.ndarray, settings, seed: int, trials: int, scale: float) -> dict[str, Any]:
    """Autograd and finite-difference facts about tau (C^Q - 1) for one network on one instance."""
    import torch

    from usnet_opt.gcn.loss import restoration_loss
    from usnet_opt.gcn.online import prepare_propagation
    from usnet_opt.graph import number_of_clusters

    matrix, _ = prepare_propagation(remaining, eta=settings.eta, epsilon=settings.epsilon, eta_reading=settings.eta_reading)
    x = torch.from_numpy(remaining).to(torch.float32)
    parameters = [p for p in model.parameters()]
    out = model(x, matrix)
    full = restoration_loss(out, x, tau=settings.tau)
    # The loss code with tau = 0 is its displacement term alone, so the difference is the cluster
    # term exactly as restoration_loss builds it (with a gradient path if it had one).
    displacement = restoration_loss(out, x, tau=0.0)
    cluster_term = full.total - displacement.total
    cluster_grads = torch.autograd.grad(cluster_term, parameters, retain_graph=True, allow_unused=True)
    displacement_grads = torch.autograd.grad(displacement.total, parameters, allow_unused=True)
    nonzero = sum(int(g is not None and bool(torch.any(g != 0))) for g in cluster_grads)
    largest = max((float(g.abs().max()) for g in cluster_grads if g is not None), default=0.0)
    displacement_norm = float(torch.sqrt(sum((g.double() ** 2).sum() for g in displacement_grads if g is not None)))

    generator = torch.Generator().manual_seed(int(seed))
    base = [p.detach().clone() for p in parameters]
    unchanged, moved = 0, []
    with torch.no_grad():
        for _ in range(trials):
            # Relative to each tensor's typical size, so that every layer is perturbed alike.
            for p, b in zip(parameters, base):
                p.copy_(b + scale * b.abs().mean() * torch.randn(b.shape, generator=generator, dtype=b.dtype))
            perturbed = model(x, matrix)
            unchanged += int(number_of_clusters(perturbed.double().numpy()) == full.clusters)
            moved.append(abs(float((perturbed - x).norm(dim=1).max()) - full.max_displacement))
        for p, b in zip(parameters, base):
            p.copy_(b)
    return {
        "clusters_C_Q": full.clusters,
        "cluster_term_value": settings.tau * (full.clusters - 1),
        "max_displacement_m": full.max_displacement,
        "parameter_tensors": len(parameters),
        "tensors_with_nonzero_cluster_term_gradient": nonzero,
        "tensors_with_no_cluster_term_gradient_path": sum(int(g is None) for g in cluster_grads),
        "largest_abs_cluster_term_gradient": largest,
        "displacement_term_gradient_norm": displacement_norm,
        "perturbation_trials": trials,
        "trials_with_C_Q_unchanged": unchanged,
        "mean_abs_change_of_max_displacement_m": float(np.mean(moved)),
    }


@_claim(
    "cluster-term-zero-gradient",
    "Sec. III-B, the loss L(Theta, X_t) = tau (C^Q_t - 1) + max_i ||p^Q_i - p_i|| ('guarantee the CCN')",
    "The term tau (C^Q - 1) of the loss, labelled 'guarantee the CCN', has zero gradient with respect to the "
    "network's parameters almost everywhere (C^Q is an integer, piecewise constant in them): only the displacement "
    "term trains the network, and the cluster term acts only through the choice of the best iterate.",
    "On seeded one-off UEDs, for a freshly initialised, a partly trained and (where one occurs) a split on-line "
    "iterate of the fair network: the autograd gradient of the cluster term as restoration_loss builds it (the "
    "loss minus the same loss at tau = 0) with respect to every parameter, beside the displacement term's gradient "
    "norm; and the cluster count under small random perturbations of all parameters.",
)
def _cluster_term(seed: int) -> ClaimOutcome:
    from usnet_opt.gcn.model import build_model
    from usnet_opt.gcn.online import train_online
    from usnet_opt.gcn.presets import gcn_settings

    settings = gcn_settings("fair")
    trials, scale, partly = 20, 1e-3, 20
    cases = []
    for k, trial_seed, remaining in _destroyed_instances([50, 100, 150], 1, seed):
        networks = {
            "fresh": build_model(settings, seed=trial_seed),
            f"trained {partly} episodes": train_online(remaining, settings=settings, seed=trial_seed, episodes=partly).model,
        }
        split = _disconnected_iterate(remaining, settings, trial_seed)
        if split is not None:
            networks[f"split iterate (episode {split[0]})"] = split[1]
        for name, model in networks.items():
            cases.append({"destroyed": k, "seed": trial_seed, "n_remaining": int(remaining.shape[0]), "network": name,
                          **_cluster_term_facts(model, remaining, settings, trial_seed, trials, scale)})
    zero = all(c["tensors_with_nonzero_cluster_term_gradient"] == 0 for c in cases)
    trains = all(c["displacement_term_gradient_norm"] > 0 for c in cases)
    unchanged = sum(c["trials_with_C_Q_unchanged"] for c in cases)
    evidence = {
        "cases": cases,
        "every_cluster_term_gradient_zero": zero,
        "every_displacement_gradient_nonzero": trains,
        "largest_abs_cluster_term_gradient": max(c["largest_abs_cluster_term_gradient"] for c in cases),
        "smallest_displacement_gradient_norm": min(c["displacement_term_gradient_norm"] for c in cases),
        "split_cases": sum(int(c["clusters_C_Q"] > 1) for c in cases),
        "perturbations_with_C_Q_unchanged": f"{unchanged} / {trials * len(cases)}",
        "perturbation_scale": f"{scale} x mean |entry| of each parameter tensor",
    }
    holds = zero and trains
    return ClaimOutcome(
        "holds" if holds else "fails",
        evidence,
        "The gradient of tau (C^Q - 1) is zero, so gradient descent on the loss is gradient descent on the largest "
        "displacement alone: training pulls the output towards the input positions, i.e. towards the split swarm; "
        "the cluster term acts only by ranking iterates (the output kept is the lowest-loss one, connected when any "
        "was) and cannot 'guarantee the CCN'. A differentiable connectivity surrogate (usnet_opt.gcn.loss, "
        "surrogate='mst' or 'algebraic') is needed for the network to be trained towards connectivity."
        if holds else "The cluster term carries a gradient in this loss code; see the cases.",
        size_note=f"3 seeded one-off UEDs (50, 100, 150 destroyed) of the seed-0 swarm; fair preset (width "
        f"{settings.width}); networks: fresh, after {partly} on-line episodes, and the first split on-line iterate "
        f"(of M = {settings.episodes}) where one occurs; {trials} perturbations each.",
    )


#: Budget of the shared-versus-per-n comparison: the same number of meta episodes for the shared
#: initialisation as for each per-n network (so the shared one gets 1/len(n values) of the compute).
_SHARING_META_EPISODES = 100
#: The shared initialisation passes when its mean J_s is at most this much above the per-n one's.
_SHARING_TOLERANCE = 0.05
#: Seeded one-off UEDs of the comparison: destroyed counts x repetitions (n = 200 - count).
_SHARING_COUNTS = [10, 50, 100, 150, 190]
_SHARING_REPS = 2


@_claim(
    "one-network-for-every-n",
    "Sec. III-B ('we build N - 1 GCNs ... The n-th mGCN specifically deals with the case where the number of RUAVs "
    "is n'), Algorithm 2, Sec. V-C (199 mGCNs)",
    "The paper builds one mGCN per number n of remaining UAVs (N - 1 = 199 for 200 UAVs), but the GCN's parameters "
    "do not depend on n, so one network (one meta initialisation) can serve every n.",
    "Compare the parameter shapes of networks meta-trained for several n; apply one network to inputs of every n "
    "tested; meta-train one shared initialisation (n drawn from 2..200 per episode) and per-n initialisations with "
    "the same number of episodes each, train on-line from each on seeded one-off UEDs and compare J_s (the largest "
    "displacement of the GCN output).",
)
def _one_network(seed: int) -> ClaimOutcome:
    from usnet_opt.gcn.meta import meta_train
    from usnet_opt.gcn.online import train_online
    from usnet_opt.gcn.presets import REFERENCE_WIDTH, gcn_settings
    from usnet_opt.gcn.store import expected_shapes
    from validation.claim_helpers import relative_difference

    settings = gcn_settings("paper")
    instances = _destroyed_instances(_SHARING_COUNTS, _SHARING_REPS, seed)
    ns = sorted({int(r.shape[0]) for _, _, r in instances})
    shipped = {n: _shipped_meta_state(n) for n in ns}
    # Only a store that hands every n the same tensors is one shared network.
    first = shipped[ns[0]]
    shipped_shared = first is not None and all(
        s is not None and s.keys() == first.keys() and all(bool((s[k] == first[k]).all()) for k in first) for s in shipped.values()
    )
    # The same budget as each per-n network: the comparison that isolates sharing itself.
    equal_budget = meta_train(_SHARED_N, settings=settings, seed=seed, episodes=_SHARING_META_EPISODES).state
    in_check = f"meta-trained inside the check for n = {_SHARED_N[0]}..{_SHARED_N[-1]}, {_SHARING_META_EPISODES} episodes"
    if shipped_shared:
        shared_state = first
        shared_source = f"the shipped meta initialisation (CRMGC(meta_store='shipped')), trained with its own budget"
    else:
        shared_state, shared_source = equal_budget, in_check
    per_n = {n: meta_train(n, settings=settings, seed=seed, episodes=_SHARING_META_EPISODES).state for n in ns}

    shapes = {f"n = {n}": {k: list(v.shape) for k, v in state.items()} for n, state in per_n.items()}
    shapes["shared"] = {k: list(v.shape) for k, v in shared_state.items()}
    reference = expected_shapes(width=settings.width, layers=settings.layers, bias=settings.bias)
    identical = all(s == reference for s in shapes.values())

    labels = ["shared", "per_n", "random"] + (["shared_equal_budget"] if shipped_shared else [])
    cases = []
    for k, trial_seed, remaining in instances:
        starts = {"shared": shared_state, "per_n": per_n[int(remaining.shape[0])], "random": None,
                  "shared_equal_budget": equal_budget}
        row: dict[str, Any] = {"destroyed": k, "seed": trial_seed, "n_remaining": int(remaining.shape[0])}
        for label in labels:
            result = train_online(remaining, settings=settings, initial_state=starts[label], seed=trial_seed)
            row[f"{label}_J_s_m"] = result.max_displacement
            row[f"{label}_connected"] = result.connected
            row[f"{label}_output_shape"] = list(result.targets.shape)
        cases.append(row)
    both = [c for c in cases if all(c[f"{label}_connected"] for label in labels if label != "random")]
    mean = {label: float(np.mean([c[f"{label}_J_s_m"] for c in both])) if both else None for label in labels}
    connected = {label: sum(int(c[f"{label}_connected"]) for c in cases) for label in labels}
    gap = relative_difference(mean["shared"], mean["per_n"]) if both else None

    def parameters(width: int) -> int:
        return int(sum(np.prod(s) for s in expected_shapes(width=width, layers=settings.layers, bias=settings.bias).values()))

    storage = {
        f"width {w}": {"parameters_per_network": parameters(w), "per_n_networks": 199,
                       "per_n_megabytes_float32": 199 * 4 * parameters(w) / 1e6, "shared_megabytes_float32": 4 * parameters(w) / 1e6}
        for w in (settings.width, REFERENCE_WIDTH)
    }
    evidence = {
        "parameter_shapes_identical_for_every_n": identical,
        "parameter_shapes": reference,
        "networks_with_these_shapes": [label for label, s in shapes.items() if s == reference],
        "networks_with_other_shapes": {label: s for label, s in shapes.items() if s != reference},
        "n_values_served_by_the_shared_network": ns,
        "shared_initialisation": shared_source,
        **(_shipped_store_facts() if shipped_shared else {}),
        "shared_equal_budget_minus_per_n_over_per_n": (
            relative_difference(mean["shared_equal_budget"], mean["per_n"]) if shipped_shared and both else gap
        ),
        "cases": cases,
        "mean_J_s_m_over_compared_cases": mean,
        "connected_outputs": connected,
        "cases_compared": len(both),
        "shared_minus_per_n_over_per_n": gap,
        "cases_shared_at_most_per_n": sum(int(c["shared_J_s_m"] <= c["per_n_J_s_m"]) for c in both),
        "tolerance": _SHARING_TOLERANCE,
        "storage": storage,
    }
    as_good = gap is not None and gap <= _SHARING_TOLERANCE and connected["shared"] >= connected["per_n"]
    if not identical:
        verdict = "fails"
        corrected = "The parameter shapes differ between n; see parameter_shapes."
    elif as_good:
        verdict = "holds"
        corrected = None
    else:
        verdict = "holds with correction"
        corrected = (
            "The network's parameters do not depend on n, so one network can serve every n, but at this budget the "
            f"shared initialisation is worse than per-n ones (mean J_s {mean['shared']} m against {mean['per_n']} m; "
            f"connected {connected['shared']} against {connected['per_n']} of {len(cases)}): per-n meta parameters "
            "buy quality, not feasibility."
        )
    return ClaimOutcome(
        verdict,
        evidence,
        corrected,
        size_note=f"Preset paper (width {settings.width}, M = {settings.episodes}); {_SHARING_META_EPISODES} meta "
        f"episodes for the shared initialisation and for each per-n one (the paper: U0 = 400); {len(instances)} seeded "
        f"one-off UEDs ({', '.join(map(str, _SHARING_COUNTS))} destroyed x {_SHARING_REPS}) of the seed-0 swarm; "
        f"shared side: {shared_source}" + (f" (and the in-check one, {_SHARING_META_EPISODES} episodes, beside it)." if shipped_shared else "."),
    )


# --------------------------------------------------------------------------- experiments


def _one_off_campaign(seed: int, counts: list[int], reps: int, methods: dict[str, dict]) -> list[dict[str, Any]]:
    from validation.experiments.one_off import one_off_trial

    rows = []
    for method, options in methods.items():
        for k in counts:
            for rep in range(reps):
                rows.append(one_off_trial({"n_uavs": 200, "swarm_seed": 0, "method": method, "options": options, "destroyed": k}, seed * 1000 + rep))
    return rows


_BASELINES = {"gcn2017": {"episodes": 50}, "hero": {}, "sidr": {}, "csds": {}, "cen": {}}
_SMALL_COUNTS = [10, 100, 190]
_SMALL_REPS = 2
_CAMPAIGN_SETTINGS = ("paper", "reference-code", "fair")
_CAMPAIGN_SIZE = (
    f"Destroyed {', '.join(map(str, _SMALL_COUNTS))} x {_SMALL_REPS} seeds on the seed-0 swarm (the paper: 10..190 x "
    "100); CR-MGC under each setting (reference-code: width 500, up to 1000 on-line episodes with the code's early "
    "stop, a few seconds per plan at 190 remaining UAVs here), GCN-2017 with 50 on-line steps (the comparison code: "
    f"1000); not-healed runs count as {DEFAULT_HORIZON_STEPS} steps."
)


def _mean_js(rows: list[dict[str, Any]]) -> dict[str, dict[int, float]]:
    table: dict[str, dict[int, list[float]]] = {}
    for row in rows:
        steps = row["steps_to_connect"] if row["steps_to_connect"] is not None else DEFAULT_HORIZON_STEPS
        table.setdefault(row["method"], {}).setdefault(row["destroyed"], []).append(steps)
    return {m: {k: float(np.mean(v)) for k, v in by_k.items()} for m, by_k in table.items()}


def _small_one_off(seed: int) -> dict[str, list[dict[str, Any]]]:
    """The small one-off campaign: rows of the baselines and of CR-MGC under each setting, cached."""
    key = f"one-off-{seed}"
    if key not in _CACHE:
        campaign = {"baselines": _one_off_campaign(seed, _SMALL_COUNTS, _SMALL_REPS, _BASELINES)}
        for setting in _CAMPAIGN_SETTINGS:
            options, _ = _crmgc_options(setting)
            campaign[setting] = _one_off_campaign(seed, _SMALL_COUNTS, _SMALL_REPS, {"crmgc": options})
        _CACHE[key] = campaign
    return _CACHE[key]


@_claim(
    "fig11-crmgc-fastest",
    "Sec. V-D, Fig. 11",
    "CR-MGC's average self-healing time J_s is smaller than that of every other algorithm at every number of "
    "destroyed UAVs.",
    "Simulate CR-MGC (under the paper's settings with meta parameters, the authors' code's and the fair default) "
    "and the five other algorithms on seeded one-off UEDs and compare the mean steps to reconnect.",
)
def _fig11(seed: int) -> ClaimOutcome:
    campaign = _small_one_off(seed)
    baselines = _mean_js(campaign["baselines"])
    fastest_baseline = {k: min(baselines, key=lambda m: baselines[m][k]) for k in _SMALL_COUNTS}
    blocks, by_setting = {}, {}
    for setting in _CAMPAIGN_SETTINGS:
        rows = campaign[setting]
        crmgc = _mean_js(rows)["crmgc"]
        fastest = {k: crmgc[k] <= baselines[fastest_baseline[k]][k] for k in _SMALL_COUNTS}
        by_setting[setting] = "holds" if all(fastest.values()) else "fails"
        blocks[setting] = {
            "setting": _crmgc_options(setting)[1],
            "crmgc_mean_steps_to_connect": crmgc,
            "crmgc_fastest_per_count": fastest,
            "crmgc_mean_plan_max_displacement_m": {
                k: float(np.mean([r["plan_max_displacement_m"] for r in rows if r["destroyed"] == k])) for k in _SMALL_COUNTS
            },
            "gcn_output_connected": sum(int(bool(r["gcn_connected"])) for r in rows),
            "plans": len(rows),
        }
    verdict, corrected = _settings_outcome(
        by_setting,
        "At this size the fastest baseline per destroyed count is "
        + ", ".join(f"{k}: {fastest_baseline[k]} ({baselines[fastest_baseline[k]][k]:.0f} steps)" for k in _SMALL_COUNTS)
        + "; CR-MGC's means per setting are in the evidence.",
    )
    return ClaimOutcome(
        verdict,
        {"baselines_mean_steps_to_connect": baselines, "fastest_baseline_per_count": fastest_baseline, "settings": blocks},
        corrected,
        size_note=_CAMPAIGN_SIZE,
        verdict_by_setting=by_setting,
    )


@_claim(
    "fig17-online-time",
    "Sec. V-F, Fig. 17",
    "CR-MGC's on-line time per step is of the same magnitude as HERO, CEN and SIDR and much smaller than CSDS and GCN-2017.",
    "Measure each method's decision time per disconnected step and CR-MGC's planning time (under the paper's "
    "settings with meta parameters, the authors' code's and the fair default) in the small one-off campaign.",
)
def _fig17(seed: int) -> ClaimOutcome:
    campaign = _small_one_off(seed)

    def means(rows: list[dict[str, Any]], key: str) -> dict[str, float]:
        table: dict[str, list[float]] = {}
        for row in rows:
            table.setdefault(row["method"], []).append(row[key])
        return {m: float(np.mean(v)) for m, v in table.items()}

    base_step = means(campaign["baselines"], "online_time_per_step_s")
    base_first = means(campaign["baselines"], "first_decision_time_s")
    blocks, by_setting = {}, {}
    for setting in _CAMPAIGN_SETTINGS:
        step = means(campaign[setting], "online_time_per_step_s")["crmgc"]
        first = means(campaign[setting], "first_decision_time_s")["crmgc"]
        magnitude = lambda v: math.floor(math.log10(v)) if v > 0 else 0  # noqa: E731
        same_as_light = all(abs(magnitude(first) - magnitude(base_first[m])) <= 1 for m in ("hero", "cen", "sidr"))
        below_heavy = all(first < base_first[m] for m in ("csds", "gcn2017"))
        by_setting[setting] = "holds" if same_as_light and below_heavy else "fails"
        blocks[setting] = {
            "setting": _crmgc_options(setting)[1],
            "crmgc_mean_time_per_step_s": step,
            "crmgc_mean_first_decision_time_s": first,
            "same_magnitude_as_hero_cen_sidr": same_as_light,
            "below_csds_and_gcn2017": below_heavy,
        }
    verdict, corrected = _settings_outcome(
        by_setting,
        "CR-MGC plans once (a GCN training of tenths of a second to seconds) while CEN, HERO and SIDR decide in "
        "microseconds per step; see the measured times.",
    )
    return ClaimOutcome(
        verdict,
        {"baselines_mean_time_per_step_s": base_step, "baselines_mean_first_decision_time_s": base_first, "settings": blocks},
        corrected,
        size_note="Same small one-off campaign as fig11-crmgc-fastest, this machine (2 CPU cores, one torch thread).",
        verdict_by_setting=by_setting,
    )


#: Meta / pre-training episodes of Fig. 10's in-check parameters, and its on-line episodes M.
_FIG10_TRAINING_EPISODES = 50
_FIG10_M = 50


@_claim(
    "fig10-meta-initialisation",
    "Sec. V-C, Fig. 10",
    "On-line training from meta parameters starts lower (about 570 versus 700 pre-trained and 900 random) and ends "
    "lower than from pre-trained or random parameters.",
    "For the instance's n, take meta parameters (shipped, or meta-trained here) and pre-trained ones under the "
    "paper's settings and the authors' code's, and record the on-line loss for M = 50 from meta, pre-trained and "
    "random parameters.",
)
def _fig10(seed: int) -> ClaimOutcome:
    from usnet_opt.gcn.meta import meta_train, online_curves, pretrain
    from usnet_opt.gcn.presets import gcn_settings

    _, trial_seed, remaining = _destroyed_instances([150], 1, seed)[0]
    n = int(remaining.shape[0])
    blocks, by_setting = {}, {}
    for setting in ("paper", "reference-code"):
        settings = gcn_settings(_SETTING_PRESETS[setting])
        meta_state = _shipped_meta_state(n) if setting == "paper" else None
        shipped_facts: dict[str, Any] = {}
        if meta_state is not None:
            source = "the shipped meta initialisation (CRMGC(meta_store='shipped'))"
            shipped_facts = _shipped_store_facts()
            # A pre-trained network as expensive as the shipped meta parameters (the preset's U0).
            pre_episodes = settings.meta_episodes
        else:
            meta_state = meta_train(n, settings=settings, seed=trial_seed, episodes=_FIG10_TRAINING_EPISODES).state
            source = f"meta-trained inside the check for n = {n} ({settings.meta_update}, {_FIG10_TRAINING_EPISODES} episodes)"
            pre_episodes = _FIG10_TRAINING_EPISODES
        pre = pretrain(n, settings=settings, seed=trial_seed, episodes=pre_episodes)
        curves = online_curves(remaining, meta_state=meta_state, pretrained_state=pre.state, settings=settings,
                               seed=trial_seed, episodes=_FIG10_M)
        summary = {label: {"first": curves[label][0], "last": curves[label][-1], "min": min(curves[label])}
                   for label in ("meta", "pretrained", "random")}
        starts_lowest = summary["meta"]["first"] <= min(s["first"] for s in summary.values())
        ends_lowest = summary["meta"]["min"] <= min(s["min"] for s in summary.values())
        # Half of the claim (a lower start or a lower end) is a correction of it, not a failure.
        by_setting[setting] = (
            "holds" if starts_lowest and ends_lowest else "holds with correction" if starts_lowest or ends_lowest
            else "not reproducible"
        )
        blocks[setting] = {
            "setting": {**_setting_facts(setting), "meta_parameters": source, **shipped_facts,
                        "pretraining_episodes": pre_episodes},
            "curves": summary,
            "meta_starts_lowest": starts_lowest,
            "meta_ends_lowest": ends_lowest,
            # A flat curve means on-line training cannot move the output (e.g. a saturated tanh
            # sending every UAV to a corner of the box), whatever the initial loss.
            "flat_curves": [label for label in summary if max(curves[label]) - min(curves[label]) < 1e-6],
        }
    fair_is_paper = _same_but(gcn_settings("fair"), gcn_settings("paper"), "episodes")
    verdict, corrected = _settings_outcome(
        by_setting,
        "From meta parameters the on-line loss " + "; ".join(
            f"{'starts' if b['meta_starts_lowest'] else 'does not start'} lowest and "
            f"{'ends' if b['meta_ends_lowest'] else 'does not end'} lowest under {_SETTING_LABELS[s]} (meta "
            f"{b['curves']['meta']['first']:.0f} -> {b['curves']['meta']['min']:.0f}, pre-trained "
            f"{b['curves']['pretrained']['first']:.0f} -> {b['curves']['pretrained']['min']:.0f}, random "
            f"{b['curves']['random']['first']:.0f} -> {b['curves']['random']['min']:.0f}"
            + (", a flat meta curve: the output is stuck" if "meta" in b["flat_curves"] else "") + ")"
            for s, b in blocks.items()) + " (the paper: 570 against 700 and 900 at the start).",
    )
    return ClaimOutcome(
        verdict,
        {"n_remaining": n, "online_episodes_M": _FIG10_M, "settings": blocks,
         "fair": "identical to paper at M = 50 (not run)" if fair_is_paper else "not run"},
        corrected,
        size_note=f"One instance (150 destroyed), M = {_FIG10_M}, under preset paper and reference-code (width 500, "
        f"Adam-delta meta update). Meta parameters: " + "; ".join(
            f"{setting}: {block['setting']['meta_parameters']}, pre-training {block['setting']['pretraining_episodes']} "
            "episodes" for setting, block in blocks.items()) + " (the paper: U0 = 400).",
        verdict_by_setting=by_setting,
    )


@_claim(
    "fig9-meta-loss",
    "Sec. V-C, Fig. 9",
    "The meta-learning loss starts from about 1000 and drops steadily to about 500.",
    "Meta-train one mGCN at a small size under the paper's meta update and the authors' code's, and compare the "
    "first and last tenth of the loss curve.",
)
def _fig9(seed: int) -> ClaimOutcome:
    from usnet_opt.gcn.presets import gcn_settings
    from validation.experiments.meta_learning import meta_training_trial

    n, episodes = 100, 40
    blocks, by_setting = {}, {}
    for setting in ("paper", "reference-code"):
        record = meta_training_trial({"preset": _SETTING_PRESETS[setting], "n": n, "episodes": episodes}, seed)
        losses = np.asarray(record["query_loss"], dtype=float)
        tenth = max(len(losses) // 10, 1)
        first, last = float(losses[:tenth].mean()), float(losses[-tenth:].mean())
        reproduced = last < first and last <= 0.6 * first
        by_setting[setting] = "holds" if reproduced else "not reproducible"
        blocks[setting] = {"setting": _setting_facts(setting), "episodes": len(losses), "first_tenth_mean": first,
                           "last_tenth_mean": last, "decreasing": bool(last < first), "time_s": record["time_s"]}
    # The fair preset changes only the on-line M, so its meta-training is the paper's.
    fair_is_paper = _same_but(gcn_settings("fair"), gcn_settings("paper"), "episodes")
    detail = "At this size the meta-learning loss falls only " + "; ".join(
        f"from {b['first_tenth_mean']:.0f} to {b['last_tenth_mean']:.0f} ({_SETTING_LABELS[s]})" for s, b in blocks.items()
    ) + "; the paper's drop from about 1000 to 500 is not reproduced."
    verdict, corrected = _settings_outcome(by_setting, detail)
    return ClaimOutcome(
        verdict,
        {"n": n, "settings": blocks, "fair": "same meta-training as paper (not run)" if fair_is_paper else "not run"},
        corrected,
        size_note=f"One mGCN (n = {n}), {episodes} episodes (the paper: 199 mGCNs, U0 = 400) per setting.",
        verdict_by_setting=by_setting,
    )


@_claim(
    "jc-ratio-98",
    "Sec. V-E, Figs. 15-16",
    "J_c with CR-MGCM (monitoring) over J_c^G with CR-MGCM_glob (global information) is 0.311 / 0.317 = 98.11%.",
    "Run CR-MGCM and CR-MGCM_glob on general UED 1 (seed 0) and compare J_c, with CR-MGC under the paper's settings "
    "(Algorithm 3 as printed and the published comparison's mechanism) and the authors' code's (the published "
    "mechanism).",
)
def _jc_ratio(seed: int) -> ClaimOutcome:
    from validation.experiments.general_ued import general_ued_trial

    base = {"n_uavs": 200, "swarm_seed": 0, "scenario": "general-01"}
    paper_ratio = 0.311 / 0.317
    # The authors' code is the published comparison; Algorithm 3 as printed with its width-500
    # network would add about 35 s here, so it runs under the paper's settings only.
    runs = {"paper": ("paper", "published"), "reference-code": ("published",)}
    names = {"paper": "Algorithm 3 as printed", "published": "the published comparison's mechanism"}
    monitoring_options = {"paper": None, "published": {"ghost_relays": True}}
    blocks, by_setting = {}, {}
    for setting, variants in runs.items():
        options, facts = _crmgc_options(setting)
        values, ratios = {}, {}
        for variant in variants:
            method_options = {"variant": variant, **options}
            monitored = general_ued_trial({**base, "method": "crmgcm", "options": method_options, "information": "monitoring",
                                           "monitoring_options": monitoring_options[variant]}, seed)
            global_ = general_ued_trial({**base, "method": "crmgcm-glob", "options": method_options, "information": "global"}, seed)
            values[variant] = {"J_c_crmgcm": monitored["J_c"], "J_c_G_crmgcm_glob": global_["J_c"],
                               "planner_runs_crmgcm": monitored["method_info"].get("planner_runs")}
            ratios[variant] = monitored["J_c"] / global_["J_c"] if global_["J_c"] > 0 else None
        close = {variant: ratio is not None and abs(ratio - paper_ratio) <= 0.05 for variant, ratio in ratios.items()}
        by_setting[setting] = "holds" if close.get("paper") else ("holds with correction" if close.get("published") else "not reproducible")
        blocks[setting] = {"setting": facts, "values": values, "ratio": ratios, "ratio_within_0.05": close,
                           "mechanisms_not_run": [names[v] for v in ("paper", "published") if v not in variants]}
    detail = "Ratios J_c / J_c^G: " + "; ".join(
        f"{_SETTING_LABELS[setting]}: " + ", ".join(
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
    verdict, corrected = _settings_outcome(by_setting, detail)
    return ClaimOutcome(
        verdict,
        {"paper_ratio": paper_ratio, "settings": blocks},
        corrected,
        size_note="One scenario (general-01), seed 0 (the paper: ten scenarios); CR-MGC with its setting's M (paper: "
        "50 with meta parameters; reference-code: up to 1000 with early stop, width 500, published mechanism only). "
        "The fair default is not run here (about 25 s more).",
        verdict_by_setting=by_setting,
    )


@_claim(
    "crmgc-minimises-js",
    "Sec. III-B (P1 and P1-dagger), Sec. V-D",
    "CR-MGC's output approximates the solution of P1, i.e. it minimises the largest displacement J_s.",
    "Compare CR-MGC's J_s (under the paper's settings with meta parameters, the authors' code's and the fair "
    "default) with the certified optimum of the exact MISOCP (SCIP) and the best lower bound on seeded small "
    "instances.",
)
def _crmgc_minimises(seed: int) -> ClaimOutcome:
    from usnet_opt.methods.registry import get_method
    from validation.gaps import gap_rows

    planners = {"gco": {}, "cen": {}, "mst-socp": {}, "misocp": {"time_limit": 30.0}}
    settings = {setting: _crmgc_options(setting) for setting in _CAMPAIGN_SETTINGS}
    instances = []
    for k, trial_seed, remaining in _destroyed_instances([188, 190], 2, seed):
        rows = {row["planner"]: row for row in gap_rows(remaining, planners, seed=trial_seed)}
        optimum = rows["misocp"]["J_s_m"]
        bound = rows["misocp"]["lower_bound"]
        entry: dict[str, Any] = {
            "destroyed": k, "seed": trial_seed, "n_remaining": int(remaining.shape[0]),
            "misocp_J_s_m": optimum, "misocp_status": rows["misocp"]["status"], "lower_bound_m": bound,
        }
        for setting, (options, _) in settings.items():
            plan = get_method("crmgc", **options).plan(remaining, seed=trial_seed)
            js = float(plan.max_displacement)
            entry[setting] = {
                "J_s_m": js, "connected": bool(plan.connected), "fallback_used": plan.info.get("fallback_used"),
                "initialisation": plan.info.get("initialisation"),
                "gap_to_optimum": (js - optimum) / optimum if optimum else None,
                "ratio_to_bound": js / bound if bound and bound > 0 else None,
            }
        instances.append(entry)
    optimal = [i for i in instances if i["misocp_status"] == "optimal" and i["misocp_J_s_m"] is not None]
    by_setting = {}
    for setting in settings:
        worse = [i for i in optimal if not i[setting]["connected"] or i[setting]["J_s_m"] > i["misocp_J_s_m"] * (1 + 1e-3) + 1e-6]
        by_setting[setting] = "not checkable" if not optimal else ("fails" if worse else "holds")
    summary = {
        setting: {"mean_gap_to_optimum": float(np.mean([i[setting]["gap_to_optimum"] for i in optimal])) if optimal else None}
        for setting in settings
    }
    verdict, corrected = _settings_outcome(
        by_setting,
        "Where CR-MGC fails it returns a connected plan but not a minimiser of J_s: its largest displacement exceeds "
        "the certified optimum on the instances listed (mean excess per setting in the evidence).",
    )
    return ClaimOutcome(
        verdict,
        {"instances": instances, "summary": summary, "settings": {s: facts for s, (_, facts) in settings.items()}},
        corrected,
        size_note="4 seeded UEDs leaving 10-12 UAVs (188 and 190 destroyed), MISOCP time limit 30 s; CR-MGC under "
        "the paper's settings (meta parameters), reference-code and fair (small n keeps reference-code at about 1.5 s "
        "per plan).",
        verdict_by_setting=by_setting,
    )


@_claim(
    "fig6-vrg-connects-at-c1",
    "Sec. V-A, Fig. 6",
    "With d_v = 120 + c (d_min - 120) the VRG has more than one cluster for c < 1 and forms a CCN at c = 1.",
    "Count the VRG's clusters on a grid of c for seeded UEDs.",
)
def _fig6(seed: int) -> ClaimOutcome:
    from validation.experiments.virtual_clusters import virtual_clusters_trial

    c_values = [0.0, 0.5, 0.9, 0.99, 1.0, 1.2]
    rows = [virtual_clusters_trial({"n_uavs": 200, "swarm_seed": 0, "destroyed": k, "c_values": c_values}, seed * 1000 + r) for k in (10, 50, 100, 150) for r in range(2)]
    at_one = [row["clusters"][c_values.index(1.0)] for row in rows]
    below = [row["clusters"][c_values.index(0.99)] for row in rows]
    holds = all(v == 1 for v in at_one) and all(v > 1 for v in below)
    return ClaimOutcome(
        "holds" if holds else "fails",
        {"c_values": c_values, "clusters_at_c_1": at_one, "clusters_at_c_0.99": below,
         "mean_clusters": [float(np.mean([row["clusters"][i] for row in rows])) for i in range(len(c_values))]},
        size_note="4 destroyed counts x 2 seeds (the paper: 100 each).",
    )


# --------------------------------------------------------------------------- running


def claim_ids() -> list[str]:
    return list(CLAIMS)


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
