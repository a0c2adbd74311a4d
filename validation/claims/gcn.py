"""Checks of CR-MGC's network (Sec. III-B, Algorithm 2): the loss's cluster term and whether one
network (one meta initialisation) can serve every number n of remaining UAVs."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from validation.claims.ledger import ClaimOutcome, register_claim
from validation.claims.settings import shipped_meta_state, shipped_store_facts
from validation.claims.shared import destroyed_instances

__all__: list[str] = []

#: The claim's size: the destroyed counts of the seeded one-off UEDs of the seed-0 swarm (one each;
#: every one of them has a split on-line iterate), and the perturbations per network (the tests run
#: the same check at a smaller size).
CLUSTER_TERM_COUNTS = [50, 100, 150]
CLUSTER_TERM_TRIALS = 20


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
        "J_s_m": full.max_displacement,
        "parameter_tensors": len(parameters),
        "tensors_with_nonzero_cluster_term_gradient": nonzero,
        "tensors_with_no_cluster_term_gradient_path": sum(int(g is None) for g in cluster_grads),
        "largest_abs_cluster_term_gradient": largest,
        "displacement_term_gradient_norm": displacement_norm,
        "perturbation_trials": trials,
        "trials_with_C_Q_unchanged": unchanged,
        "mean_abs_change_of_max_displacement_m": float(np.mean(moved)),
    }


@register_claim(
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
    trials, scale, partly = CLUSTER_TERM_TRIALS, 1e-3, 20
    cases = []
    for k, trial_seed, remaining in destroyed_instances(CLUSTER_TERM_COUNTS, 1, seed):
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
        size_note=f"{len(CLUSTER_TERM_COUNTS)} seeded one-off UEDs ({', '.join(map(str, CLUSTER_TERM_COUNTS))} destroyed) "
        f"of the seed-0 swarm; fair preset (width "
        f"{settings.width}); networks: fresh, after {partly} on-line episodes, and the first split on-line iterate "
        f"(of M = {settings.episodes}) where one occurs; {trials} perturbations each.",
    )


#: The n of a shared initialisation trained inside a check (drawn from 2..200 per episode).
_SHARED_N = list(range(2, 201))
#: Budget of the shared-versus-per-n comparison: the same number of meta episodes for the shared
#: initialisation as for each per-n network (so the shared one gets 1/len(n values) of the compute).
_SHARING_META_EPISODES = 100
#: The shared initialisation passes when its mean J_s is at most this much above the per-n one's.
_SHARING_TOLERANCE = 0.05
#: Seeded one-off UEDs of the comparison: destroyed counts x repetitions (n = 200 - count).
_SHARING_COUNTS = [10, 50, 100, 150, 190]
_SHARING_REPS = 2


@register_claim(
    "one-network-for-every-n",
    "Sec. III-B ('we build N - 1 GCNs ... The n-th mGCN specifically deals with the case where the number of RUAVs "
    "is n'), Algorithm 2, Sec. V-C (199 mGCNs)",
    "The paper builds one mGCN per number n of remaining UAVs (N - 1 = 199 for 200 UAVs), but the GCN's parameters "
    "do not depend on n, so one network (one meta initialisation) can serve every n.",
    "Compare the parameter shapes of networks meta-trained for several n; apply one network to inputs of every n "
    "tested; meta-train one shared initialisation (n drawn from 2..200 per episode) and per-n initialisations with "
    "the same number of episodes each, train on-line from each on seeded one-off UEDs and compare J_s (the largest "
    "displacement of the GCN output).",
    quick=False,
)
def _one_network(seed: int) -> ClaimOutcome:
    from usnet_opt.gcn.presets import gcn_settings

    settings = gcn_settings("paper")
    instances = destroyed_instances(_SHARING_COUNTS, _SHARING_REPS, seed)
    ns = sorted({int(r.shape[0]) for _, _, r in instances})
    starts = _sharing_starts(ns, settings, seed)
    shapes = _parameter_shape_facts(starts, settings)
    cases = _sharing_cases(instances, starts, settings)
    comparison = _sharing_comparison(cases, starts.labels)
    evidence = {
        **shapes,
        "n_values_served_by_the_shared_network": ns,
        "shared_initialisation": starts.shared_source,
        **(shipped_store_facts() if starts.shipped_shared else {}),
        "shared_equal_budget_minus_per_n_over_per_n": comparison.pop("equal_budget_gap"),
        "cases": cases,
        **comparison,
        "tolerance": _SHARING_TOLERANCE,
        "storage": _storage_facts(settings),
    }
    verdict, corrected = _sharing_verdict(evidence, len(cases))
    return ClaimOutcome(
        verdict,
        evidence,
        corrected,
        size_note=f"Preset paper (width {settings.width}, M = {settings.episodes}); {_SHARING_META_EPISODES} meta "
        f"episodes for the shared initialisation and for each per-n one (the paper: U0 = 400); {len(instances)} seeded "
        f"one-off UEDs ({', '.join(map(str, _SHARING_COUNTS))} destroyed x {_SHARING_REPS}) of the seed-0 swarm; "
        f"shared side: {starts.shared_source}"
        + (f" (and the in-check one, {_SHARING_META_EPISODES} episodes, beside it)." if starts.shipped_shared else "."),
    )


@dataclass(frozen=True)
class _SharingStarts:
    """The initialisations compared by one-network-for-every-n."""

    #: The shared initialisation (the shipped one where its store hands every n the same tensors).
    shared: dict
    shared_source: str
    #: A shared initialisation meta-trained in the check with the budget of each per-n one.
    equal_budget: dict
    per_n: dict[int, dict]
    shipped_shared: bool

    @property
    def labels(self) -> list[str]:
        """The starts trained on-line on every instance ("random": no initialisation)."""
        return ["shared", "per_n", "random"] + (["shared_equal_budget"] if self.shipped_shared else [])


def _sharing_starts(ns: list[int], settings, seed: int) -> _SharingStarts:
    """Meta-train the shared (n from 2..200) and the per-n initialisations, same budget each."""
    from usnet_opt.gcn.meta import meta_train

    shipped = {n: shipped_meta_state(n) for n in ns}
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
    return _SharingStarts(shared_state, shared_source, equal_budget, per_n, shipped_shared)


def _parameter_shape_facts(starts: _SharingStarts, settings) -> dict[str, Any]:
    """Which networks have the parameter shapes of the preset (whatever their n)."""
    from usnet_opt.gcn.store import expected_shapes

    shapes = {f"n = {n}": {k: list(v.shape) for k, v in state.items()} for n, state in starts.per_n.items()}
    shapes["shared"] = {k: list(v.shape) for k, v in starts.shared.items()}
    reference = expected_shapes(width=settings.width, layers=settings.layers, bias=settings.bias)
    return {
        "parameter_shapes_identical_for_every_n": all(s == reference for s in shapes.values()),
        "parameter_shapes": reference,
        "networks_with_these_shapes": [label for label, s in shapes.items() if s == reference],
        "networks_with_other_shapes": {label: s for label, s in shapes.items() if s != reference},
    }


def _sharing_cases(instances, starts: _SharingStarts, settings) -> list[dict[str, Any]]:
    """One row per seeded UED: J_s, connectivity and output shape after on-line training from each start."""
    from usnet_opt.gcn.online import train_online

    cases = []
    for k, trial_seed, remaining in instances:
        initial = {"shared": starts.shared, "per_n": starts.per_n[int(remaining.shape[0])], "random": None,
                   "shared_equal_budget": starts.equal_budget}
        row: dict[str, Any] = {"destroyed": k, "seed": trial_seed, "n_remaining": int(remaining.shape[0])}
        for label in starts.labels:
            result = train_online(remaining, settings=settings, initial_state=initial[label], seed=trial_seed)
            row[f"{label}_J_s_m"] = result.max_displacement
            row[f"{label}_connected"] = result.connected
            row[f"{label}_output_shape"] = list(result.targets.shape)
        cases.append(row)
    return cases


def _sharing_comparison(cases: list[dict[str, Any]], labels: list[str]) -> dict[str, Any]:
    """Mean J_s over the cases every initialised start connects, connected counts and the gaps."""
    from validation.claim_helpers import relative_difference

    both = [c for c in cases if all(c[f"{label}_connected"] for label in labels if label != "random")]
    mean = {label: float(np.mean([c[f"{label}_J_s_m"] for c in both])) if both else None for label in labels}
    gap = relative_difference(mean["shared"], mean["per_n"]) if both else None
    equal_budget = "shared_equal_budget" in labels
    return {
        "equal_budget_gap": relative_difference(mean["shared_equal_budget"], mean["per_n"]) if equal_budget and both else gap,
        "mean_J_s_m_over_compared_cases": mean,
        "connected_outputs": {label: sum(int(c[f"{label}_connected"]) for c in cases) for label in labels},
        "cases_compared": len(both),
        "shared_minus_per_n_over_per_n": gap,
        "cases_shared_at_most_per_n": sum(int(c["shared_J_s_m"] <= c["per_n_J_s_m"]) for c in both),
    }


def _storage_facts(settings) -> dict[str, dict[str, float]]:
    """Parameters and float32 megabytes of 199 per-n networks against one, at the preset's and the reference width."""
    from usnet_opt.gcn.presets import REFERENCE_WIDTH
    from usnet_opt.gcn.store import expected_shapes

    def parameters(width: int) -> int:
        return int(sum(np.prod(s) for s in expected_shapes(width=width, layers=settings.layers, bias=settings.bias).values()))

    return {
        f"width {w}": {"parameters_per_network": parameters(w), "per_n_networks": 199,
                       "per_n_megabytes_float32": 199 * 4 * parameters(w) / 1e6, "shared_megabytes_float32": 4 * parameters(w) / 1e6}
        for w in (settings.width, REFERENCE_WIDTH)
    }


def _sharing_verdict(evidence: dict[str, Any], case_count: int) -> tuple[str, str | None]:
    """Fails on differing shapes; holds when the shared start is within the tolerance and connects as often."""
    gap, mean, connected = evidence["shared_minus_per_n_over_per_n"], evidence["mean_J_s_m_over_compared_cases"], evidence["connected_outputs"]
    if not evidence["parameter_shapes_identical_for_every_n"]:
        return "fails", "The parameter shapes differ between n; see parameter_shapes."
    if gap is not None and gap <= _SHARING_TOLERANCE and connected["shared"] >= connected["per_n"]:
        return "holds", None
    return "holds with correction", (
        "The network's parameters do not depend on n, so one network can serve every n, but at this budget the "
        f"shared initialisation is worse than per-n ones (mean J_s {mean['shared']} m against {mean['per_n']} m; "
        f"connected {connected['shared']} against {connected['per_n']} of {case_count}): per-n meta parameters "
        "buy quality, not feasibility."
    )
