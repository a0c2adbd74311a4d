"""The paper's experiments (Sec. V), the optimality-gap study and the claims ledger, as campaigns.

One experiment, one module: each holds its trial builder ``build_trials(profile)``, its trial
function, the frozen ``Record`` its trials store, and the ``EXPERIMENT`` that declares all of it
with its report figures, section and instance kind (:mod:`validation.experiments.base`). The
catalogue finds the modules itself: adding an experiment is adding its module (and its test).

* :mod:`~validation.experiments.virtual_clusters` -- Fig. 6;
* :mod:`~validation.experiments.gco_sweep` -- Figs. 7 and 8;
* :mod:`~validation.experiments.meta_learning` -- Fig. 9;
* :mod:`~validation.experiments.online_curves` -- Fig. 10;
* :mod:`~validation.experiments.one_off` -- Figs. 11 and 17;
* :mod:`~validation.experiments.single_destruction` -- Fig. 12;
* :mod:`~validation.experiments.general_ued` -- Figs. 13-16;
* :mod:`~validation.experiments.gap_study` -- the optimality gaps (ours);
* :mod:`~validation.experiments.claims` -- the claims ledger.

Shared by them: :mod:`~validation.experiments.profiles` (the quick and paper sizes, the initial
swarm and the one-off destruction) and :mod:`~validation.experiments.variants` (the methods
compared and the settings of CR-MGC and CR-MGCM). :mod:`~validation.experiments.catalogue` lists
every experiment and builds a profile's campaign.
"""

from typing import Any

from validation.experiments.base import (
    Experiment,
    ExperimentRecord,
    ExperimentSpec,
    InstanceHashes,
    RecordSchemaError,
    ReportSection,
)
from validation.experiments.catalogue import (
    campaign_trials,
    check_experiment_names,
    comparison_experiments,
    declaration_of,
    declarations,
    experiment_names,
    experiment_spec,
    record_type,
    register_experiment,
    trial_registry,
    unregister_experiment,
)
from validation.experiments.profiles import PROFILES
from validation.experiments.variants import COMPARED_METHODS, METHOD_VARIANTS, MethodVariant

__all__ = [
    "COMPARED_METHODS",
    "EXPERIMENTS",
    "Experiment",
    "ExperimentRecord",
    "ExperimentSpec",
    "InstanceHashes",
    "METHOD_VARIANTS",
    "MethodVariant",
    "PROFILES",
    "RecordSchemaError",
    "ReportSection",
    "campaign_trials",
    "check_experiment_names",
    "comparison_experiments",
    "declaration_of",
    "declarations",
    "experiment_names",
    "experiment_spec",
    "record_type",
    "register_experiment",
    "trial_registry",
    "unregister_experiment",
]


def __getattr__(name: str) -> Any:
    # Every experiment's spec, in the report's order; computed when read, so that it follows
    # register_experiment.
    if name == "EXPERIMENTS":
        from validation.experiments import catalogue

        return catalogue.EXPERIMENTS
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
