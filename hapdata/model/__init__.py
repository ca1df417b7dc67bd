"""hapdata.model: what a model is, its files, and loading it to predict.

The layer below training that every user of a model goes through: plan, eval, inspect,
export, ensembles, ``train --init-from``, irl and the pipeline. It holds the network
definitions (:mod:`~hapdata.model.architecture`, :mod:`~hapdata.model.network`), the
checkpoint format (:mod:`~hapdata.model.checkpoint`), the authors' published Keras files
(:mod:`~hapdata.model.published`), the shipped weights (:mod:`~hapdata.model.pretrained`),
ensembles (:mod:`~hapdata.model.ensemble`), the predictor (:mod:`~hapdata.model.predictor`),
ONNX export (:mod:`~hapdata.model.onnx_export`) and the learned social cost of an IRL run
(:mod:`~hapdata.model.social`).

This ``__init__`` is torch-free, and so are :mod:`~hapdata.model.config`,
:mod:`~hapdata.model.pretrained` and :mod:`~hapdata.model.social`: asking what a model is
costs no torch import. The modules that run a network import torch; callers outside the
model and train layers import them lazily, when a network is actually loaded.
"""

from hapdata.model.config import COST_HEADS, HEADS, Head, ModelConfig
from hapdata.model.pretrained import PRETRAINED_PREFIX, pretrained_names

__all__ = ["COST_HEADS", "HEADS", "PRETRAINED_PREFIX", "Head", "ModelConfig",
           "pretrained_names"]
