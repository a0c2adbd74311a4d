"""Every experiment of the report, and the campaign of a profile.

Nothing here lists the experiments: :func:`declarations` finds every module of this package
that declares an ``EXPERIMENT`` (:class:`~validation.experiments.base.Experiment`), and
:func:`register_experiment` adds one declared elsewhere (a plug-in, a test); the declarations'
``order`` is the report's. Adding an experiment is adding its module (and its test).

The experiments today, in the report's order, with their trial counts in the quick and the
paper profile:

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

import importlib
import pkgutil
from collections.abc import Iterable, Sequence
from typing import Any

from usnet_opt.campaign import Trial
from usnet_opt.errors import InvalidParameterError, argument_message
from validation.experiments.base import Experiment, ExperimentRecord, ExperimentSpec
from validation.experiments.profiles import check_profile
from validation.experiments.variants import check_method_labels

__all__ = [
    "EXPERIMENTS",
    "declarations",
    "declaration_of",
    "comparison_experiments",
    "register_experiment",
    "unregister_experiment",
    "experiment_names",
    "experiment_spec",
    "record_type",
    "check_experiment_names",
    "campaign_trials",
    "trial_registry",
]

#: Declarations added from outside the package (a plug-in, a test), by :func:`register_experiment`.
_REGISTERED: list[Experiment] = []


def _package_declarations() -> list[Experiment]:
    """The ``EXPERIMENT`` of every module of this package that has one (imported once, cached by
    Python's module cache); nothing lists them."""
    import validation.experiments as package

    found = []
    for info in pkgutil.iter_modules(package.__path__):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{package.__name__}.{info.name}")
        declaration = getattr(module, "EXPERIMENT", None)
        if isinstance(declaration, Experiment):
            found.append(declaration)
    return found


_PACKAGE: list[Experiment] | None = None


def declarations() -> tuple[Experiment, ...]:
    """Every experiment's declaration (the package's modules' and the registered ones), in the
    report's order (:attr:`Experiment.order`)."""
    global _PACKAGE
    if _PACKAGE is None:
        _PACKAGE = _package_declarations()
    return tuple(sorted((*_PACKAGE, *_REGISTERED), key=lambda declaration: declaration.order))


def register_experiment(declaration: Experiment) -> Experiment:
    """Add an experiment declared outside this package (a plug-in, a test) to the catalogue: its
    trials join every profile's campaign, and the report, the manifest and the per-instance tables
    show its records as they show the package's own.

    Parameters
    ----------
    declaration : Experiment

    Returns
    -------
    Experiment
        ``declaration``, so that a module can write ``EXPERIMENT = register_experiment(Experiment(...))``.

    Raises
    ------
    InvalidParameterError
        If ``declaration`` is not an :class:`Experiment` or one of its names is already taken.
    """
    if not isinstance(declaration, Experiment):
        raise InvalidParameterError(argument_message("declaration", "register_experiment", "an Experiment", declaration))
    taken = sorted(set(declaration.names) & {name for known in declarations() for name in known.names})
    if taken and declaration not in _REGISTERED:
        raise InvalidParameterError(
            argument_message("declaration", "register_experiment", "an experiment whose names are not taken", taken)
        )
    if declaration not in _REGISTERED:
        _REGISTERED.append(declaration)
    return declaration


def unregister_experiment(declaration: Experiment) -> None:
    """Take a declaration that :func:`register_experiment` added out of the catalogue again (a no-op
    for one it did not add)."""
    if declaration in _REGISTERED:
        _REGISTERED.remove(declaration)


def _specs() -> tuple[ExperimentSpec, ...]:
    return tuple(spec for declaration in declarations() for spec in declaration.specs)


def _by_name() -> dict[str, ExperimentSpec]:
    return {spec.name: spec for spec in _specs()}


def __getattr__(name: str) -> Any:
    # EXPERIMENTS follows the registrations, so it is computed when read.
    if name == "EXPERIMENTS":
        return _specs()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def declaration_of(name: str) -> Experiment:
    """The declaration of the module that runs experiment ``name`` (checked)."""
    check_experiment_names([name], "declaration_of")
    return next(declaration for declaration in declarations() if name in declaration.names)


def comparison_experiments() -> tuple[str, ...]:
    """The experiments that compare methods (``Experiment.compares_methods``), which
    ``campaign_trials(methods=...)`` restricts.

    Examples
    --------
    >>> comparison_experiments()
    ('fig11', 'fig12', 'fig15_16', 'gaps', 'morphica')
    """
    return tuple(name for declaration in declarations() for name in declaration.comparisons)


def experiment_names() -> list[str]:
    """The experiments' names, in the report's order (the values ``usnet-opt report --only`` takes)."""
    return list(_by_name())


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
    known = _by_name()
    unknown = [name for name in chosen if name not in known]
    if unknown:
        raise InvalidParameterError(argument_message(parameter, owner, f"experiment names from {experiment_names()}", unknown))
    return chosen


def experiment_spec(name: str) -> ExperimentSpec:
    """The spec of one experiment (checked)."""
    check_experiment_names([name], "experiment_spec")
    return _by_name()[name]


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
        labels. The comparisons (:func:`comparison_experiments`)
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
        chosen = list(comparison_experiments())
    trials = []
    for declaration in declarations():
        if chosen is None or set(declaration.names) & set(chosen):
            built = declaration.trials(profile, labels)
            trials.extend(trial for trial in built if chosen is None or trial.experiment in chosen)
    return trials


def trial_registry() -> dict[str, str]:
    """Experiment name -> trial function path, for :func:`usnet_opt.campaign.run_campaign`."""
    return {spec.name: spec.function for spec in _specs()}
