"""The authors' fully convolutional network (MSFCN8) and hapdata's variants of it.

Architecture (Pérez-Higueras et al., ICRA 2018; their Keras code), for ``C`` input channels::

    coarse: conv3x3(16) -> pool -> conv5x5(16) -> pool -> conv7x7(16) x2 -> pool
            -> conv9x9(16) x3 -> upsample x8 (nearest)
    fine:   concat(coarse, input) -> conv3x3(32) x2 -> conv1x1(1)

Every conv is followed by a ReLU (the last one too, with the paper's ``relu`` head) and all
but the last by dropout (p = 0.1; fused with the ReLU on CPU, :mod:`hapdata.train.dropout`);
padding is 'same'. With ``C = 1`` that is 108,161
parameters. Pooling is 2x2 max with stride 2; ``ModelConfig.pool_origin`` says where its
windows start (0: PyTorch/TensorFlow; -1: Keras on Theano, whose 'same' pooling pads one cell
before the first window, which the authors' published weights need). Grid sides must be
multiples of 8.

The variants keep the interface: more input channels (multi-channel encodings), a
``sigmoid`` head (the net then returns logits; :meth:`MSFCN8.activate` applies the head),
wider branches (``coarse_width``, ``fine_width``).
"""

from __future__ import annotations

import torch
import torch.nn.functional as nnf
from torch import nn

from hapdata.train import fastpath
from hapdata.train.config import MODEL_DOWNSAMPLE, ModelConfig
from hapdata.train.dropout import relu_dropout

COARSE_KERNELS = (3, 5, 7, 7, 9, 9, 9)
"""Kernel sizes of the coarse branch's convs, in order."""
POOL_AFTER = (0, 1, 3)
"""Indices of the coarse convs followed by a 2x2 pooling."""
FINE_KERNELS = (3, 3)


class MSFCN8(nn.Module):
    """The multi-scale FCN; ``forward(x)`` maps ``(N, C, H, W)`` float to ``(N, 1, H, W)``.

    The output is the prediction for the ``relu`` head and logits for the ``sigmoid`` head;
    :meth:`predict_tensor` always gives the prediction (about 0 off the path, 1 on it).
    """

    def __init__(self, config: ModelConfig | None = None) -> None:
        super().__init__()
        self.config = config if config is not None else ModelConfig()
        cfg = self.config
        coarse: list[nn.Conv2d] = []
        channels = cfg.in_channels
        for k in COARSE_KERNELS:
            coarse.append(nn.Conv2d(channels, cfg.coarse_width, k, padding=k // 2))
            channels = cfg.coarse_width
        self.coarse = nn.ModuleList(coarse)
        channels = cfg.coarse_width + cfg.in_channels
        fine: list[nn.Conv2d] = []
        for k in FINE_KERNELS:
            fine.append(nn.Conv2d(channels, cfg.fine_width, k, padding=k // 2))
            channels = cfg.fine_width
        self.fine = nn.ModuleList(fine)
        self.out = nn.Conv2d(channels, 1, 1)
        self.reset_parameters()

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

    def _pool(self, x: torch.Tensor) -> torch.Tensor:
        if self.config.pool_origin == 0:
            return nnf.max_pool2d(x, 2, 2)
        # Theano: one cell of padding before the first window, the extra output cut off.
        h, w = x.shape[-2] // 2, x.shape[-1] // 2
        return nnf.max_pool2d(x, 2, 2, padding=1)[..., :h, :w]

    def _act(self, x: torch.Tensor) -> torch.Tensor:
        return relu_dropout(x, self.config.dropout, self.training)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if fastpath.applies(x):  # CPU training: same function, less memory traffic
            return fastpath.forward(self, x)
        return self.forward_modules(x)

    def forward_modules(self, x: torch.Tensor) -> torch.Tensor:
        """:meth:`forward` through the modules as declared (every device and precision)."""
        y = x
        for i, conv in enumerate(self.coarse):
            y = self._act(conv(y))
            if i in POOL_AFTER:
                y = self._pool(y)
        y = nnf.interpolate(y, scale_factor=float(MODEL_DOWNSAMPLE), mode="nearest")
        y = torch.cat([y, x], dim=1)
        for conv in self.fine:
            y = self._act(conv(y))
        y = self.out(y)
        return nnf.relu(y) if self.config.head == "relu" else y

    def activate(self, out: torch.Tensor) -> torch.Tensor:
        """The prediction from :meth:`forward`'s output (identity for the relu head)."""
        return out if self.config.head == "relu" else torch.sigmoid(out)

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


def parameter_count(model: nn.Module) -> int:
    """Number of trainable parameters."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


def conv_macs(config: ModelConfig, rows: int = 200, cols: int = 200) -> int:
    """Multiply-accumulates of all convolutions for one ``rows x cols`` grid, forward pass.

    Counted analytically: each conv costs ``out_h * out_w * k * k * c_in * c_out``. Poolings,
    activations and the upsampling (no multiplies) are left out. The paper's net on a 200 x
    200 grid: 737 M MACs (1.47 GFLOP).
    """
    total = 0
    h, w = rows, cols
    c_in = config.in_channels
    for i, k in enumerate(COARSE_KERNELS):
        total += h * w * k * k * c_in * config.coarse_width
        c_in = config.coarse_width
        if i in POOL_AFTER:
            h, w = h // 2, w // 2
    c_in = config.coarse_width + config.in_channels
    for k in FINE_KERNELS:
        total += rows * cols * k * k * c_in * config.fine_width
        c_in = config.fine_width
    total += rows * cols * c_in * 1
    return total
