"""The GCN of CR-MGC: layers, model, loss, on-line training, meta-learning and the parameter store.

Importing this package imports torch. The submodules:

* :mod:`~usnet_opt.gcn.presets` -- ``paper`` and ``reference-code`` settings;
* :mod:`~usnet_opt.gcn.layers` -- the graph-convolution layer and the propagation matrices;
* :mod:`~usnet_opt.gcn.model` -- the Q-layer network and its output maps;
* :mod:`~usnet_opt.gcn.loss` -- tau (C^Q - 1) + max displacement, and connectivity surrogates;
* :mod:`~usnet_opt.gcn.online` -- Algorithm 2's on-line training (:func:`train_online`);
* :mod:`~usnet_opt.gcn.meta` -- meta-learning (eqs. support_set_update / query_set_update);
* :mod:`~usnet_opt.gcn.store` -- safetensors + JSON manifest store of meta parameters.
"""

from usnet_opt.gcn.layers import GraphConvolution, gco_propagation, kipf_welling_propagation
from usnet_opt.gcn.loss import LossTerms, restoration_loss
from usnet_opt.gcn.meta import MetaTrainingResult, meta_train, meta_train_range, online_curves, pretrain
from usnet_opt.gcn.model import GCN, build_model
from usnet_opt.gcn.online import OnlineResult, prepare_propagation, train_online
from usnet_opt.gcn.presets import DEFAULT_WIDTH, GCN_PRESETS, REFERENCE_WIDTH, GCNSettings, gcn_settings
from usnet_opt.gcn.store import MetaStore

__all__ = [
    "GraphConvolution", "gco_propagation", "kipf_welling_propagation",
    "LossTerms", "restoration_loss",
    "MetaTrainingResult", "meta_train", "meta_train_range", "online_curves", "pretrain",
    "GCN", "build_model",
    "OnlineResult", "prepare_propagation", "train_online",
    "DEFAULT_WIDTH", "GCN_PRESETS", "REFERENCE_WIDTH", "GCNSettings", "gcn_settings",
    "MetaStore",
]
