"""Checks of the GCO's theory (Sec. III-A, Propositions 1 and 2, Appendices B and C): contraction,
the fixed point, the convergence range of epsilon and the existence of k*."""

from __future__ import annotations

import numpy as np

from validation.claims.ledger import ClaimOutcome, register_claim
from validation.claims.shared import destroyed_instances

__all__: list[str] = []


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
    """VRGs at the paper's eta* = 0.3 of seeded UEDs, under the settled reading of eq. (15)."""
    from usnet_opt.graph import virtual_graph

    return [
        virtual_graph(remaining, 0.3, eta_reading=eta_reading)  # type: ignore[arg-type]
        for _, _, remaining in destroyed_instances([50, 150], 2, seed)
    ]


@register_claim(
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
        "VRGs of real UEDs at eta* = 0.3 under the settled reading of eq. (15); only the nearly complete VRGs "
        "of the printed reading give a factor below 1 there. In the 2-norm the factor is below 1 on all of them.",
        size_note="6 adversarial graphs and 4 VRGs of seeded UEDs (50 and 150 destroyed), eta = 0.3 under both "
        "readings of eq. (15).",
    )


@register_claim(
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


@register_claim(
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
    for k, trial_seed, remaining in destroyed_instances([50, 150], 1, seed):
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


@register_claim(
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


@register_claim(
    "k-star-exists",
    "Sec. III-A (eq. (20))",
    "There must exist a k* at which X^{k*} makes the RUAV graph a CCN.",
    "Iterate the GCO to k* on seeded UEDs (eta = 0.3, epsilon = 1) and on the two-node counterexample.",
)
def _k_star(seed: int) -> ClaimOutcome:
    from validation.properties import check_k_star

    verdicts = [check_k_star(remaining) for _, _, remaining in destroyed_instances([10, 100, 190], 2, seed)]
    two_nodes = check_k_star(np.array([[0.0, 0, 0], [500.0, 0, 0]]), eta=0.3, epsilon=1.0, max_iterations=1000)
    return ClaimOutcome(
        "holds with correction" if all(v.holds for v in verdicts) and not two_nodes.holds else ("holds" if two_nodes.holds else "fails"),
        {"uav_instances_with_k_star": sum(v.holds for v in verdicts), "uav_instances": len(verdicts),
         "k_star": [v.details.get("k_star") for v in verdicts], "two_nodes_epsilon_1": two_nodes.to_dict()["details"]},
        "k* exists whenever the GCO converges (0 < epsilon < 2 ||A_v||_inf / lambda_max); with epsilon = 1 on two "
        "RUAVs farther apart than the link range they swap places forever and no k* exists.",
    )
