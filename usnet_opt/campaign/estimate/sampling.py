"""The estimate's sample: a few trials per experiment and method group, spread over its strata.

Trial times differ most between methods (a GCN trained per instance next to a potential field),
so an experiment's trials are first split into *method groups* by their ``label`` (or
``method``) parameter (:func:`cost_group`; one group when they carry none), and each group is
sampled on its own. Within a group the sample is systematic over its trials ordered by stratum
(the distinct parameter sets, in the order the experiment plans them): with ``k`` draws among
``n`` trials, one seeded offset ``u`` in [0, 1) picks the trials at positions
``floor((i + u) n / k)``, so every draw stands for ``n / k`` consecutive trials of
neighbouring strata.
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Sequence
from typing import Any

from usnet_opt.campaign.trial import Trial, canonical_json
from usnet_opt.errors import InvalidParameterError, argument_message

__all__ = ["DEFAULT_SAMPLE_PER_EXPERIMENT", "cost_group", "sample_trials"]


#: Trials timed per experiment and method group by default: the paper profile's sample (about
#: 90 trials) then takes about five minutes on two cores (its slowest trials, meta-learning,
#: a GCN trained per instance and some claims, take 10-75 s).
DEFAULT_SAMPLE_PER_EXPERIMENT = 2


def _by_experiment(trials: Iterable[Trial]) -> dict[str, list[Trial]]:
    """Distinct trials per experiment, each experiment's ordered by stratum (first-seen order)."""
    strata: dict[str, dict[str, list[Trial]]] = {}
    seen: set[str] = set()
    for trial in trials:
        if not isinstance(trial, Trial):
            raise InvalidParameterError(argument_message("trials", "sample_trials", "an iterable of Trial", type(trial).__name__))
        if trial.key in seen:
            continue
        seen.add(trial.key)
        stratum = canonical_json([trial.parameters, trial.version])
        strata.setdefault(trial.experiment, {}).setdefault(stratum, []).append(trial)
    return {experiment: [t for group in groups.values() for t in group] for experiment, groups in strata.items()}


def cost_group(trial: Trial) -> str:
    """The method group of a trial for the estimate: its ``label`` parameter, else its ``method``
    parameter, else "" (the experiment's trials form one group).

    Examples
    --------
    >>> cost_group(Trial("fig11", {"method": "crmgc", "label": "crmgc-paper"}, seed=0))
    'crmgc-paper'
    >>> cost_group(Trial("fig6", {"destroyed": 10}, seed=0))
    ''
    """
    for name in ("label", "method"):
        value = trial.parameters.get(name)
        if isinstance(value, str):
            return value
    return ""


def _groups(ordered: Sequence[Trial]) -> dict[str, list[Trial]]:
    """An experiment's trials by method group (first-seen order), each group in stratum order."""
    groups: dict[str, list[Trial]] = {}
    for trial in ordered:
        groups.setdefault(cost_group(trial), []).append(trial)
    return groups


def _check_count(value: Any, name: str, owner: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise InvalidParameterError(argument_message(name, owner, f"an integer >= {minimum}", value))
    return value


def sample_trials(trials: Iterable[Trial], per_experiment: int = DEFAULT_SAMPLE_PER_EXPERIMENT, *,
                  seed: int = 0) -> list[Trial]:
    """A seeded systematic sample of up to ``per_experiment`` trials per experiment and method
    group (:func:`cost_group`), spread over the group's strata.

    Parameters
    ----------
    trials : iterable of Trial
        The campaign (duplicates by key count once).
    per_experiment : int, optional
        Trials per experiment and method group (a group with fewer trials gives all of them).
    seed : int, optional
        The sample's seed: the same seed and trials give the same sample.

    Returns
    -------
    list of Trial
        Experiments in the campaign's order; within one, by group, each in stratum order.

    Raises
    ------
    InvalidParameterError
        If ``per_experiment`` is not an integer >= 1 or ``seed`` not an integer >= 0.
    """
    _check_count(per_experiment, "per_experiment", "sample_trials", 1)
    _check_count(seed, "seed", "sample_trials", 0)
    chosen: list[Trial] = []
    for experiment, ordered in _by_experiment(trials).items():
        for group, members in _groups(ordered).items():
            n = len(members)
            k = min(per_experiment, n)
            # A string seed is hashed with SHA-512 by random.seed: the same on every run and machine.
            offset = random.Random(f"usnet-opt-estimate:{seed}:{experiment}" + (f":{group}" if group else "")).random()
            chosen.extend(members[min(n - 1, int((i + offset) * n / k))] for i in range(k))
    return chosen

