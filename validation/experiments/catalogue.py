"""Every experiment of the report, and the campaign of a profile.

The experiments, in the report's order, with their trial counts in the quick and the paper
profile:

* ``fig6`` (:mod:`~validation.experiments.virtual_clusters`): 12 and 400;
* ``fig7``, ``fig8`` (:mod:`~validation.experiments.gco_sweep`): 12 and 400 each;
* ``fig9`` (:mod:`~validation.experiments.meta_learning`): 4 and 12;
* ``fig10`` (:mod:`~validation.experiments.online_curves`): 2 and 20;
* ``fig11`` (:mod:`~validation.experiments.one_off`): 120 and 24,890 (DEMD on 10 of the 100 seeds
  per count);
* ``fig12`` (:mod:`~validation.experiments.single_destruction`): 1 and 1;
* ``fig15_16`` (:mod:`~validation.experiments.general_ued`): 16 and 160;
* ``gaps`` (:mod:`~validation.experiments.gap_study`): 3 and 50;
* ``scale`` (:mod:`~validation.experiments.scale`): 6 and 30;
* ``mdsg`` (:mod:`~validation.experiments.mdsg_logs`): 8 and 7,470 (the MDSG instances, DEMD on 10
  cases per count; quick runs the four methods whose plans take a second or two on two cases);
* ``morphica``, ``limits`` (:mod:`~validation.experiments.morphica_n1000`): MORPHICA's N = 1,000
  benchmark, 4 and 2 trials in quick (CEN and MORPHICA on one case at 500 and 900 destroyed, and
  their limits), 7,600 and 950 in paper (every case for every label, and every case's limit);
* ``claims`` (:mod:`~validation.experiments.claims`): one per claim (quick leaves out the claims that
  take minutes).

A trial both profiles plan (Figs. 6-8 at seeds 0-2, most of Figs. 11 and 13-16, the scale sizes
at seed 0, the MDSG slice, every claim)
has one key: the store runs it once and tags it with each profile that plans it. The quick
profile plans 217 trials and the paper profile 42,407;
``usnet-opt report --profile paper --estimate --workers 2`` prices either on the machine at hand.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from types import ModuleType

from usnet_opt.campaign import Trial
from usnet_opt.errors import InvalidParameterError, argument_message
from validation.experiments import (
    claims,
    gap_study,
    gco_sweep,
    general_ued,
    mdsg_logs,
    meta_learning,
    morphica_n1000,
    one_off,
    online_curves,
    scale,
    single_destruction,
    virtual_clusters,
)
from validation.experiments.base import ExperimentRecord, ExperimentSpec
from validation.experiments.profiles import check_profile
from validation.experiments.variants import COMPARISON_EXPERIMENTS, check_method_labels

__all__ = [
    "EXPERIMENTS",
    "experiment_names",
    "experiment_spec",
    "record_type",
    "check_experiment_names",
    "campaign_trials",
    "trial_registry",
]

_MODULES: tuple[ModuleType, ...] = (
    virtual_clusters, gco_sweep, meta_learning, online_curves, one_off, single_destruction, general_ued, gap_study, scale,
    mdsg_logs, morphica_n1000, claims,
)

#: Every experiment's spec, in the report's order.
EXPERIMENTS: tuple[ExperimentSpec, ...] = tuple(spec for module in _MODULES for spec in module.SPECS)
_BY_NAME = {spec.name: spec for spec in EXPERIMENTS}


def experiment_names() -> list[str]:
    """The experiments' names, in the report's order (the values ``usnet-opt report --only`` takes)."""
    return list(_BY_NAME)


def check_experiment_names(
    names: Iterable[str] | None, owner: str = "campaign_trials", *, parameter: str = "only"
) -> list[str] | None:
    """``names`` as a list if each is an experiment's name (None stays None).

    ``owner`` and ``parameter`` name the caller in the message (the CLI passes
    ``"usnet-opt report"`` and ``"--only"``).

    Raises
    ------
    InvalidParameterError
        If ``names`` is a string rather than a list, or names an unknown experiment; the
        message lists the known ones.

    Examples
    --------
    >>> check_experiment_names(["fig11", "claims"])
    ['fig11', 'claims']
    >>> check_experiment_names(["nosuch"])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    usnet_opt.errors.InvalidParameterError: The 'only' parameter of campaign_trials must be experiment names from ['fig6', ...
    """
    if names is None:
        return None
    if isinstance(names, str):
        raise InvalidParameterError(argument_message(parameter, owner, "a list of experiment names", names))
    chosen = list(names)
    unknown = [name for name in chosen if name not in _BY_NAME]
    if unknown:
        raise InvalidParameterError(argument_message(parameter, owner, f"experiment names from {experiment_names()}", unknown))
    return chosen


def experiment_spec(name: str) -> ExperimentSpec:
    """The spec of one experiment (checked)."""
    check_experiment_names([name], "experiment_spec")
    return _BY_NAME[name]


def record_type(name: str) -> type[ExperimentRecord]:
    """The record type of one experiment's trials, e.g. ``one_off.Record`` for ``"fig11"``."""
    return experiment_spec(name).record


def campaign_trials(
    profile: str = "quick", *, only: Sequence[str] | None = None, methods: Sequence[str] | None = None
) -> list[Trial]:
    """Every trial of a profile (optionally of some experiments only), claims included.

    Parameters
    ----------
    profile : {"quick", "paper"}
    only : sequence of str, optional
        Experiment names (:func:`experiment_names`).
    methods : sequence of str, optional
        Compare these methods only: registered names (an installed package's too) or variant
        labels. The comparisons (:data:`~validation.experiments.variants.COMPARISON_EXPERIMENTS`)
        run them alone (the gap study beside the MISOCP that certifies it), and the other
        experiments, which compare no methods, are left out unless ``only`` names them.

    Returns
    -------
    list of Trial

    Raises
    ------
    InvalidParameterError
        For an unknown profile or experiment name.
    """
    check_profile(profile, "campaign_trials")
    chosen = check_experiment_names(only)
    labels = check_method_labels(methods)
    if labels is not None and chosen is None:
        chosen = list(COMPARISON_EXPERIMENTS)
    trials = []
    for module in _MODULES:
        names = {spec.name for spec in module.SPECS}
        if chosen is None or names & set(chosen):
            built = module.build_trials(profile, labels) if names & set(COMPARISON_EXPERIMENTS) and labels else module.build_trials(profile)
            trials.extend(trial for trial in built if chosen is None or trial.experiment in chosen)
    return trials


def trial_registry() -> dict[str, str]:
    """Experiment name -> trial function path, for :func:`usnet_opt.campaign.run_campaign`."""
    return {spec.name: spec.function for spec in EXPERIMENTS}
