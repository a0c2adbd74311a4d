"""The ledger of the paper's checkable claims, each with a verdict and its evidence.

Every entry has an identifier, where it comes from (section, equation, figure), the statement,
how it is checked, and a check function returning a verdict in :data:`VERDICTS` with the numbers
it rests on (a minimal counterexample and the corrected statement where the paper is wrong).
Checks that need a campaign run it in-process at a small, seeded size and say so in
``size_note``.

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

__all__ = ["VERDICTS", "Claim", "ClaimOutcome", "CLAIMS", "claim_ids", "run_claim", "run_ledger", "claim_trial"]

VERDICTS = ("holds", "holds with correction", "fails", "not reproducible", "not checkable")


@dataclass
class ClaimOutcome:
    """What a check found."""

    verdict: str
    evidence: dict[str, Any]
    corrected_statement: str | None = None
    size_note: str | None = None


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


def _json(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return _json(value.tolist())
    if isinstance(value, np.generic):
        return _json(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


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
    from validation.strategies import complete_bipartite_adjacency, cycle_adjacency, path_adjacency, star_adjacency, two_node_adjacency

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


@_claim(
    "eta-epsilon-choice",
    "Sec. V-B, Figs. 7-8",
    "k* drops as eta grows while L_max decreases slightly up to eta = 0.3 and grows beyond; with eta = 0.3, k* drops "
    "and L_max grows with epsilon: eta* = 0.3 and epsilon* = 1 balance both.",
    "Run the Fig. 7 and Fig. 8 sweeps at a small size and compare the shapes of the mean curves.",
)
def _eta_epsilon(seed: int) -> ClaimOutcome:
    from validation.experiments.trials import gco_epsilon_trial, gco_eta_trial

    etas = [round(0.1 * i, 1) for i in range(11)]
    epsilons = [0.25, 0.5, 0.75, 1.0, 1.25, 1.5]
    eta_rows, epsilon_rows = [], []
    for k in (10, 50, 100, 150):
        for rep in range(2):
            base = {"n_uavs": 200, "swarm_seed": 0, "destroyed": k}
            eta_rows.append(gco_eta_trial({**base, "eta_values": etas, "epsilon": 1.0}, seed * 1000 + rep))
            epsilon_rows.append(gco_epsilon_trial({**base, "epsilon_values": epsilons, "eta": 0.3}, seed * 1000 + rep))

    def mean(rows, key, count):
        values = []
        for i in range(count):
            column = [r[key][i] for r in rows if r[key][i] is not None]
            values.append(float(np.mean(column)) if column else None)
        return values

    l_max_eta = mean(eta_rows, "L_max_m", len(etas))
    k_eta = mean(eta_rows, "k_star", len(etas))
    best_eta = etas[int(np.nanargmin([v if v is not None else np.nan for v in l_max_eta]))]
    k_eps = mean(epsilon_rows, "k_star", len(epsilons))
    l_eps = mean(epsilon_rows, "L_max_m", len(epsilons))
    eta_shape = 0.2 <= best_eta <= 0.4
    return ClaimOutcome(
        "holds" if eta_shape else "not reproducible",
        {
            "eta_values": etas,
            "mean_L_max_vs_eta_m": l_max_eta,
            "mean_k_star_vs_eta": k_eta,
            "eta_minimising_mean_L_max": best_eta,
            "epsilon_values": epsilons,
            "mean_k_star_vs_epsilon": k_eps,
            "mean_L_max_vs_epsilon_m": l_eps,
        },
        None
        if eta_shape
        else f"On our swarm the mean L_max is smallest at eta = {best_eta}, not near 0.3; with a nearly complete "
        "VRG (eta = 0.3) one GCO step already gathers the swarm (k* = 1) and L_max grows with epsilon, as the paper says.",
        size_note="4 destroyed counts x 2 seeds on the seed-0 200-UAV swarm (the paper: 100 each).",
    )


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


# --------------------------------------------------------------------------- experiments


def _one_off_campaign(seed: int, counts: list[int], reps: int, methods: dict[str, dict]) -> list[dict[str, Any]]:
    from validation.experiments.trials import one_off_trial

    rows = []
    for method, options in methods.items():
        for k in counts:
            for rep in range(reps):
                rows.append(one_off_trial({"n_uavs": 200, "swarm_seed": 0, "method": method, "options": options, "destroyed": k}, seed * 1000 + rep))
    return rows


_SMALL_METHODS = {"crmgc": {}, "gcn2017": {"episodes": 50}, "hero": {}, "sidr": {}, "csds": {}, "cen": {}}
_SMALL_COUNTS = [10, 100, 190]


def _mean_js(rows: list[dict[str, Any]]) -> dict[str, dict[int, float]]:
    table: dict[str, dict[int, list[float]]] = {}
    for row in rows:
        steps = row["steps_to_connect"] if row["steps_to_connect"] is not None else 450
        table.setdefault(row["method"], {}).setdefault(row["destroyed"], []).append(steps)
    return {m: {k: float(np.mean(v)) for k, v in by_k.items()} for m, by_k in table.items()}


_CACHE: dict[str, Any] = {}


def _small_one_off(seed: int) -> list[dict[str, Any]]:
    key = f"one-off-{seed}"
    if key not in _CACHE:
        _CACHE[key] = _one_off_campaign(seed, _SMALL_COUNTS, 2, _SMALL_METHODS)
    return _CACHE[key]


@_claim(
    "fig11-crmgc-fastest",
    "Sec. V-D, Fig. 11",
    "CR-MGC's average self-healing time J_s is smaller than that of every other algorithm at every number of "
    "destroyed UAVs.",
    "Simulate the six algorithms on seeded one-off UEDs and compare the mean steps to reconnect.",
)
def _fig11(seed: int) -> ClaimOutcome:
    rows = _small_one_off(seed)
    means = _mean_js(rows)
    lowest = {k: min(means, key=lambda m: means[m][k]) for k in _SMALL_COUNTS}
    holds = all(lowest[k] == "crmgc" for k in _SMALL_COUNTS)
    return ClaimOutcome(
        "holds" if holds else "fails",
        {"mean_steps_to_connect": means, "lowest_method_per_count": lowest},
        None if holds else "CR-MGC is not the fastest at every destroyed count at this size; see the means.",
        size_note="Destroyed 10, 100, 190 x 2 seeds on the seed-0 swarm; CR-MGC paper preset without meta parameters, "
        "GCN-2017 with 50 on-line steps (the comparison code: 1000). Not-healed runs count as 450 steps.",
    )


@_claim(
    "fig17-online-time",
    "Sec. V-F, Fig. 17",
    "CR-MGC's on-line time per step is of the same magnitude as HERO, CEN and SIDR and much smaller than CSDS and GCN-2017.",
    "Measure each method's decision time per disconnected step and CR-MGC's planning time in the small one-off campaign.",
)
def _fig17(seed: int) -> ClaimOutcome:
    rows = _small_one_off(seed)
    per_method: dict[str, list[float]] = {}
    first: dict[str, list[float]] = {}
    for row in rows:
        per_method.setdefault(row["method"], []).append(row["online_time_per_step_s"])
        first.setdefault(row["method"], []).append(row["first_decision_time_s"])
    mean_step = {m: float(np.mean(v)) for m, v in per_method.items()}
    mean_first = {m: float(np.mean(v)) for m, v in first.items()}
    magnitude = {m: math.floor(math.log10(v)) if v > 0 else None for m, v in mean_first.items()}
    same_as_light = all(abs((magnitude["crmgc"] or 0) - (magnitude[m] or 0)) <= 1 for m in ("hero", "cen", "sidr"))
    below_heavy = all(mean_first["crmgc"] < mean_first[m] for m in ("csds", "gcn2017"))
    return ClaimOutcome(
        "holds" if same_as_light and below_heavy else "fails",
        {"mean_time_per_step_s": mean_step, "mean_first_decision_time_s": mean_first},
        None if same_as_light and below_heavy else "CR-MGC plans once (tens to hundreds of ms of GCN training) while "
        "CEN, HERO and SIDR decide in microseconds per step; see the measured times.",
        size_note="Same small one-off campaign as fig11-crmgc-fastest, this machine (2 CPU cores).",
    )


@_claim(
    "fig10-meta-initialisation",
    "Sec. V-C, Fig. 10",
    "On-line training from meta parameters starts lower (about 570 versus 700 pre-trained and 900 random) and ends "
    "lower than from pre-trained or random parameters.",
    "Meta-train and pre-train for the instance's n at a small size and record the on-line loss for M = 50.",
)
def _fig10(seed: int) -> ClaimOutcome:
    from validation.experiments.trials import online_curves_trial

    record = online_curves_trial({"n_uavs": 200, "swarm_seed": 0, "destroyed": 150, "preset": "paper", "meta_episodes": 20, "online_episodes": 50}, seed)
    summary = {label: {"first": record[label][0], "last": record[label][-1], "min": min(record[label])} for label in ("meta", "pretrained", "random") if label in record}
    holds = all(summary["meta"]["min"] <= summary[l]["min"] for l in summary) and summary["meta"]["first"] <= min(s["first"] for s in summary.values())
    return ClaimOutcome(
        "holds" if holds else "not reproducible",
        {"n_remaining": record["n_remaining"], "curves": summary},
        size_note="One instance (150 destroyed), 20 meta/pre-training episodes (the paper: U0 = 400), M = 50.",
    )


@_claim(
    "fig9-meta-loss",
    "Sec. V-C, Fig. 9",
    "The meta-learning loss starts from about 1000 and drops steadily to about 500.",
    "Meta-train one mGCN at a small size and compare the first and last tenth of the loss curve.",
)
def _fig9(seed: int) -> ClaimOutcome:
    from validation.experiments.trials import meta_training_trial

    record = meta_training_trial({"preset": "paper", "n": 100, "episodes": 40}, seed)
    losses = np.asarray(record["query_loss"], dtype=float)
    tenth = max(len(losses) // 10, 1)
    first, last = float(losses[:tenth].mean()), float(losses[-tenth:].mean())
    reproduced = last < first and last <= 0.6 * first
    return ClaimOutcome(
        "holds" if reproduced else "not reproducible",
        {"n": 100, "episodes": len(losses), "first_tenth_mean": first, "last_tenth_mean": last,
         "decreasing": bool(last < first)},
        None if reproduced else "At this size the meta-learning loss decreases only from "
        f"{first:.0f} to {last:.0f}; the paper's drop from about 1000 to 500 is not reproduced.",
        size_note="One mGCN (n = 100), 40 episodes (the paper: 199 mGCNs, U0 = 400).",
    )


@_claim(
    "jc-ratio-98",
    "Sec. V-E, Figs. 15-16",
    "J_c with CR-MGCM (monitoring) over J_c^G with CR-MGCM_glob (global information) is 0.311 / 0.317 = 98.11%.",
    "Run CR-MGCM and CR-MGCM_glob on general UED 1 (seed 0) and compare J_c.",
)
def _jc_ratio(seed: int) -> ClaimOutcome:
    from validation.experiments.trials import general_ued_trial

    base = {"n_uavs": 200, "swarm_seed": 0, "scenario": "general-01"}
    ratios = {}
    values = {}
    for variant, monitoring in (("paper", None), ("published", {"ghost_relays": True})):
        options = {"variant": variant, "episodes": 20}
        monitored = general_ued_trial({**base, "method": "crmgcm", "options": options, "information": "monitoring", "monitoring_options": monitoring}, seed)
        global_ = general_ued_trial({**base, "method": "crmgcm-glob", "options": options, "information": "global"}, seed)
        values[variant] = {"J_c_crmgcm": monitored["J_c"], "J_c_G_crmgcm_glob": global_["J_c"]}
        ratios[variant] = monitored["J_c"] / global_["J_c"] if global_["J_c"] > 0 else None
    paper_ratio = 0.311 / 0.317
    close = {variant: ratio is not None and abs(ratio - paper_ratio) <= 0.05 for variant, ratio in ratios.items()}
    verdict = "holds" if close["paper"] else ("holds with correction" if close["published"] else "not reproducible")
    return ClaimOutcome(
        verdict,
        {"values": values, "ratio": ratios, "paper_ratio": paper_ratio},
        None if verdict == "holds" else "With Algorithm 3 as printed (each UAV stops when its own, possibly stale, view is "
        "connected; no ghost relays) CR-MGCM falls well short of CR-MGCM_glob: stale positions of other clusters make "
        "views look connected while the swarm is split. The published comparison's mechanism (destroyed UAVs still "
        "relay broadcasts, an oracle stop on true positions) makes information nearly global, which is what brings "
        "the ratio close to 1.",
        size_note="One scenario (general-01), seed 0, CR-MGC with 20 on-line episodes and no meta parameters "
        "(the paper: ten scenarios, trained meta parameters).",
    )


@_claim(
    "crmgc-minimises-js",
    "Sec. III-B (P1 and P1-dagger), Sec. V-D",
    "CR-MGC's output approximates the solution of P1, i.e. it minimises the largest displacement J_s.",
    "Compare CR-MGC's J_s with the certified optimum of the exact MISOCP (SCIP) and the best lower bound on "
    "seeded small instances.",
)
def _crmgc_minimises(seed: int) -> ClaimOutcome:
    from validation.gaps import gap_rows

    planners = {"crmgc": {}, "gco": {}, "cen": {}, "mst-socp": {}, "misocp": {"time_limit": 30.0}}
    instances = []
    for k, trial_seed, remaining in _destroyed_instances([188, 190], 2, seed):
        rows = {row["planner"]: row for row in gap_rows(remaining, planners, seed=trial_seed)}
        instances.append({
            "destroyed": k, "seed": trial_seed, "n_remaining": int(remaining.shape[0]),
            "crmgc_J_s_m": rows["crmgc"]["J_s_m"], "crmgc_connected": rows["crmgc"]["connected"],
            "misocp_J_s_m": rows["misocp"]["J_s_m"], "misocp_status": rows["misocp"]["status"],
            "lower_bound_m": rows["crmgc"]["lower_bound"], "crmgc_gap_to_best": rows["crmgc"]["gap_to_best"],
            "crmgc_ratio_to_bound": rows["crmgc"]["ratio_to_bound"],
        })
    optimal = [i for i in instances if i["misocp_status"] == "optimal" and i["crmgc_J_s_m"] is not None]
    worse = [i for i in optimal if i["crmgc_J_s_m"] > i["misocp_J_s_m"] * (1 + 1e-3) + 1e-6]
    if not optimal:
        verdict = "not checkable"
    else:
        verdict = "fails" if worse else "holds"
    return ClaimOutcome(
        verdict,
        {"instances": instances},
        None if verdict != "fails" else "CR-MGC returns a connected plan but not a minimiser of J_s: its largest "
        "displacement exceeds the certified optimum on the instances listed.",
        size_note="4 seeded UEDs leaving 10-12 UAVs (188 and 190 destroyed), MISOCP time limit 30 s.",
    )


@_claim(
    "fig6-vrg-connects-at-c1",
    "Sec. V-A, Fig. 6",
    "With d_v = 120 + c (d_min - 120) the VRG has more than one cluster for c < 1 and forms a CCN at c = 1.",
    "Count the VRG's clusters on a grid of c for seeded UEDs.",
)
def _fig6(seed: int) -> ClaimOutcome:
    from validation.experiments.trials import virtual_clusters_trial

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
    """Run one check; the record says ``status`` ok or crashed (with the traceback)."""
    claim = CLAIMS[claim_id]
    start = time.perf_counter()
    record: dict[str, Any] = {"id": claim.id, "source": claim.source, "statement": claim.statement, "check": claim.check}
    try:
        outcome = claim.function(seed)
        if outcome.verdict not in VERDICTS:
            raise ValueError(f"check {claim.id} returned the unknown verdict {outcome.verdict!r}")
        record.update(
            status="ok",
            verdict=outcome.verdict,
            evidence=_json(outcome.evidence),
            corrected_statement=outcome.corrected_statement,
            size_note=outcome.size_note,
        )
    except Exception as exc:  # recorded, and makes `usnet-opt verify` exit non-zero
        record.update(status="crashed", verdict=None, evidence={}, error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc())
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


def claim_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Campaign trial function: one ledger entry (experiment "claims")."""
    record = run_claim(parameters["id"], seed=seed)
    if record["status"] != "ok":
        raise RuntimeError(f"claim check {parameters['id']} crashed: {record.get('error')}\n{record.get('traceback', '')}")
    return record
