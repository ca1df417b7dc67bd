"""The authors' fully convolutional network (MSFCN8) and hapdata's variants of it.

The architecture is Pérez-Higueras et al.'s (ICRA 2018; their Keras code), its layers
declared once, as data, in :mod:`hapdata.model.architecture`. Every conv is followed by a
ReLU (the last one too, with the paper's ``relu`` head) and all but the last by dropout
(p = 0.1); padding is 'same'. With one input channel that is 108,161 parameters. Pooling is
2x2 max with stride 2; ``ModelConfig.pool_origin`` says where its windows start (0:
PyTorch/TensorFlow; -1: Keras on Theano, whose 'same' pooling pads one cell before the first
window, which the authors' published weights need). Grid sides must be multiples of 8.

The model builds its convolutions from that layer schedule
(:func:`~hapdata.model.architecture.msfcn8_layers`) and walks it in
:meth:`MSFCN8.forward_modules`; for float32 CPU training :meth:`MSFCN8.forward` hands the
same schedule to the CPU training path (:mod:`hapdata.model.cpu`), which computes the same
function with less memory traffic. ReLU + dropout run fused on CPU in both.

The variants keep the interface: more input channels (multi-channel encodings), a
``sigmoid`` head (the net then returns logits; :meth:`MSFCN8.activate` applies the head), a
``cost`` head (logits too; the activation is a bounded cost map, docs/medirl.md),
wider branches (``coarse_width``, ``fine_width``), and the ``ladder`` architecture (the
coarse branch back to the grid in three steps with skips, :mod:`hapdata.model.architecture`;
:func:`grow_state` starts it from an MSFCN8's weights).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import cast

import torch
import torch.nn.functional as nnf
from torch import nn

from hapdata.model import cpu
from hapdata.model.architecture import (
    LADDER_CONVS,
    AppendInput,
    AppendKept,
    Conv,
    Keep,
    Layer,
    Pool,
    Upsample,
    msfcn8_layers,
)
from hapdata.model.config import COST_RANGE, LOG_COST_RANGE, ModelConfig


def max_pool(x: torch.Tensor, origin: int) -> torch.Tensor:
    """2x2 max pooling, stride 2, windows starting at cell ``origin`` (0 or -1)."""
    if origin == 0:
        return nnf.max_pool2d(x, 2, 2)
    # Theano: one cell of padding before the first window, the extra output cut off.
    h, w = x.shape[-2] // 2, x.shape[-1] // 2
    return nnf.max_pool2d(x, 2, 2, padding=1)[..., :h, :w]


class MSFCN8(nn.Module):
    """The multi-scale FCN; ``forward(x)`` maps ``(N, C, H, W)`` float to ``(N, 1, H, W)``.

    The output is the prediction for the ``relu`` head and logits for the ``sigmoid`` head;
    :meth:`predict_tensor` always gives the prediction (about 0 off the path, 1 on it).
    """

    layers: tuple[Layer, ...]
    """The layer schedule it runs (:func:`~hapdata.model.architecture.msfcn8_layers`)."""

    def __init__(self, config: ModelConfig | None = None) -> None:
        super().__init__()
        self.config = config if config is not None else ModelConfig()
        self.layers = msfcn8_layers(self.config)
        for layer in self.layers:
            if isinstance(layer, Conv):
                self._add_conv(layer)
        self.reset_parameters()

    def _add_conv(self, layer: Conv) -> None:
        # Registered in schedule order under the layer's name ("coarse.0" is entry 0 of the
        # ModuleList "coarse"): the checkpoint keys and the parameters' (and so Adam's
        # state's) order follow the schedule.
        conv = nn.Conv2d(layer.in_channels, layer.out_channels, layer.kernel,
                         padding=layer.kernel // 2)
        branch, dot, index = layer.module.partition(".")
        if not dot:
            self.add_module(branch, conv)
            return
        if branch not in self._modules:
            self.add_module(branch, nn.ModuleList())
        convs = self.get_submodule(branch)
        if not isinstance(convs, nn.ModuleList) or index != str(len(convs)):
            raise ValueError(f"layer {layer.module!r} out of order in the schedule")
        convs.append(conv)

    def reset_parameters(self) -> None:
        """Keras's defaults, as the authors trained with: Glorot-uniform kernels, zero biases.

        (PyTorch's default init shrinks the activations layer by layer; through nine convs
        the relu head then starts dead, all outputs 0 and no gradient.)
        """
        for module in self.modules():
            if isinstance(module, nn.Conv2d):
                nn.init.xavier_uniform_(module.weight)
                if module.bias is not None:
                    nn.init.zeros_(module.bias)

    def conv(self, layer: Conv) -> nn.Conv2d:
        """The module holding ``layer``'s parameters."""
        return cast(nn.Conv2d, self.get_submodule(layer.module))  # built by _add_conv

    def conv_activation(self, layer: Conv, y: torch.Tensor) -> torch.Tensor:
        """``layer``'s activation on its fresh output ``y`` (may reuse ``y``'s memory)."""
        if layer.activation == "relu_dropout":
            return cpu.relu_dropout(y, self.config.dropout, self.training)
        return nnf.relu(y) if self.config.head == "relu" else y

    def pool(self, y: torch.Tensor) -> torch.Tensor:
        """The model's 2x2 pooling (windows from ``config.pool_origin``)."""
        return max_pool(y, self.config.pool_origin)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if cpu.fast_path_applies(x):  # float32 CPU training: same function, less traffic
            return cpu.fast_forward(self, x)
        return self.forward_modules(x)

    def forward_modules(self, x: torch.Tensor) -> torch.Tensor:
        """:meth:`forward` through the modules as declared (every device and precision)."""
        y = x
        kept: dict[str, torch.Tensor] = {}
        for layer in self.layers:
            if isinstance(layer, Conv):
                y = self.conv_activation(layer, self.conv(layer)(y))
            elif isinstance(layer, Pool):
                y = self.pool(y)
            elif isinstance(layer, Upsample):
                y = nnf.interpolate(y, scale_factor=float(layer.factor), mode="nearest")
            elif isinstance(layer, Keep):
                kept[layer.name] = y
            elif isinstance(layer, AppendKept):
                y = torch.cat([y, kept[layer.name]], dim=1)
            elif isinstance(layer, AppendInput):
                y = torch.cat([y, x], dim=1)
        return y

    def activate(self, out: torch.Tensor) -> torch.Tensor:
        """The prediction from :meth:`forward`'s output (identity for the relu head; for the
        cost head the cost map ``1 + COST_RANGE · sigmoid(z − mean z)``, per metre, the mean
        over the grid: bounded, so that the cost never loses its scale, and centred, so that
        the whole map cannot drift into the sigmoid's flat ends, docs/medirl.md; for the
        logcost head ``exp(LOG_COST_RANGE · tanh((z − mean z) / LOG_COST_RANGE))``)."""
        if self.config.head == "relu":
            return out
        if self.config.head == "cost":
            centred = out - out.mean(dim=(-2, -1), keepdim=True)
            return 1.0 + COST_RANGE * torch.sigmoid(centred)
        if self.config.head == "logcost":
            centred = out - out.mean(dim=(-2, -1), keepdim=True)
            return torch.exp(LOG_COST_RANGE * torch.tanh(centred / LOG_COST_RANGE))
        return torch.sigmoid(out)

    def predict_tensor(self, x: torch.Tensor) -> torch.Tensor:
        """``activate(forward(x))``."""
        return self.activate(self(x))


