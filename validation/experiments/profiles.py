"""The campaign profiles' sizes and the instances every experiment starts from.

Two profiles:

* ``quick``: a smoke-sized reproduction, the README's first run: every experiment, figure and
  report section, each drawn from real records of a few seeds, at sizes that cost seconds, so
  that the campaign and its report take about two minutes on 2 quiet cores. Every method runs
  under its own settings (the GCN presets keep their widths and episodes), on fewer instances:
  one instance per GCN setting of Fig. 10, 2 seeds per destroyed count of Fig. 11, the paper's
  Fig. 13-14 scenario (general-01) alone for Figs. 13-16, GCN-2017 with 25 on-line steps, one
  seed per count of the gap study with its MISOCP within 5 s, and the claims whose checks take
  seconds (``Claim.quick``). Its numbers show that everything runs and what the report holds;
  they are not the paper's statistics;
* ``paper``: reproduces the paper: its sizes (200 UAVs, 100 repetitions per destruction count,
  all ten general UEDs, M = 50 on-line episodes, GCN-2017 with its 1000 steps) and every claim.

Profiles differ only in sizes, and a profile is not a parameter of any trial: a trial both
profiles plan (the same destroyed count, seed and options) has one key and runs once; the store
tags each run with its profile (:meth:`usnet_opt.campaign.ResultStore.begin_run`).

The initial USNET of every trial is a seeded connected swarm (``n_uavs``, ``swarm_seed``);
the trial seed draws the destruction and seeds the method.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.hashing import indices_sha256

__all__ = [
    "PROFILES",
    "Sizes",
    "check_profile",
    "profile_of_tag",
    "quick_size_notes",
    "sizes",
    "swarm_parameters",
    "initial_swarm",
    "one_off_instance",
    "destroyed_sha256",
]

PROFILES = ("quick", "paper")


@dataclass(frozen=True)
class Sizes:
    """The sizes of one profile.

    Attributes
    ----------
    hyper_counts, hyper_reps : tuple of int, int
        Destroyed counts and repetitions of the hyper-parameter figures (Figs. 6-8).
    oneoff_counts, oneoff_reps : tuple of int, int
        Destroyed counts and repetitions of the one-off comparisons (Figs. 11, 17).
    scenarios : tuple of str
        The general-UED scenarios (Figs. 13-16).
    gcn2017 : dict
        Options of GCN-2017 (its number of on-line steps).
    meta_ns : tuple of int
        The n of the mGCNs meta-trained for Fig. 9.
    meta_episodes : dict
        Meta-training episodes per GCN preset (Figs. 9, 10).
    online_reps : int
        Instances of Fig. 10.
    gap_counts, gap_reps : tuple of int, int
        Destroyed counts and repetitions of the gap study.
    misocp_time_limit : float
        The MISOCP's time limit [s] in the gap study.
    oneoff_reps_by_label : dict of str to int
        Fewer repetitions per destroyed count for these labels of the one-off sweep (Fig. 11):
        their first seeds, which every other label runs too.
    mdsg_cases_by_label : dict of str to int
        Fewer cases per destroyed count for these labels of the MDSG experiment: the first
        cases of the logs, which every other label runs too.

    Notes
    -----
    The two reductions concern DEMD only, the one field method left that trains a GCN of width
    512 on every instance (4-6 s per trial on one core, where the paper's methods take 0.1-0.8 s;
    its 300 steps cost the same at any destroyed count). MDSG-GC ran on 10 seeds too while a
    trial took 12-14 s; at width 128 it takes about 2 s (issue 30,
    ``benchmarks/bench_learned_scale.py --section quality``) and runs the paper's 100 seeds and
    every case of the MDSG logs again: 2,810 trials at about 2 s of training each (about 1.6
    CPU-hours by that figure), where its 380 trials at 12-14 s came to about 1.4. DEMD at the
    paper's sizes would add 2,430 trials of 4-6 s (about 3.4 CPU-hours by the same reckoning);
    ``usnet-opt report --profile paper --estimate`` prices the profile as it stands.
    """

    hyper_counts: tuple[int, ...]
    hyper_reps: int
    oneoff_counts: tuple[int, ...]
    oneoff_reps: int
    scenarios: tuple[str, ...]
    gcn2017: dict[str, Any]
    meta_ns: tuple[int, ...]
    meta_episodes: dict[str, int]
    online_reps: int
    gap_counts: tuple[int, ...]
    gap_reps: int
    misocp_time_limit: float
    oneoff_reps_by_label: dict[str, int] = field(default_factory=dict)
    mdsg_cases_by_label: dict[str, int] = field(default_factory=dict)

    def oneoff_reps_of(self, label: str) -> int:
        """Repetitions per destroyed count of one label of the one-off sweep.

        Examples
        --------
        >>> sizes("paper").oneoff_reps_of("cen"), sizes("paper").oneoff_reps_of("demd")
        (100, 10)
        """
        return min(self.oneoff_reps, self.oneoff_reps_by_label.get(label, self.oneoff_reps))


_SIZES = {
    "quick": Sizes(
        hyper_counts=(10, 50, 100, 150),
        hyper_reps=3,
        oneoff_counts=(10, 50, 100, 150, 190),
        oneoff_reps=2,
        # The paper's Fig. 13-14 scenario; CR-MGCM replans at each of its destructions (11 plans,
        # 2-10 CPU s per label), so each further scenario would add about 40 CPU s.
        scenarios=("general-01",),
        gcn2017={"episodes": 25},
        meta_ns=(20, 100),
        meta_episodes={"paper": 30, "reference-code": 30},
        # One instance per GCN setting: the authors' code's meta-trains, pre-trains and trains three
        # curves of up to 1000 on-line episodes at width 500 in the trial (8 CPU s).
        online_reps=1,
        gap_counts=(180, 185, 190),
        # One seed per count: each trial plans with nine planners and the MISOCP (up to its 5 s).
        gap_reps=1,
        misocp_time_limit=5.0,
    ),
    "paper": Sizes(
        hyper_counts=(10, 50, 100, 150),
        hyper_reps=100,
        oneoff_counts=tuple(range(10, 200, 10)),
        oneoff_reps=100,
        scenarios=tuple(f"general-{i:02d}" for i in range(1, 11)),
        gcn2017={},
        meta_ns=(2, 20, 50, 100, 150, 200),
        # U0 of Table II; the authors' code meta-trains 500 episodes per n.
        meta_episodes={"paper": 400, "reference-code": 500},
        online_reps=10,
        gap_counts=(150, 170, 180, 185, 190),
        gap_reps=10,
        misocp_time_limit=60.0,
        oneoff_reps_by_label={"demd": 10},
        mdsg_cases_by_label={"demd": 10},
    ),
}


def check_profile(profile: str, owner: str = "build_trials") -> str:
    """``profile`` if it is one of :data:`PROFILES`.

    Raises
    ------
    InvalidParameterError
        For any other value.
    """
    if profile not in PROFILES:
        raise InvalidParameterError(parameter_message("profile", owner, f"one of {PROFILES}", profile))
    return profile


def sizes(profile: str) -> Sizes:
    """The :class:`Sizes` of a profile (checked).

    Examples
    --------
    >>> sizes("quick").oneoff_counts
    (10, 50, 100, 150, 190)
    """
    return _SIZES[check_profile(profile, "sizes")]


def profile_of_tag(tag: str | None) -> str | None:
    """The profile a store tag runs (``"quick [methods: hero]"`` and ``"paper [slice 0.25]"`` run
    ``"quick"`` and ``"paper"``), or None for a tag of no profile.

    Parameters
    ----------
    tag : str or None
        A run's tag in the store (:func:`usnet_opt.campaign.slicing.slice_tag` adds a slice's).

    Returns
    -------
    str or None
        One of :data:`PROFILES`, or None.

    Examples
    --------
    >>> profile_of_tag("quick [methods: hero, cen]"), profile_of_tag("paper"), profile_of_tag("mine")
    ('quick', 'paper', None)
    """
    if not isinstance(tag, str):
        return None
    profile = tag.split(" [", 1)[0]
    return profile if profile in PROFILES else None


def _counts(values: tuple[int, ...]) -> str:
    return f"{len(values)} destroyed counts ({', '.join(str(v) for v in values)})"


def _count(count: int, noun: str) -> str:
    return f"{count} {noun}" + ("" if count == 1 else "s")


def _seeds(count: int) -> str:
    return _count(count, "seed")


def _fewer(chosen: Sizes) -> str:
    """The labels of the one-off sweep that run fewer seeds, as a parenthesis (or nothing)."""
    fewer = ", ".join(f"{label} {chosen.oneoff_reps_of(label)}" for label in chosen.oneoff_reps_by_label)
    return f" ({fewer})" if fewer else ""


def quick_size_notes() -> list[str]:
    """Where the quick profile is smaller than the paper profile, one line per experiment, read from
    the two profiles' :class:`Sizes` (the report prints them, so that quick numbers are never read
    as the paper's statistics).

    Returns
    -------
    list of str

    Examples
    --------
    >>> quick_size_notes()[0]
    'Figs. 6-8: 3 seeds per destroyed count (paper profile: 100).'
    """
    quick, paper = sizes("quick"), sizes("paper")
    gcn2017 = quick.gcn2017.get("episodes")
    return [
        f"Figs. 6-8: {quick.hyper_reps} seeds per destroyed count (paper profile: {paper.hyper_reps}).",
        f"Fig. 9: mGCNs for n = {', '.join(map(str, quick.meta_ns))}, meta-trained "
        + ", ".join(f"{episodes} episodes ({preset})" for preset, episodes in quick.meta_episodes.items())
        + f" (paper profile: n = {', '.join(map(str, paper.meta_ns))}, "
        + ", ".join(f"{episodes} ({preset})" for preset, episodes in paper.meta_episodes.items()) + ").",
        f"Fig. 10: {_count(quick.online_reps, 'instance')} per setting (paper profile: {paper.online_reps}).",
        f"Figs. 11 and 17: {_counts(quick.oneoff_counts)} x {_seeds(quick.oneoff_reps)}{_fewer(quick)} (paper profile: "
        f"{len(paper.oneoff_counts)} counts x {_seeds(paper.oneoff_reps)}{_fewer(paper)}).",
        f"Figs. 13-16: scenario {', '.join(quick.scenarios)} (paper profile: {len(paper.scenarios)} scenarios)"
        + (f"; GCN-2017 with {gcn2017} on-line steps in every experiment (paper profile: its default)"
           if gcn2017 else "") + ".",
        f"Optimality gaps: {_counts(quick.gap_counts)} x {_seeds(quick.gap_reps)}, the MISOCP within "
        f"{quick.misocp_time_limit:g} s (paper profile: {len(paper.gap_counts)} counts x {_seeds(paper.gap_reps)}, "
        f"{paper.misocp_time_limit:g} s).",
        "Scale, MDSG, MORPHICA and the N = 1,000 limits: a few of their cases (the summary's table gives the trials "
        "planned).",
    ]


def swarm_parameters() -> dict[str, Any]:
    """The parameters of the initial USNET every experiment starts from (200 UAVs, swarm seed 0)."""
    return {"n_uavs": 200, "swarm_seed": 0}


def initial_swarm(parameters: dict[str, Any]) -> np.ndarray:
    """The seeded connected swarm of a trial's ``n_uavs`` and ``swarm_seed``."""
    from usnet_opt.swarm import generate_connected_swarm

    return generate_connected_swarm(int(parameters.get("n_uavs", 200)), seed=int(parameters.get("swarm_seed", 0)))


def one_off_instance(parameters: dict[str, Any], seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(swarm, destroyed indices, remaining positions) of a seeded one-off UED of
    ``parameters["destroyed"]`` UAVs that breaks the swarm's connectivity."""
    from usnet_opt.sim.ued import destroy_breaking

    swarm = initial_swarm(parameters)
    destroyed = destroy_breaking(swarm, int(parameters["destroyed"]), seed=seed)
    keep = np.setdiff1d(np.arange(swarm.shape[0]), destroyed)
    return swarm, destroyed, swarm[keep]


#: The one encoding of a destroyed index set (:func:`usnet_opt.hashing.indices_sha256`), under the
#: name the experiments and the manifest use.
destroyed_sha256 = indices_sha256
