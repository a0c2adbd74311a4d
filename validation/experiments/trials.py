"""Trial functions of the paper's experiments: ``function(parameters, seed) -> record``.

Each is a pure function of its JSON-ready ``parameters`` and ``seed`` (the campaign runner
stores the returned dict and reuses it on a re-run). The initial USNET is a seeded connected
swarm (``swarm_seed``, ``n_uavs``); the trial seed draws the destruction and seeds the method.
Imports of torch and the solvers happen inside the functions, so workers import only what a
trial needs.

A method runs under a *label* (``parameters["label"]``, the method's name by default; see
``validation.experiments.specs.METHOD_VARIANTS``), which every record carries beside the
registered ``method``. Trials of several methods (Fig. 12, the gap study) key them by label and
name the registered method of each label that is not one in ``parameters["method_names"]``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

__all__ = [
    "virtual_clusters_trial",
    "gco_eta_trial",
    "gco_epsilon_trial",
    "meta_training_trial",
    "online_curves_trial",
    "one_off_trial",
    "single_destruction_trial",
    "general_ued_trial",
    "optimality_gap_trial",
]


def _swarm(parameters: dict[str, Any]) -> np.ndarray:
    from usnet_opt.swarm import generate_connected_swarm

    return generate_connected_swarm(int(parameters.get("n_uavs", 200)), seed=int(parameters.get("swarm_seed", 0)))


def _remaining_after_one_off(parameters: dict[str, Any], seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from usnet_opt.sim.ued import destroy_breaking

    swarm = _swarm(parameters)
    destroyed = destroy_breaking(swarm, int(parameters["destroyed"]), seed=seed)
    keep = np.setdiff1d(np.arange(swarm.shape[0]), destroyed)
    return swarm, destroyed, swarm[keep]


def virtual_clusters_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Fig. 6: clusters of the VRG with d_v = 120 + c (d_min - 120), for each c of the grid."""
    from usnet_opt.graph import min_virtual_distance, number_of_clusters
    from usnet_opt.links import DistanceThreshold

    _, _, remaining = _remaining_after_one_off(parameters, seed)
    d_min = min_virtual_distance(remaining)
    link_range = float(parameters.get("link_range", 120.0))
    clusters = []
    for c in parameters["c_values"]:
        d_v = link_range + float(c) * (d_min - link_range)
        clusters.append(number_of_clusters(remaining, DistanceThreshold(max(d_v, 1e-9))))
    return {"c_values": list(parameters["c_values"]), "clusters": clusters, "d_min_m": d_min, "n_remaining": len(remaining)}


def _gco_sweep(remaining: np.ndarray, etas: list[float], epsilons: list[float], max_iterations: int, eta_reading: str) -> dict[str, Any]:
    from usnet_opt.hyperparameters import gco_sweep

    results = gco_sweep(remaining, etas, epsilons, max_iterations=max_iterations, eta_reading=eta_reading)
    return {
        "k_star": [r.k_star for r in results],
        "L_max_m": [r.L_max for r in results],
        "reason": [r.reason for r in results],
        "eta_reading": eta_reading,
    }


def _eta_reading(parameters: dict[str, Any]) -> str:
    from usnet_opt.params import DEFAULT_ETA_READING

    return str(parameters.get("eta_reading", DEFAULT_ETA_READING))


def gco_eta_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Fig. 7: k* and L_max of the GCO versus eta at fixed epsilon (None where not converged), under
    the reading ``eta_reading`` of eq. (d_range) (default: the settled one)."""
    _, _, remaining = _remaining_after_one_off(parameters, seed)
    etas = [float(v) for v in parameters["eta_values"]]
    sweep = _gco_sweep(
        remaining, etas, [float(parameters.get("epsilon", 1.0))] * len(etas), int(parameters.get("max_iterations", 2000)),
        _eta_reading(parameters),
    )
    return {"eta_values": etas, **sweep, "n_remaining": len(remaining)}


def gco_epsilon_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Fig. 8: k* and L_max of the GCO versus epsilon at fixed eta."""
    _, _, remaining = _remaining_after_one_off(parameters, seed)
    epsilons = [float(v) for v in parameters["epsilon_values"]]
    sweep = _gco_sweep(
        remaining, [float(parameters.get("eta", 0.3))] * len(epsilons), epsilons, int(parameters.get("max_iterations", 2000)),
        _eta_reading(parameters),
    )
    return {"epsilon_values": epsilons, **sweep, "n_remaining": len(remaining)}


