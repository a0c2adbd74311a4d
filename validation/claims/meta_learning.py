"""Checks of meta-learning (Sec. V-C): the meta-learning loss (Fig. 9) and on-line training from
meta, pre-trained and random parameters (Fig. 10)."""

from __future__ import annotations

from typing import Any

from validation.claims.ledger import ClaimOutcome, register_claim
from validation.claims.settings import (
    SETTING_LABELS,
    SETTING_PRESETS,
    same_but,
    setting_facts,
    settings_outcome,
    shipped_meta_state,
    shipped_store_facts,
)
from validation.claims.shared import destroyed_instances
# The trend is the fig9 experiment's reading of its records, shared with the report's Fig. 9.
from validation.experiments.meta_learning import LossTrend, loss_trend

__all__ = ["LossTrend", "loss_trend"]

#: Meta / pre-training episodes of Fig. 10's in-check parameters, and its on-line episodes M.
_FIG10_TRAINING_EPISODES = 50
_FIG10_M = 50


@register_claim(
    "fig10-meta-initialisation",
    "Sec. V-C, Fig. 10",
    "On-line training from meta parameters starts lower (about 570 versus 700 pre-trained and 900 random) and ends "
    "lower than from pre-trained or random parameters.",
    "For the instance's n, take meta parameters (shipped, or meta-trained here) and pre-trained ones under the "
    "paper's settings and the authors' code's, and record the on-line loss for M = 50 from meta, pre-trained and "
    "random parameters.",
    quick=False,
)
def _fig10(seed: int) -> ClaimOutcome:
    from usnet_opt.gcn.meta import meta_train, online_curves, pretrain
    from usnet_opt.gcn.presets import gcn_settings

    _, trial_seed, remaining = destroyed_instances([150], 1, seed)[0]
    n = int(remaining.shape[0])
    blocks, by_setting = {}, {}
    for setting in ("paper", "reference-code"):
        settings = gcn_settings(SETTING_PRESETS[setting])
        meta_state = shipped_meta_state(n) if setting == "paper" else None
        shipped_facts: dict[str, Any] = {}
        if meta_state is not None:
            source = "the shipped meta initialisation (CRMGC(meta_store='shipped'))"
            shipped_facts = shipped_store_facts()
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
            "setting": {**setting_facts(setting), "meta_parameters": source, **shipped_facts,
                        "pretraining_episodes": pre_episodes},
            "curves": summary,
            "meta_starts_lowest": starts_lowest,
            "meta_ends_lowest": ends_lowest,
            # A flat curve means on-line training cannot move the output (e.g. a saturated tanh
            # sending every UAV to a corner of the box), whatever the initial loss.
            "flat_curves": [label for label in summary if max(curves[label]) - min(curves[label]) < 1e-6],
        }
    fair_is_paper = same_but(gcn_settings("fair"), gcn_settings("paper"), "episodes")
    verdict, corrected = settings_outcome(
        by_setting,
        "From meta parameters the on-line loss " + "; ".join(
            f"{'starts' if b['meta_starts_lowest'] else 'does not start'} lowest and "
            f"{'ends' if b['meta_ends_lowest'] else 'does not end'} lowest under {SETTING_LABELS[s]} (meta "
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


#: The claim's size: one mGCN of n = 100 UAVs meta-trained for 40 episodes per setting (the tests
#: run the same check at a smaller size).
FIG9_SIZE = (100, 40)


@register_claim(
    "fig9-meta-loss",
    "Sec. V-C, Fig. 9",
    "The meta-learning loss starts from about 1000 and drops steadily to about 500.",
    "Meta-train one mGCN at a small size under the paper's meta update and the authors' code's, and compare the "
    "first and last tenth of the loss curve.",
)
def _fig9(seed: int) -> ClaimOutcome:
    from usnet_opt.gcn.presets import gcn_settings
    from validation.experiments.meta_learning import meta_training_trial

    n, episodes = FIG9_SIZE
    blocks, by_setting = {}, {}
    for setting in ("paper", "reference-code"):
        record = meta_training_trial({"preset": SETTING_PRESETS[setting], "n": n, "episodes": episodes}, seed)
        trend = loss_trend(record["query_loss"])
        reproduced = trend.decreasing and trend.ratio <= 0.6
        by_setting[setting] = "holds" if reproduced else "not reproducible"
        blocks[setting] = {"setting": setting_facts(setting), "episodes": trend.episodes, "first_tenth_mean": trend.first,
                           "last_tenth_mean": trend.last, "decreasing": trend.decreasing, "time_s": record["time_s"]}
    # The fair preset changes only the on-line M, so its meta-training is the paper's.
    fair_is_paper = same_but(gcn_settings("fair"), gcn_settings("paper"), "episodes")
    detail = "At this size the meta-learning loss falls only " + "; ".join(
        f"from {b['first_tenth_mean']:.0f} to {b['last_tenth_mean']:.0f} ({SETTING_LABELS[s]})" for s, b in blocks.items()
    ) + "; the paper's drop from about 1000 to 500 is not reproduced."
    verdict, corrected = settings_outcome(by_setting, detail)
    return ClaimOutcome(
        verdict,
        {"n": n, "settings": blocks, "fair": "same meta-training as paper (not run)" if fair_is_paper else "not run"},
        corrected,
        size_note=f"One mGCN (n = {n}), {episodes} episodes (the paper: 199 mGCNs, U0 = 400) per setting.",
        verdict_by_setting=by_setting,
    )
