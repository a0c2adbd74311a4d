"""Fig. 10: the on-line loss from meta, pre-trained and random parameters.

One seeded one-off UED of 100 UAVs per instance, under the paper's settings (meta parameters from
the shipped store, M = 50) and the authors' code's (meta-trained in the trial, up to 1000
episodes with the code's early stop): quick 2 x 1 instance, paper 2 x 10.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from usnet_opt.campaign import Trial
from validation.experiments.base import Experiment, ExperimentRecord, ExperimentSpec, InstanceHashes
from validation.experiments.profiles import one_off_instance, sizes, swarm_parameters
from validation.experiments.variants import GCN_SETTING_LABELS, crmgc_label, gcn_setting

__all__ = ["EXPERIMENT", "Record", "SPECS", "build_trials", "online_curves_trial"]


@dataclass(frozen=True)
class Record(ExperimentRecord):
    """The three on-line curves of one instance.

    Attributes
    ----------
    label : str
        The CR-MGC label whose setting ran.
    preset : str
    meta_source : str
        Where the meta parameters came from ("store shipped", "meta-trained in the trial (30
        episodes)", or a store without parameters for this n).
    pretrain_episodes : int
        Episodes of the pre-training (and of a meta-training) inside the trial.
    n_remaining : int
    meta, pretrained, random : tuple of float or None
        The loss per on-line episode (episode 0 is the start) from each initialisation; None
        where there was no such start (a store without parameters for this n).
    episode : tuple of int
        The episode numbers.
    instance : InstanceHashes
        The hashes of the instance the trial built (:class:`~validation.experiments.base.InstanceHashes`),
        which the report's manifest reads instead of rebuilding it.
    """

    schema_name = "online_curves.Record"

    label: str
    preset: str
    meta_source: str
    pretrain_episodes: int
    n_remaining: int
    meta: tuple[float, ...] | None
    pretrained: tuple[float, ...] | None
    random: tuple[float, ...]
    episode: tuple[int, ...]
    instance: InstanceHashes | None = None


SPECS = (
    ExperimentSpec("fig10", "Fig. 10", "On-line loss from meta, pre-trained and random parameters (M = 50)",
                   "Meta parameters start near 570 (pre-trained 700, random 900) and end lowest.",
                   # Version 3: the paper's settings start from the shipped meta parameters; the
                   # authors' code's settings beside them. Version 4: a missing start is None.
                   # Version 5: the curves come from the fused trainer (issue 30; rounding only).
                   # Version 6: the record stores the hashes of its instance, which the report's manifest reads.
                   "validation.experiments.online_curves:online_curves_trial", Record, version="6"),
)


def build_trials(profile: str) -> list[Trial]:
    """The profile's instances under each GCN setting (the paper's, the authors' code's)."""
    chosen = sizes(profile)
    trials = []
    for label in GCN_SETTING_LABELS:
        preset, options = gcn_setting(label)
        parameters = {**swarm_parameters(), "label": label, "destroyed": 100, "preset": preset,
                      "meta_episodes": chosen.meta_episodes[preset]}
        if "meta_store" in options:
            # The paper's meta parameters: the shipped store (the pre-trained start is still
            # trained in the trial for meta_episodes).
            parameters["meta_store"] = options["meta_store"]
        if preset == "paper":
            parameters["online_episodes"] = 50  # M of Sec. V-C; the code's preset runs its own M and early stop
        trials.extend(SPECS[0].trial(parameters, rep) for rep in range(chosen.online_reps))
    return trials


def online_curves_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Fig. 10: on-line loss per episode from meta, pre-trained and random parameters.

    Pre-trained parameters are trained inside the trial for the instance's n (seeded, for
    ``meta_episodes``). Meta parameters come from the store ``parameters["meta_store"]`` when
    given (e.g. ``"shipped"``, the package's; an n the store lacks leaves the meta curve out and
    ``meta_source`` says so), else they are meta-trained inside the trial the same way, so the
    trial is reproducible. ``online_episodes`` is M (the preset's M, with its early stop, when
    absent).

    Parameters
    ----------
    parameters : dict
        ``n_uavs``, ``swarm_seed``, ``destroyed``, ``meta_episodes``, and optionally ``label``,
        ``preset`` ("fair"), ``gcn``, ``meta_store`` and ``online_episodes``.
    seed : int
        Draws the destruction and seeds the training.

    Returns
    -------
    dict
        A :class:`Record` as a dict.
    """
    from usnet_opt.gcn.meta import meta_train, online_curves, pretrain
    from usnet_opt.gcn.presets import gcn_settings

    settings = gcn_settings(parameters.get("preset", "fair"), **parameters.get("gcn", {}))
    swarm, lost, remaining = one_off_instance(parameters, seed)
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

    def curve(name: str) -> tuple[float, ...] | None:
        return None if curves.get(name) is None else tuple(float(v) for v in curves[name])

    return Record(
        instance=InstanceHashes.of(swarm, lost, remaining),
        label=str(parameters.get("label", crmgc_label(settings.name))),
        preset=settings.name,
        meta_source=meta_source,
        pretrain_episodes=episodes,
        n_remaining=int(n),
        meta=curve("meta"),
        pretrained=curve("pretrained"),
        random=curve("random"),
        episode=tuple(int(v) for v in curves["episode"]),
    ).to_dict()


#: The experiment's declaration: what the catalogue, the report and the manifest read of it.
EXPERIMENT = Experiment(
    SPECS,
    build_trials,
    order=40,
    instance_kind="one-off",
    figures=("reports.gcn_figures:FIGURE_10",),
)
