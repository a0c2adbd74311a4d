"""Checks of the system model: the link budget and the channel (Sec. II-A, Sec. V after eq. (6)),
the RUAV graph's clusters (Sec. II-B), Algorithm 1's d_min and the VRG at d_min (Sec. V-A, Fig. 6)."""

from __future__ import annotations

import math

import numpy as np

from validation.claims.ledger import ClaimOutcome, register_claim
from validation.claims.shared import destroyed_instances

__all__: list[str] = []


# --------------------------------------------------------------------------- channel


@register_claim(
    "link-range-120m",
    "Sec. V, the CLEC with Table II (after eq. (6))",
    "With Table II's values the CLEC reduces to 10 log10(96 l) <= 40.62, so two UAVs link iff l <= 120 m.",
    "Evaluate eq. (6) exactly (overflow-safe) and find its range by root finding, with the small-scale term "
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


@register_claim(
    "small-scale-negligible",
    "Sec. V (the '≈' after eq. (6)), eq. (4)",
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


@register_claim(
    "algorithm-1-minimal",
    "Algorithm 1, Sec. V-A (Fig. 6)",
    "Algorithm 1 returns the minimum virtual distance d_min that makes the VRG a CCN.",
    "Run Algorithm 1 literally (sorted distances, eigenvalue count) and compare with the bottleneck edge of a "
    "Euclidean MST on seeded one-off UEDs; check the VRG is connected at d_min and not just below.",
)
def _algorithm_1(seed: int) -> ClaimOutcome:
    from validation.properties import check_algorithm_1

    verdicts = [check_algorithm_1(remaining) for _, _, remaining in destroyed_instances([100, 150, 180], 1, seed)]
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


@register_claim(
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
    instances = destroyed_instances([50, 150], 3, seed)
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


@register_claim(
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
