"""Figs. 7 and 8: the GCO's k* and L_max versus one hyper-parameter, the other held fixed.

Fig. 7 sweeps eta at epsilon = 1, Fig. 8 sweeps epsilon at eta = 0.3, each on seeded one-off
UEDs (quick 4 destroyed counts x 3 seeds, paper 4 x 100). The virtual distance is eq. (15)
in the settled (swapped) reading unless a trial names ``eta_reading``. Both experiments store
the same :class:`Record`; ``swept`` says which parameter its grid is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from usnet_opt.campaign import Trial
from validation.experiments.base import Experiment, ExperimentRecord, ExperimentSpec, InstanceHashes
from validation.experiments.profiles import one_off_instance, sizes, swarm_parameters

__all__ = ["EXPERIMENT", "Record", "SPECS", "build_trials", "gco_eta_trial", "gco_epsilon_trial"]

_EPSILONS = (0.1, 0.25, 0.5, 0.75, 0.9, 1.0, 1.1, 1.25, 1.5, 1.75, 2.0, 2.5)


@dataclass(frozen=True)
class Record(ExperimentRecord):
    """One Fig. 7 or Fig. 8 trial: the GCO on one instance at each value of the grid.

    Attributes
    ----------
    destroyed : int
    n_remaining : int
    swept : {"eta", "epsilon"}
        The parameter the grid sweeps.
    grid : tuple of float
        Its values.
    held : float
        The other parameter's fixed value.
    k_star : tuple of int or None
        Iterations to a connected graph; None where the GCO hit its iteration bound or diverged.
    L_max_m : tuple of float or None
        The largest displacement [m]; None where k* is.
    reason : tuple of str
        Why the iteration stopped ("connected", "max_iterations", "diverged", ...).
    eta_reading : {"swapped", "printed"}
        The reading of eq. (15).
    instance : InstanceHashes
        The hashes of the instance the trial built (:class:`~validation.experiments.base.InstanceHashes`),
        which the report's manifest reads instead of rebuilding it.
    """

    schema_name = "gco_sweep.Record"

    destroyed: int
    n_remaining: int
    swept: str
    grid: tuple[float, ...]
    held: float
    k_star: tuple[int | None, ...]
    L_max_m: tuple[float | None, ...]
    reason: tuple[str, ...]
    eta_reading: str
    instance: InstanceHashes | None = None


_FUNCTIONS = "validation.experiments.gco_sweep"
SPECS = (
    ExperimentSpec("fig7", "Fig. 7", "GCO: k* and L_max versus eta (epsilon = 1)",
                   "k* drops as eta grows; L_max decreases slightly up to eta = 0.3 and grows beyond: eta* = 0.3.",
                   # Version 3: eq. (15) in the settled (swapped) reading. Version 4: one record
                   # for both sweeps, naming its destroyed count.
                   # Version 5: the record stores the hashes of its instance, which the report's manifest reads.
                   f"{_FUNCTIONS}:gco_eta_trial", Record, version="5"),
    ExperimentSpec("fig8", "Fig. 8", "GCO: k* and L_max versus epsilon (eta = 0.3)",
                   "For epsilon in [0, 1.5] k* drops and L_max grows; beyond 1.5 the GCO diverges: epsilon* = 1.",
                   # Version 5: the record stores the hashes of its instance, which the report's manifest reads.
                   f"{_FUNCTIONS}:gco_epsilon_trial", Record, version="5"),
)


def build_trials(profile: str) -> list[Trial]:
    """Every destroyed count x repetition of the profile, once per sweep (Fig. 7, then Fig. 8)."""
    chosen = sizes(profile)
    sweeps = (
        (SPECS[0], {"eta_values": [round(0.1 * i, 2) for i in range(0, 11)], "epsilon": 1.0}),
        (SPECS[1], {"epsilon_values": list(_EPSILONS), "eta": 0.3}),
    )
    return [
        spec.trial({**swarm_parameters(), "destroyed": k, **sweep}, rep)
        for spec, sweep in sweeps
        for k in chosen.hyper_counts
        for rep in range(chosen.hyper_reps)
    ]


def _sweep(parameters: dict[str, Any], seed: int, swept: str, grid: list[float], held: float) -> dict[str, Any]:
    from usnet_opt.hyperparameters import gco_sweep
    from usnet_opt.params import DEFAULT_ETA_READING

    swarm, lost, remaining = one_off_instance(parameters, seed)
    eta_reading = str(parameters.get("eta_reading", DEFAULT_ETA_READING))
    fixed = [held] * len(grid)
    etas, epsilons = (grid, fixed) if swept == "eta" else (fixed, grid)
    results = gco_sweep(remaining, etas, epsilons, max_iterations=int(parameters.get("max_iterations", 2000)),
                        eta_reading=eta_reading)
    return Record(
        instance=InstanceHashes.of(swarm, lost, remaining),
        destroyed=int(parameters["destroyed"]),
        n_remaining=int(len(remaining)),
        swept=swept,
        grid=tuple(grid),
        held=held,
        k_star=tuple(r.k_star for r in results),
        L_max_m=tuple(r.L_max for r in results),
        reason=tuple(str(r.reason) for r in results),
        eta_reading=eta_reading,
    ).to_dict()


def gco_eta_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Fig. 7: k* and L_max of the GCO versus eta at fixed epsilon.

    Parameters
    ----------
    parameters : dict
        ``n_uavs``, ``swarm_seed``, ``destroyed``, ``eta_values``, and optionally ``epsilon``
        (1), ``max_iterations`` (2000) and ``eta_reading`` (the settled reading).
    seed : int
        Draws the destruction.

    Returns
    -------
    dict
        A :class:`Record` with ``swept = "eta"``, as a dict.
    """
    return _sweep(parameters, seed, "eta", [float(v) for v in parameters["eta_values"]], float(parameters.get("epsilon", 1.0)))


def gco_epsilon_trial(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Fig. 8: k* and L_max of the GCO versus epsilon at fixed eta.

    Parameters
    ----------
    parameters : dict
        ``n_uavs``, ``swarm_seed``, ``destroyed``, ``epsilon_values``, and optionally ``eta``
        (0.3), ``max_iterations`` and ``eta_reading``.
    seed : int
        Draws the destruction.

    Returns
    -------
    dict
        A :class:`Record` with ``swept = "epsilon"``, as a dict.
    """
    return _sweep(parameters, seed, "epsilon", [float(v) for v in parameters["epsilon_values"]], float(parameters.get("eta", 0.3)))


#: The experiment's declaration: what the catalogue, the report and the manifest read of it.
EXPERIMENT = Experiment(
    SPECS,
    build_trials,
    order=20,
    instance_kind="one-off",
    figures=("reports.gco_figures:FIGURE_7", "reports.gco_figures:FIGURE_8"),
)