def set_memory_format(model: MSFCN8, channels_last: bool = True) -> MSFCN8:
    """Convert the weights to channels-last (NHWC) or back to contiguous (NCHW), in place."""
    fmt = torch.channels_last if channels_last else torch.contiguous_format
    out: MSFCN8 = model.to(memory_format=fmt)  # type: ignore[call-overload]
    return out


def build_model(config: ModelConfig | None = None) -> MSFCN8:
    """A freshly initialised network (Keras's init, :meth:`MSFCN8.reset_parameters`; seed
    torch first)."""
    return MSFCN8(config)


def grow_state(state: Mapping[str, torch.Tensor], config: ModelConfig
               ) -> dict[str, torch.Tensor]:
    """An MSFCN8's weights ``state`` as the ``ladder`` network ``config`` (the same widths):
    every layer they share as it is, and the ladder's two convs at identity on the upsampled
    features (the centre tap 1 from each channel to itself, 0 on the skips, zero bias), so
    that the ladder starts as the function MSFCN8 computes (:mod:`hapdata.model.architecture`)
    and its training continues MSFCN8's."""
    width = config.coarse_width
    like = state["coarse.0.weight"]
    grown = dict(state)
    for name in LADDER_CONVS:
        weight = torch.zeros(width, 2 * width, 3, 3, dtype=like.dtype)
        channel = torch.arange(width)
        weight[channel, channel, 1, 1] = 1.0
        grown[f"{name}.weight"] = weight
        grown[f"{name}.bias"] = torch.zeros(width, dtype=like.dtype)
    return grown


def parameter_count(model: nn.Module) -> int:
    """Number of trainable parameters."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)