def _label(parameters: dict[str, Any]) -> str:
    return str(parameters.get("label", parameters.get("method", "crmgc")))


def meta_training_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Fig. 9: support and query loss per meta episode for the n-th mGCN."""
    from usnet_opt.gcn.meta import meta_train
    from usnet_opt.gcn.presets import gcn_settings

    settings = gcn_settings(parameters.get("preset", "fair"), **parameters.get("gcn", {}))
    result = meta_train(int(parameters["n"]), settings=settings, seed=seed, episodes=int(parameters["episodes"]))
    return {
        "label": _label(parameters),
        "preset": settings.name,
        "meta_update": settings.meta_update,
        "n": int(parameters["n"]),
        "support_loss": [float(v) for v in result.support_losses],
        "query_loss": [float(v) for v in result.query_losses],
        "time_s": float(result.time_s),
    }


def online_curves_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Fig. 10: on-line loss per episode from meta, pre-trained and random parameters.

    Pre-trained parameters are trained inside the trial for the instance's n (seeded, for
    ``meta_episodes``). Meta parameters come from the store ``parameters["meta_store"]`` when
    given (e.g. ``"shipped"``, the package's; an n the store lacks leaves the meta curve out and
    ``meta_source`` says so), else they are meta-trained inside the trial the same way, so the
    trial is reproducible. ``online_episodes`` is M (the preset's M, with its early stop, when
    absent).
    """
    from usnet_opt.gcn.meta import meta_train, online_curves, pretrain
    from usnet_opt.gcn.presets import gcn_settings

    settings = gcn_settings(parameters.get("preset", "fair"), **parameters.get("gcn", {}))
    _, _, remaining = _remaining_after_one_off(parameters, seed)
    n = remaining.shape[0]
    episodes = int(parameters["meta_episodes"])
    store = parameters.get("meta_store")
    if store is not None:
        from usnet_opt.methods.crmgc import CRMGC

        meta_state, how = CRMGC(preset=parameters.get("preset", "fair"), meta_store=store,
                                **parameters.get("gcn", {})).initial_state(n)
        meta_source = f"store {store}" if how == "meta" else f"store {store} (no parameters for n = {n})"
    else:
        meta_state = meta_train(n, settings=settings, seed=seed, episodes=episodes).state
        meta_source = f"meta-trained in the trial ({episodes} episodes)"
    pre = pretrain(n, settings=settings, seed=seed, episodes=episodes)
    online = parameters.get("online_episodes")
    curves = online_curves(
        remaining,
        meta_state=meta_state,
        pretrained_state=getattr(pre, "state", pre),
        settings=settings,
        seed=seed,
        episodes=None if online is None else int(online),
    )
    return {"label": _label(parameters), "preset": settings.name, "meta_source": meta_source,
            "pretrain_episodes": episodes, "n_remaining": n, **curves}


def _method(parameters: dict[str, Any]):
    from usnet_opt.methods.registry import get_method

    return get_method(parameters["method"], **parameters.get("options", {}))


