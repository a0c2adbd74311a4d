"""The methods the experiments compare, and the settings CR-MGC and CR-MGCM run under.

CR-MGC and CR-MGCM run under several settings (:data:`METHOD_VARIANTS`), each under its own trial
*label*: the registered method's name, then a setting suffix. Every record carries its label
beside the registered ``method``; trials of several methods (Fig. 12, the gap study) key them by
label and name the registered method of each label that is not one in ``method_names``.

=========================  ========================================================================
label                      what runs
=========================  ========================================================================
``crmgc``                  the toolkit's default (GCN preset ``fair``), random initialisation
``crmgc-meta``             ``fair`` from the shipped meta initialisation (``meta_store="shipped"``)
``crmgc-paper``            the paper's settings: preset ``paper`` (M = 50) + the shipped meta init.
``crmgc-reference-code``   the authors' code's settings: preset ``reference-code``, random init.
``crmgcm``, ``-glob``      Algorithm 3 as printed, planner ``fair``
``crmgcm-paper``, ...      Algorithm 3, planner as ``crmgc-paper``
``crmgcm-published``, ...  the authors' comparison code in full: ``variant="published"``, planner
                           preset ``reference-code``, ghost relays in the monitoring mechanism
=========================  ========================================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from validation.experiments.profiles import sizes

__all__ = [
    "MethodVariant",
    "METHOD_VARIANTS",
    "COMPARED_METHODS",
    "GENERAL_METHODS",
    "CRMGC_LABELS",
    "CRMGCM_SETTINGS",
    "GCN_SETTING_LABELS",
    "ONE_OFF_LABELS",
    "FIELD_LABELS",
    "FIELD_METHODS",
    "REFERENCE_LABELS",
    "SETTING_NAMES",
    "DEFAULT_SETTING_NAME",
    "SHIPPED_META_STORE",
    "labelled",
    "method_options",
    "options_by_label",
    "crmgc_label",
    "gcn_setting",
    "check_method_labels",
    "COMPARISON_EXPERIMENTS",
]


#: The six algorithms of the paper's comparisons, for one-off UEDs (Fig. 11) ...
COMPARED_METHODS = ("crmgc", "gcn2017", "hero", "sidr", "csds", "cen")
#: ... and for general UEDs (Figs. 13-16), where CR-MGC runs as CR-MGCM (monitoring) and
#: CR-MGCM_glob (global information).
GENERAL_METHODS = ("crmgcm", "gcn2017", "hero", "sidr", "csds", "cen")

#: ``meta_store`` value of CR-MGC that loads the meta initialisation shipped with the package
#: (``usnet_opt.gcn.store.SHIPPED``, spelled out so that building trials does not import torch).
SHIPPED_META_STORE = "shipped"


@dataclass(frozen=True)
class MethodVariant:
    """One setting of a registered method, run under its own trial label.

    Attributes
    ----------
    label : str
        The trial label: ``method`` itself for the toolkit's default, else ``method-SETTING``
        (:data:`SETTING_NAMES` names each setting).
    method : str
        The registered method (``usnet_opt.methods.registry``).
    options : dict
        Constructor options on top of the profile's sizes.
    monitoring_options : dict, optional
        Options of the monitoring mechanism (used only with ``information="monitoring"``).
    setting : {"default", "meta", "paper", "reference-code", "published"}
        The label's setting suffix ("default" for the bare method name).
    """

    label: str
    method: str
    options: dict[str, Any] = field(default_factory=dict)
    monitoring_options: dict[str, Any] | None = None
    setting: str = "default"


def _variant(method: str, setting: str, options: dict[str, Any], monitoring: dict[str, Any] | None = None) -> MethodVariant:
    label = method if setting == "default" else f"{method}-{setting}"
    return MethodVariant(label, method, options, monitoring, setting)


_PAPER = {"preset": "paper", "meta_store": SHIPPED_META_STORE}
# The authors' comparison code in full: its CR-MGCM behaviour, its GCN settings and its
# monitoring mechanism, in which destroyed UAVs still relay broadcasts.
_PUBLISHED = {"variant": "published", "preset": "reference-code"}

#: Every variant by label. A planner's label doubles as the key of its trials' records.
METHOD_VARIANTS: dict[str, MethodVariant] = {
    variant.label: variant
    for variant in (
        _variant("crmgc", "default", {}),
        _variant("crmgc", "meta", {"meta_store": SHIPPED_META_STORE}),
        _variant("crmgc", "paper", dict(_PAPER)),
        _variant("crmgc", "reference-code", {"preset": "reference-code"}),
        *(
            variant
            for method in ("crmgcm", "crmgcm-glob")
            for variant in (
                _variant(method, "default", {}),
                _variant(method, "paper", dict(_PAPER)),
                _variant(method, "published", dict(_PUBLISHED), {"ghost_relays": True}),
            )
        ),
    )
}
#: The CR-MGC labels of the one-off comparisons (Figs. 11, 12, 17 and the gap study).
CRMGC_LABELS = ("crmgc", "crmgc-meta", "crmgc-paper", "crmgc-reference-code")
#: The settings under which CR-MGCM and CR-MGCM_glob run in Figs. 13-16.
CRMGCM_SETTINGS = ("default", "paper", "published")
#: The two GCN settings of Figs. 9 and 10: the paper's and the authors' code's.
GCN_SETTING_LABELS = ("crmgc-paper", "crmgc-reference-code")
#: The labels of the one-off comparisons: the paper's six with CR-MGC under every setting.
ONE_OFF_LABELS = (*CRMGC_LABELS, *COMPARED_METHODS[1:])
#: Our reference planners in the one-off sweep (Fig. 11), not compared in the paper: the report
#: draws them as dashed reference lines.
REFERENCE_LABELS = ("gco", "mst-socp")
#: The field's newer methods (issue 15), compared with CR-MGC apart from the paper's own five.
FIELD_METHODS = ("mdsg-gc", "mdsg-apf", "demd")
#: What the setting suffix of a label adds to its method's display name (the report's "CR-MGC
#: (paper settings)"): a label is the registered method's name (the toolkit's default), or
#: ``NAME-SETTING`` for one of these settings.
SETTING_NAMES = {
    "meta": "meta",
    "paper": "paper settings",
    "reference-code": "authors' code settings",
    "published": "authors' code",
}
#: The display name of a bare method name's setting, where a text names the setting itself.
DEFAULT_SETTING_NAME = "toolkit default"
#: The field's newer methods (issue 15) in the one-off sweep and the gap study of each profile:
#: all three in the paper profile; in the quick one only MDSG-APF, whose flight takes a fraction
#: of a second (a plan of MDSG-GC or DEMD trains a GCN for 5-30 s).
FIELD_LABELS: dict[str, tuple[str, ...]] = {"quick": ("mdsg-apf",), "paper": FIELD_METHODS}


def method_options(profile: str, method: str) -> dict[str, Any]:
    """The profile's options of a registered method (GCN-2017's on-line steps; {} for the others)."""
    return dict(sizes(profile).gcn2017) if method == "gcn2017" else {}


def labelled(profile: str, label: str) -> tuple[str, dict[str, Any]]:
    """(registered method, options) of a label: a variant of :data:`METHOD_VARIANTS` or a bare method.

    Examples
    --------
    >>> labelled("quick", "crmgc-paper")
    ('crmgc', {'preset': 'paper', 'meta_store': 'shipped'})
    >>> labelled("quick", "gcn2017")
    ('gcn2017', {'episodes': 25})
    """
    variant = METHOD_VARIANTS.get(label)
    if variant is None:
        return label, method_options(profile, label)
    return variant.method, {**method_options(profile, variant.method), **variant.options}


def options_by_label(profile: str, labels: tuple[str, ...]) -> tuple[dict[str, Any], dict[str, str]]:
    """Options by label, and the registered method of each label that is not a method's name
    (the ``methods`` / ``planners`` and ``method_names`` parameters of Fig. 12 and the gap study)."""
    options, names = {}, {}
    for label in labels:
        method, options[label] = labelled(profile, label)
        if method != label:
            names[label] = method
    return options, names


def crmgc_label(preset: str) -> str:
    """The CR-MGC label of a GCN preset: ``crmgc`` for the default ``fair``, else ``crmgc-PRESET``.

    Examples
    --------
    >>> crmgc_label("fair"), crmgc_label("reference-code")
    ('crmgc', 'crmgc-reference-code')
    """
    return "crmgc" if preset == "fair" else f"crmgc-{preset}"


def gcn_setting(label: str) -> tuple[str, dict[str, Any]]:
    """(GCN preset, other options) of a CR-MGC label: the settings of Figs. 9 and 10.

    Examples
    --------
    >>> gcn_setting("crmgc-paper")
    ('paper', {'meta_store': 'shipped'})
    """
    options = dict(METHOD_VARIANTS[label].options)
    return options.pop("preset", "fair"), options


def check_method_labels(labels: Any, owner: str = "campaign_trials", *, parameter: str = "methods") -> tuple[str, ...] | None:
    """``labels`` as a tuple if each is a registered method (the core's, the solvers' or an
    installed package's, see :mod:`usnet_opt.methods.registry`) or a label of
    :data:`METHOD_VARIANTS`; None stays None.

    Raises
    ------
    InvalidParameterError
        For a string instead of a list, an empty list or an unknown name; the message lists
        the known ones (and names the CLI option when ``parameter`` is one, e.g. ``--method``).

    Examples
    --------
    >>> check_method_labels(["cen", "crmgc-paper"])
    ('cen', 'crmgc-paper')
    """
    from usnet_opt.errors import InvalidParameterError, argument_message
    from usnet_opt.methods.registry import available_methods

    if labels is None:
        return None
    known = sorted({*available_methods(), *METHOD_VARIANTS})
    if isinstance(labels, str) or not list(labels):
        raise InvalidParameterError(
            argument_message(parameter, owner, f"a non-empty list of method names or labels from {known}", labels)
        )
    chosen = tuple(dict.fromkeys(labels))
    unknown = [label for label in chosen if label not in known]
    if unknown:
        raise InvalidParameterError(argument_message(parameter, owner, f"method names or labels from {known}", unknown))
    return chosen


def __getattr__(name: str) -> Any:
    # The experiments that compare methods are declared by their modules now
    # (``Experiment.compares_methods``); the old constant reads them, with a warning.
    if name == "COMPARISON_EXPERIMENTS":
        import warnings

        from validation.experiments.catalogue import comparison_experiments

        warnings.warn("COMPARISON_EXPERIMENTS is deprecated: use validation.experiments.catalogue.comparison_experiments()",
                      DeprecationWarning, stacklevel=2)
        return comparison_experiments()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
