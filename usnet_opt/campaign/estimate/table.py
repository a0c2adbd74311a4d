"""The estimate as a text table for people: one line per experiment, the totals, the heaviest
method groups, the wall time, and how the sample was taken (``usnet-opt report --estimate``)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pricing imports this module to give CampaignEstimate its text_table
    from usnet_opt.campaign.estimate.pricing import CampaignEstimate, ExperimentEstimate

__all__ = ["text_table"]

#: Method groups listed under "heaviest method groups" in the text table.
_HEAVIEST_SHOWN = 10


def text_table(estimate: CampaignEstimate) -> str:
    """A table for people: one line per experiment, the totals, and how it was measured.

    Parameters
    ----------
    estimate : CampaignEstimate
        What :func:`usnet_opt.campaign.estimate.estimate_campaign` returned.

    Returns
    -------
    str
        Lines joined by newlines; ``>=`` marks figures that are lower bounds (a sampled trial
        hit the time limit).
    """
    header = f"{'experiment':<14}{'trials':>8}{'to run':>8}{'sampled':>9}{'median s':>11}{'mean s':>10}{'CPU-h':>9}"
    lines = [header, "-" * len(header)]
    lines += [_experiment_line(entry, estimate.time_limit_s) for entry in estimate.experiments]
    mark = ">=" if estimate.lower_bound else ""
    lines.append("-" * len(header))
    lines.append(f"{'total':<14}{estimate.n_trials:>8,}{estimate.n_to_run:>8,}{len(estimate.timings):>9}{'':>21}"
                 f"{_number(estimate.cpu_hours, mark, digits=2):>9}")
    lines += _heaviest_groups_lines(estimate)
    lines.append("")
    lines.append(f"wall time at {estimate.workers} worker(s): {mark}{_duration(estimate.wall_hours)} for all "
                 f"{estimate.n_trials:,} trials, {mark}{_duration(estimate.wall_hours_to_run)} for the "
                 f"{estimate.n_to_run:,} the store lacks")
    lines.append(_how_measured(estimate))
    if estimate.lower_bound:
        lines.append(">= : a sampled trial hit the time limit, so the true cost is higher "
                     "(raise --sample-time-limit to measure it).")
    return "\n".join(lines)


def _experiment_line(entry: ExperimentEstimate, time_limit_s: float | None) -> str:
    """One experiment's row, with a note of its capped and failed samples."""
    mark = ">=" if entry.lower_bound else ""
    note = []
    if entry.n_capped:
        note.append(f"{entry.n_capped} capped at {time_limit_s:g} s")
    if entry.n_failed:
        note.append(f"{entry.n_failed} failed")
    return (
        f"{entry.experiment:<14}{entry.n_trials:>8,}{entry.n_to_run:>8,}{entry.n_sampled:>9}"
        f"{_number(entry.median_s, mark):>11}{_number(entry.mean_s, mark):>10}"
        f"{_number(entry.cpu_hours, mark, digits=2):>9}" + (f"  ({'; '.join(note)})" if note else "")
    )


def _heaviest_groups_lines(estimate: CampaignEstimate) -> list[str]:
    """The named method groups by CPU-hours, heaviest first (none when no group is named)."""
    heaviest = sorted(((entry.experiment, group) for entry in estimate.experiments for group in entry.groups
                       if group.group and not math.isnan(group.cpu_hours)), key=lambda item: -item[1].cpu_hours)
    if not heaviest:
        return []
    lines = ["", "heaviest method groups",
             f"{'experiment':<14}{'group':<24}{'trials':>8}{'measured':>9}{'mean s':>10}{'CPU-h':>9}"]
    for experiment, group in heaviest[:_HEAVIEST_SHOWN]:
        lines.append(f"{experiment:<14}{group.group:<24}{group.n_trials:>8,}{group.n_sampled:>9}"
                     f"{_number(group.mean_s, ''):>10}{_number(group.cpu_hours, '', digits=2):>9}")
    return lines


def _how_measured(estimate: CampaignEstimate) -> str:
    """The footnote: how CPU-h and wall time are computed, and how the sample was taken."""
    return (
        f"(CPU-h = the sum over method groups of trials x mean s per measured trial (sampled, or stored "
        f"with its time); wall = CPU-h / workers, "
        f"at least the longest sampled trial. "
        f"Sample: {len(estimate.timings)} trials, up to {estimate.per_experiment} per experiment and method group "
        f"spread over its strata, "
        f"seed {estimate.seed}, run on {estimate.sample_workers} local process(es) in {estimate.sample_wall_s:.0f} s, "
        f"not stored"
        + (f"; each stopped after {estimate.time_limit_s:g} s" if estimate.time_limit_s is not None else "") + ".)"
    )


def _number(value: float, mark: str, *, digits: int | None = None) -> str:
    if math.isnan(value):
        return "-"
    if digits is None:
        digits = 3 if value < 1 else (2 if value < 10 else 1)
    return f"{mark}{value:,.{digits}f}"


def _duration(hours: float) -> str:
    if hours < 1 / 60:
        return f"{hours * 3600:.0f} s"
    if hours < 1:
        return f"{hours * 60:.1f} min"
    return f"{hours:.2f} h" if hours < 48 else f"{hours:.1f} h ({hours / 24:.1f} days)"
