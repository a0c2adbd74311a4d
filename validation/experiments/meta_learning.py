"""Fig. 9: the meta-learning loss of the mGCNs, under the paper's and the authors' code's settings.

Per n of the profile's ``meta_ns`` one mGCN is meta-trained under the paper's update (preset
``paper``, the plain gradient step of eqs. (27) and (28)) and under
the code's (preset ``reference-code``, its Adam-delta update): quick 2 x 2 (30 episodes each),
paper 2 x 6 (400 and 500 episodes, the paper's and the code's U0).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from usnet_opt.campaign import Trial
from usnet_opt.errors import InvalidParameterError, parameter_message
from validation.experiments.base import Experiment, ExperimentRecord, ExperimentSpec
from validation.experiments.profiles import sizes
from validation.experiments.variants import GCN_SETTING_LABELS, crmgc_label, gcn_setting

__all__ = ["EXPERIMENT", "LossTrend", "Record", "SPECS", "build_trials", "loss_trend", "meta_training_trial"]


@dataclass(frozen=True)
class Record(ExperimentRecord):
    """One meta-trained mGCN.

    Attributes
    ----------
    label : str
        The CR-MGC label whose setting ran (``crmgc-paper``, ``crmgc-reference-code``).
    preset : str
        The GCN preset.
    meta_update : str
        The meta update rule ("gradient", "adam-delta").
    n : int
        The mGCN's number of UAVs.
    support_loss, query_loss : tuple of float
        The loss per meta episode on the support and the query sets.
    time_s : float
    """

    schema_name = "meta_learning.Record"

    label: str
    preset: str
    meta_update: str
    n: int
    support_loss: tuple[float, ...]
    query_loss: tuple[float, ...]
    time_s: float


SPECS = (
    ExperimentSpec("fig9", "Fig. 9", "Meta-learning loss of the mGCNs",
                   "The average meta-learning loss starts near 1000 and drops steadily to about 500.",
                   # Version 3: under the paper's and the authors' code's settings, each labelled.
                   "validation.experiments.meta_learning:meta_training_trial", Record, version="3"),
)


def build_trials(profile: str) -> list[Trial]:
    """One trial per GCN setting (the paper's, the authors' code's) and n of the profile."""
    chosen = sizes(profile)
    trials = []
    for label in GCN_SETTING_LABELS:
        preset, _ = gcn_setting(label)
        # Named although each preset implies it, so that a record says which update ran.
        update = "gradient" if preset == "paper" else "adam-delta"
        for n in chosen.meta_ns:
            parameters = {"label": label, "preset": preset, "gcn": {"meta_update": update}, "n": n,
                          "episodes": chosen.meta_episodes[preset]}
            trials.append(SPECS[0].trial(parameters, 0))
    return trials


def meta_training_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Fig. 9: support and query loss per meta episode for the n-th mGCN.

    Parameters
    ----------
    parameters : dict
        ``n``, ``episodes``, and optionally ``preset`` ("fair"), ``gcn`` (options of the GCN
        settings on top of the preset's) and ``label`` (the preset's CR-MGC label).
    seed : int
        Seeds the meta-training.

    Returns
    -------
    dict
        A :class:`Record` as a dict.
    """
    from usnet_opt.gcn.meta import meta_train
    from usnet_opt.gcn.presets import gcn_settings

    settings = gcn_settings(parameters.get("preset", "fair"), **parameters.get("gcn", {}))
    result = meta_train(int(parameters["n"]), settings=settings, seed=seed, episodes=int(parameters["episodes"]))
    return Record(
        label=str(parameters.get("label", crmgc_label(settings.name))),
        preset=settings.name,
        meta_update=settings.meta_update,
        n=int(parameters["n"]),
        support_loss=tuple(float(v) for v in result.support_losses),
        query_loss=tuple(float(v) for v in result.query_losses),
        time_s=float(result.time_s),
    ).to_dict()


#: The experiment's declaration: what the catalogue, the report and the manifest read of it.
EXPERIMENT = Experiment(
    SPECS,
    build_trials,
    order=30,
    instance_kind="none",
    figures=("reports.gcn_figures:FIGURE_9",),
)


@dataclass(frozen=True)
class LossTrend:
    """The trend of a loss curve: the mean of its first and of its last tenth of episodes.

    Attributes
    ----------
    first, last : float
        Mean loss over the first and over the last ``window`` episodes.
    window : int
        Episodes averaged at each end (a tenth of ``episodes``, at least one).
    episodes : int
        Length of the curve.
    """

    first: float
    last: float
    window: int
    episodes: int

    @property
    def decreasing(self) -> bool:
        """Whether the last tenth's mean is below the first's."""
        return self.last < self.first

    @property
    def ratio(self) -> float:
        """``last / first`` (the paper's Fig. 9: about 500 / 1000 = 0.5); NaN when ``first`` is 0."""
        return self.last / self.first if self.first else float("nan")


def loss_trend(losses: Sequence[float]) -> LossTrend:
    """The trend of a meta-learning loss curve, as the ledger's fig9 claim and Fig. 9 state it.

    Single episodes are noisy (the query set is redrawn every episode), so the first and the
    last episode can say "rising" of a curve whose tenths fall; both the claim and the figure's
    text compare the means of the first and the last tenth.

    Parameters
    ----------
    losses : sequence of float
        Loss per meta episode (NaN entries are ignored).

    Returns
    -------
    LossTrend

    Raises
    ------
    InvalidParameterError
        If ``losses`` is empty.

    Examples
    --------
    >>> trend = loss_trend([1000.0] * 10 + [700.0] * 80 + [500.0] * 10)
    >>> trend.first, trend.last, trend.window, trend.decreasing
    (1000.0, 500.0, 10, True)
    """
    values = np.asarray(losses, dtype=float)
    if values.size == 0:
        raise InvalidParameterError(parameter_message("losses", "loss_trend", "a non-empty loss curve", list(losses)))
    window = max(values.size // 10, 1)
    return LossTrend(float(np.nanmean(values[:window])), float(np.nanmean(values[-window:])), window, int(values.size))
