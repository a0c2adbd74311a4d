"""The settings of CR-MGC under which every claim about CR-MGC or CR-MGCM is judged.

Claims about CR-MGC or CR-MGCM are checked under several settings of the network: the paper's
(preset ``paper`` with meta parameters: the shipped store when ``CRMGC(meta_store="shipped")``
accepts it, otherwise meta parameters trained inside the check, and the evidence says which),
the authors' code's (preset ``reference-code``) and, where cheap, the toolkit's fair default
(preset ``fair``). Their evidence holds one block per setting, their record a
``verdict_by_setting``, and the overall verdict follows the fairness rule: a claim that CR-MGC
fails must fail with CR-MGC at its best, i.e. under every setting
(:func:`validation.claim_helpers.verdict_over_settings`).
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "SETTING_PRESETS",
    "SETTING_LABELS",
    "CAMPAIGN_SETTINGS",
    "setting_facts",
    "shipped_meta_state",
    "shipped_store_facts",
    "crmgc_options",
    "settings_outcome",
    "same_but",
]

#: Every claim about CR-MGC or CR-MGCM is checked under these settings (issue 16's fairness rule:
#: a verdict that a method fails must hold with the method at its best, so the claim fails only
#: if it fails under each; validation.claim_helpers.verdict_over_settings). "paper": the paper's
#: printed settings (preset ``paper``, M = 50) WITH meta parameters Gamma*_n, as the paper runs
#: CR-MGC; "reference-code": the authors' code (preset ``reference-code``), randomly initialised
#: like their code run without its meta parameters; "fair": the toolkit's default (preset
#: ``fair``), reported beside them where it is cheap.
SETTING_PRESETS = {"paper": "paper", "reference-code": "reference-code", "fair": "fair"}
SETTING_LABELS = {
    "paper": "the paper's settings (preset paper with meta parameters)",
    "reference-code": "the authors' code (preset reference-code)",
    "fair": "the toolkit's fair default (preset fair)",
}
#: The settings of the small one-off campaign and of the optimality check: all three.
CAMPAIGN_SETTINGS = ("paper", "reference-code", "fair")


def setting_facts(setting: str) -> dict[str, Any]:
    """The knobs that tell the settings apart (usnet_opt.gcn.presets)."""
    from usnet_opt.gcn.presets import gcn_settings

    s = gcn_settings(SETTING_PRESETS[setting])
    return {
        "preset": s.name, "eta": s.eta, "epsilon": s.epsilon, "eta_reading": s.eta_reading, "width": s.width,
        "layers": s.layers, "optimizer": s.optimizer, "learning_rate": s.learning_rate,
        "online_episodes_M": s.episodes, "early_stop": s.early_stop, "meta_update": s.meta_update,
        "meta_episodes_U0": s.meta_episodes,
    }


def shipped_meta_state(n: int) -> dict[str, Any] | None:
    """Gamma*_n of the meta initialisation shipped with the package, for preset ``paper`` (None
    for an n it does not cover)."""
    from usnet_opt.methods.crmgc import CRMGC

    state, how = CRMGC(preset="paper", meta_store="shipped").initial_state(n)
    return state if how == "meta" else None


def shipped_store_facts() -> dict[str, Any]:
    """What the shipped store's manifest says it is (preset, mode, width, seed, command)."""
    from usnet_opt.gcn.store import MetaStore, shipped_store_path

    manifest = MetaStore.open(shipped_store_path()).manifest
    return {f"shipped_store_{key}": manifest.get(key) for key in ("preset", "mode", "width", "seed", "command")}


def crmgc_options(setting: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """(CR-MGC constructor options, facts about the setting) for ``setting``; the paper's setting
    takes its meta parameters from the shipped store."""
    facts = setting_facts(setting)
    options: dict[str, Any] = {"preset": SETTING_PRESETS[setting]}
    if setting == "paper":
        meta_facts = {"meta_parameters": "the shipped meta initialisation (CRMGC(meta_store='shipped'))",
                      **shipped_store_facts()}
        return {**options, "meta_store": "shipped"}, {**facts, **meta_facts}
    return options, {**facts, "meta_parameters": None, "initialisation": "random (seeded)"}


def settings_outcome(by_setting: dict[str, str], detail: str | None) -> tuple[str, str | None]:
    """Overall verdict by the fairness rule and a corrected statement naming where the claim holds."""
    from validation.claim_helpers import settings_sentence, verdict_over_settings

    verdict = verdict_over_settings(by_setting)
    if verdict == "holds":
        return verdict, None
    sentence = settings_sentence(by_setting, SETTING_LABELS)
    return verdict, f"{sentence} {detail}" if detail else sentence


def same_but(a, b, *fields: str) -> bool:
    """Whether two GCNSettings differ at most in ``fields`` (and their names)."""
    return a.with_changes(name=b.name, **{f: getattr(b, f) for f in fields}) == b
