"""Declarative specs of the paper's experiments and their trial functions."""

from validation.experiments.specs import (
    COMPARED_METHODS,
    METHOD_VARIANTS,
    PROFILES,
    ExperimentSpec,
    MethodVariant,
    campaign_trials,
    experiment_specs,
    trial_registry,
)

__all__ = [
    "COMPARED_METHODS",
    "METHOD_VARIANTS",
    "PROFILES",
    "ExperimentSpec",
    "MethodVariant",
    "campaign_trials",
    "experiment_specs",
    "trial_registry",
]
