"""A stratified slice of a campaign: every stratum kept, a fraction of its repetitions.

A campaign too long for the time at hand can still be run in proportion: :func:`stratified_slice`
keeps, of every experiment's *strata* (trials that differ only in their seed: one method at one
destroyed count, one scenario, one hyper-parameter point), the ``ceil(fraction x n)`` trials of
lowest seed. Every experiment, method, count and scenario stays in the slice, so its report has
every figure and table, with fewer repetitions behind each point. The kept trials are the
campaign's own (same keys), so a later run of the whole campaign on the same store runs only
the rest; and because the lowest seeds are kept in every stratum, the methods of a comparison
still meet on the same instances.

Examples
--------
>>> from usnet_opt.campaign import Trial
>>> trials = [Trial("fig11", {"method": m}, seed=s) for m in ("cen", "hero") for s in range(10)]
>>> [(t.parameters["method"], t.seed) for t in stratified_slice(trials, 0.2)]
[('cen', 0), ('cen', 1), ('hero', 0), ('hero', 1)]
>>> len(stratified_slice(trials[:1], 0.01))  # a stratum of one trial keeps it
1
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from usnet_opt.campaign.trial import Trial, canonical_json
from usnet_opt.errors import InvalidParameterError, argument_message

__all__ = ["check_fraction", "stratified_slice", "slice_tag"]


def check_fraction(fraction: Any, owner: str = "stratified_slice", *, parameter: str = "fraction") -> float:
    """``fraction`` as a float if it is a finite number in (0, 1].

    Raises
    ------
    InvalidParameterError
        For anything else (a bool, NaN, 0, a negative number, more than 1).
    """
    if isinstance(fraction, bool) or not isinstance(fraction, (int, float)) or not 0 < fraction <= 1:
        raise InvalidParameterError(argument_message(parameter, owner, "a number in (0, 1]", fraction))
    return float(fraction)


def stratified_slice(trials: Iterable[Trial], fraction: float) -> list[Trial]:
    """The trials of lowest seed, ``ceil(fraction x n)`` of each stratum of ``n``, in campaign order.

    Parameters
    ----------
    trials : iterable of Trial
        The campaign (duplicates by key count once).
    fraction : float
        In (0, 1]; 1 keeps every trial.

    Returns
    -------
    list of Trial
        The kept trials, in the order the campaign lists them.

    Raises
    ------
    InvalidParameterError
        For a fraction outside (0, 1] or an item that is not a Trial.
    """
    fraction = check_fraction(fraction)
    distinct: dict[str, Trial] = {}
    strata: dict[tuple[str, str], list[Trial]] = {}
    for trial in trials:
        if not isinstance(trial, Trial):
            raise InvalidParameterError(argument_message("trials", "stratified_slice", "an iterable of Trial",
                                                         type(trial).__name__))
        if trial.key in distinct:
            continue
        distinct[trial.key] = trial
        strata.setdefault((trial.experiment, canonical_json([trial.parameters, trial.version])), []).append(trial)
    kept: set[str] = set()
    for members in strata.values():
        # ceil with a small tolerance, so that 0.3 x 10 keeps 3 and not 4 after rounding error.
        count = max(1, math.ceil(fraction * len(members) - 1e-9))
        kept.update(trial.key for trial in sorted(members, key=lambda t: t.seed)[:count])
    return [trial for key, trial in distinct.items() if key in kept]


def slice_tag(tag: str, fraction: float | None) -> str:
    """The store tag of a slice's run: ``tag`` itself for no slice, else ``"TAG [slice F]"``.

    A slice is a run of its own tag, so that its report shows the slice and never passes it off
    as the whole profile.

    Examples
    --------
    >>> slice_tag("paper", 0.25), slice_tag("paper", None), slice_tag("paper", 1.0)
    ('paper [slice 0.25]', 'paper', 'paper')
    """
    if fraction is None or fraction == 1:
        return tag
    return f"{tag} [slice {check_fraction(fraction, 'slice_tag'):g}]"