def one_off_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Fig. 11 and Fig. 17: one method after one seeded one-off UED that breaks the CCN."""
    from usnet_opt.sim.simulator import simulate

    swarm, destroyed, _ = _remaining_after_one_off(parameters, seed)
    result = simulate(swarm, _method(parameters), destroyed=destroyed, seed=seed, horizon=int(parameters.get("horizon", 450)))
    plans = result.method_info.get("plans", [])
    first_plan = plans[0] if plans else {}
    return {
        "method": parameters["method"],
        "label": _label(parameters),
        "preset": first_plan.get("preset"),
        "initialisation": first_plan.get("initialisation"),
        "destroyed": int(parameters["destroyed"]),
        "healed": bool(result.healed),
        "steps_to_connect": result.steps_to_connect,
        "J_s_script": result.script_js,
        "max_displacement_m": result.max_displacement,
        "plan_connected": first_plan.get("connected"),
        "plan_max_displacement_m": first_plan.get("max_displacement_m"),
        "fallback_used": first_plan.get("fallback_used"),
        "gcn_connected": first_plan.get("gcn_connected"),
        "plan_time_s": first_plan.get("wall_time_s"),
        "online_time_per_step_s": result.online_time_per_step_s,
        "first_decision_time_s": float(result.decision_time_s[0]) if result.decision_time_s.size else 0.0,
        "wall_time_s": result.wall_time_s,
        "clusters_at_start": int(result.clusters_per_step[0]),
    }


def single_destruction_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Fig. 12: one destruction of ``destroyed`` UAVs: the clusters, the GCO iterates, the
    CR-MGC trajectories (straight lines from start to target) and clusters versus time of every
    method (``methods``: options by label; ``method_names``: the registered method of a label
    that is not one)."""
    from usnet_opt.gco import iterate_to_connected
    from usnet_opt.graph import cluster_labels
    from usnet_opt.methods.registry import get_method
    from usnet_opt.sim.simulator import simulate

    swarm, destroyed, remaining = _remaining_after_one_off(parameters, seed)
    count, labels = cluster_labels(remaining)
    gco = iterate_to_connected(remaining, eta=float(parameters.get("eta", 0.3)), epsilon=float(parameters.get("epsilon", 1.0)), record_trajectory=True)
    keep = min(gco.trajectory.shape[0], int(parameters.get("max_gco_frames", 6)))
    frames = np.unique(np.linspace(0, gco.trajectory.shape[0] - 1, keep).round().astype(int))
    traces: dict[str, Any] = {}
    targets = None
    names = parameters.get("method_names", {})
    for label, options in parameters["methods"].items():
        name = names.get(label, label)
        result = simulate(swarm, get_method(name, **options), destroyed=destroyed, seed=seed, horizon=int(parameters.get("horizon", 450)))
        plans = result.method_info.get("plans", [])
        traces[label] = {
            "method": name,
            "clusters": result.clusters_per_step.astype(int).tolist(),
            "steps_to_connect": result.steps_to_connect,
            "max_displacement_m": result.max_displacement,
            "initialisation": plans[0].get("initialisation") if plans else None,
        }
        if label == parameters.get("trajectory_method", "crmgc") and plans:
            targets = get_method(name, **options).plan(remaining, seed=seed).targets
    return {
        "remaining": remaining.round(3).tolist(),
        "labels": labels.tolist(),
        "clusters_at_start": int(count),
        "gco_frames": [int(f) for f in frames],
        "gco_positions": gco.trajectory[frames].round(3).tolist(),
        "gco_k_star": gco.k_star,
        "trajectory_method": parameters.get("trajectory_method", "crmgc"),
        "targets": None if targets is None else np.asarray(targets).round(3).tolist(),
        "traces": traces,
    }


def general_ued_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Figs. 13-16: one method under one general-UED scenario, with global information or the
    monitoring mechanism; J_c and the cluster trace."""
    from usnet_opt.sim.simulator import simulate
    from usnet_opt.sim.ued import scenario_by_name

    swarm = _swarm(parameters)
    scenario = scenario_by_name(parameters["scenario"])
    result = simulate(
        swarm,
        _method(parameters),
        scenario=scenario,
        seed=seed,
        information=parameters.get("information", "global"),
        monitoring_options=parameters.get("monitoring_options"),
    )
    return {
        "method": parameters["method"],
        "label": _label(parameters),
        "variant": parameters.get("options", {}).get("variant", "paper"),
        # CR-MGCM's planner preset (the method's own default when it names none); other methods have none.
        "preset": parameters.get("options", {}).get("preset", "fair") if parameters["method"].startswith("crmgcm") else None,
        "scenario": scenario.name,
        "information": result.information,
        "J_c": result.J_c,
        "steps_connected": result.steps_connected,
        "longest_disconnected_stretch": result.longest_disconnected_stretch,
        "clusters": result.clusters_per_step.astype(int).tolist(),
        "online_time_per_step_s": result.online_time_per_step_s,
        "wall_time_s": result.wall_time_s,
        "method_info": {k: v for k, v in result.method_info.items() if k != "plans"},
    }


def optimality_gap_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """The optimality-gap study: every planner (options by label, ``method_names`` for labels that
    are not a method's name) on one instance against the certified bound and the best known plan
    (see :mod:`validation.gaps`); each row's ``planner`` is the label."""
    from validation.gaps import gap_rows

    _, _, remaining = _remaining_after_one_off(parameters, seed)
    start = time.perf_counter()
    rows = gap_rows(remaining, parameters["planners"], seed=seed, method_names=parameters.get("method_names"))
    return {"n_remaining": int(remaining.shape[0]), "destroyed": int(parameters["destroyed"]), "rows": rows, "time_s": time.perf_counter() - start}
