"""MSFCN8's layer schedule: the network declared once, as data.

The authors' network (Pérez-Higueras et al., ICRA 2018), for ``C`` input channels::

    coarse: conv3x3(16) -> pool -> conv5x5(16) -> pool -> conv7x7(16) x2 -> pool
            -> conv9x9(16) x3 -> upsample x8 (nearest)
    fine:   concat(coarse, input) -> conv3x3(32) x2 -> conv1x1(1)

hapdata's ``ladder`` architecture keeps both branches and replaces the one x8 step by three
x2 steps, the first two each followed by a 3x3 conv on the upsampled features and the
coarse branch's own features of that scale (kept after the 5x5 conv at 1/2 and the second
7x7 at 1/4, as a U-Net's skips)::

    ... conv9x9(16) x3 -> upsample x2 -> concat(·, 1/4 features) -> conv3x3(16)
        -> upsample x2 -> concat(·, 1/2 features) -> conv3x3(16) -> upsample x2 -> fine

The paper's single step paints each 1/8 cell as an 8 x 8 block, which the fine branch's two
3x3 convs (a 5 x 5 window) can only soften at the block edges; the ladder lets the path's
shape be refined at 1/4 and 1/2, where the obstacles and people of the coarse features are
still sharp. With its two new convs at identity
(:func:`~hapdata.model.network.grow_state`) it computes MSFCN8's
function exactly (nearest x2 three times is nearest x8, and the features are non-negative
after their ReLU), so it can start from MSFCN8's weights.

:func:`msfcn8_layers` lists the layers of the authors' network (and of hapdata's variants,
by :class:`~hapdata.train.config.ModelConfig` field) in the order they run. Everything else
walks that tuple: :class:`~hapdata.model.network.MSFCN8` builds its convolutions from it and
runs it through the modules (:meth:`~hapdata.model.network.MSFCN8.forward_modules`), the CPU
training path (:mod:`hapdata.model.cpu.fastpath`) runs the same tuple with other kernels,
and :func:`conv_macs` counts its arithmetic. No torch here: a layer is a frozen record.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from hapdata.model.config import MODEL_DOWNSAMPLE, ModelConfig

Activation = Literal["relu_dropout", "head"]


@dataclass(frozen=True)
class Conv:
    """A stride-1 'same' convolution with a bias, then its activation."""

    module: str
    """Dotted name of its ``nn.Conv2d`` in the model (``coarse.0``, ``out``): a checkpoint
    stores its parameters as ``model.<module>.weight`` and ``.bias``."""
    kernel: int
    """Side of the square, odd kernel (padding ``kernel // 2``)."""
    in_channels: int
    """Channels it reads."""
    out_channels: int
    """Filters, the channels it writes."""
    activation: Activation
    """``relu_dropout``: ReLU, then dropout with ``ModelConfig.dropout`` in training;
    ``head``: the head's activation (``ModelConfig.head``: ReLU, or none for logits)."""


@dataclass(frozen=True)
class Pool:
    """2x2 max pooling, stride 2; ``ModelConfig.pool_origin`` says where its windows start."""


@dataclass(frozen=True)
class Upsample:
    """Nearest-neighbour upsampling along both axes."""

    factor: int
    """Each cell becomes a ``factor x factor`` block."""


@dataclass(frozen=True)
class Keep:
    """The current features kept, under ``name``, for an :class:`AppendKept` further on
    (the ladder's skips)."""

    name: str


@dataclass(frozen=True)
class AppendKept:
    """The features kept under ``name`` (of the same resolution) appended after the current
    channels; a :class:`Conv` that reads both follows it."""

    name: str


@dataclass(frozen=True)
class AppendInput:
    """The network's input appended after the current channels (the paper's concatenation
    with the input grid); a :class:`Conv` that reads both follows it."""


Layer = Conv | Pool | Upsample | Keep | AppendKept | AppendInput

LADDER_CONVS = ("ladder.0", "ladder.1")
"""The ladder's own convs (at 1/4 and at 1/2), the ones MSFCN8 has not
(:func:`~hapdata.model.network.grow_state`)."""


def msfcn8_layers(config: ModelConfig) -> tuple[Layer, ...]:
    """The layers of the network ``config`` describes, in order (the paper's MSFCN8 by
    default: a coarse branch of seven convs and three poolings, upsampled x8 back to the
    grid, the grid appended, and a fine branch of two 3x3 convs and the 1x1 output conv; the
    ``ladder`` architecture: the module docstring)."""
    c, coarse, fine = config.in_channels, config.coarse_width, config.fine_width

    def coarse_conv(i: int, kernel: int) -> Conv:
        return Conv(f"coarse.{i}", kernel, c if i == 0 else coarse, coarse, "relu_dropout")

    ladder = config.architecture == "ladder"
    keep_half: tuple[Layer, ...] = (Keep("1/2"),) if ladder else ()
    keep_quarter: tuple[Layer, ...] = (Keep("1/4"),) if ladder else ()
    if ladder:  # back to the grid in three x2 steps, refined at 1/4 and 1/2
        up: tuple[Layer, ...] = (
            Upsample(2), AppendKept("1/4"),
            Conv(LADDER_CONVS[0], 3, 2 * coarse, coarse, "relu_dropout"),
            Upsample(2), AppendKept("1/2"),
            Conv(LADDER_CONVS[1], 3, 2 * coarse, coarse, "relu_dropout"),
            Upsample(2))
    else:
        up = (Upsample(MODEL_DOWNSAMPLE),)  # back to the grid: 3 poolings are 2**3
    return (
        coarse_conv(0, 3), Pool(),
        coarse_conv(1, 5), *keep_half, Pool(),
        coarse_conv(2, 7), coarse_conv(3, 7), *keep_quarter, Pool(),
        coarse_conv(4, 9), coarse_conv(5, 9), coarse_conv(6, 9),
        *up,
        AppendInput(),
        Conv("fine.0", 3, coarse + c, fine, "relu_dropout"),
        Conv("fine.1", 3, fine, fine, "relu_dropout"),
        Conv("out", 1, fine, 1, "head"),
    )


def conv_macs(config: ModelConfig, rows: int = 200, cols: int = 200) -> int:
    """Multiply-accumulates of all convolutions for one ``rows x cols`` grid, forward pass.

    Counted analytically over :func:`msfcn8_layers`: each conv costs ``out_h * out_w * k *
    k * c_in * c_out``. Poolings, activations and the upsampling (no multiplies) are left
    out. The paper's net on a 200 x 200 grid: 737 M MACs (1.47 GFLOP).
    """
    total = 0
    h, w = rows, cols
    for layer in msfcn8_layers(config):
        if isinstance(layer, Conv):
            total += h * w * layer.kernel**2 * layer.in_channels * layer.out_channels
        elif isinstance(layer, Pool):
            h, w = h // 2, w // 2
        elif isinstance(layer, Upsample):
            h, w = h * layer.factor, w * layer.factor
    return total
