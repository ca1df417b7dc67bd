"""The layer schedule: a consistent chain of layers, the checkpoint's keys, the MAC count."""

from __future__ import annotations

import pytest

from hapdata.model.architecture import (
    LADDER_CONVS,
    AppendInput,
    AppendKept,
    Conv,
    Keep,
    Pool,
    Upsample,
    conv_macs,
    msfcn8_layers,
)
from hapdata.model.config import MODEL_DOWNSAMPLE, ModelConfig
from hapdata.model.network import build_model

CONFIGS = [ModelConfig(), ModelConfig(in_channels=5, coarse_width=24, fine_width=48),
           ModelConfig(architecture="ladder"),
           ModelConfig(in_channels=5, coarse_width=24, fine_width=48, architecture="ladder")]


@pytest.mark.parametrize("config", CONFIGS)
def test_layers_chain_and_return_to_the_grid(config: ModelConfig) -> None:
    channels, scale = config.in_channels, 1
    kept: dict[str, tuple[int, int]] = {}  # name -> (scale, channels) when kept
    layers = msfcn8_layers(config)
    for i, layer in enumerate(layers):
        if isinstance(layer, Keep):
            assert layer.name not in kept
            kept[layer.name] = (scale, channels)
        elif isinstance(layer, AppendKept):
            assert kept[layer.name][0] == scale  # a skip joins at its own resolution
            assert isinstance(layers[i + 1], Conv)
            channels += kept.pop(layer.name)[1]
        elif isinstance(layer, Conv):
            assert layer.in_channels == channels, layer
            assert layer.kernel % 2 == 1
            channels = layer.out_channels
        elif isinstance(layer, Pool):
            scale *= 2
        elif isinstance(layer, Upsample):
            assert scale % layer.factor == 0
            scale //= layer.factor
        elif isinstance(layer, AppendInput):
            assert scale == 1  # the input is appended at its own resolution
            assert isinstance(layers[i + 1], Conv)
            channels += config.in_channels
    assert (scale, channels) == (1, 1)
    assert not kept  # every skip is used
    assert 2 ** sum(isinstance(layer, Pool) for layer in layers) == MODEL_DOWNSAMPLE
    last = layers[-1]
    assert isinstance(last, Conv)
    assert last.activation == "head"
    assert all(layer.activation == "relu_dropout" for layer in layers[:-1]
               if isinstance(layer, Conv))


def test_paper_schedule() -> None:
    convs = [layer for layer in msfcn8_layers(ModelConfig()) if isinstance(layer, Conv)]
    assert [(c.kernel, c.out_channels) for c in convs] == [
        (3, 16), (5, 16), (7, 16), (7, 16), (9, 16), (9, 16), (9, 16), (3, 32), (3, 32), (1, 1)]
    assert convs[7].in_channels == 17  # the coarse branch and the grid


def test_checkpoint_keys_follow_the_schedule() -> None:
    # The checkpoint format: ``model.<key>`` of these, and Adam's state in this order.
    names = ([f"coarse.{i}" for i in range(7)] + ["fine.0", "fine.1", "out"])
    want = [f"{n}.{p}" for n in names for p in ("weight", "bias")]
    model = build_model()
    assert list(model.state_dict()) == want
    params = dict(model.named_parameters())
    assert [params[k] for k in want] == list(model.parameters())


def test_ladder_schedule_and_keys() -> None:
    # MSFCN8's layers and keys, and the two convs of the 1/4 and 1/2 steps after the coarse
    # branch: the keys a grown MSFCN8 checkpoint needs and nothing else.
    layers = msfcn8_layers(ModelConfig(architecture="ladder"))
    steps = [(type(layer).__name__, getattr(layer, "factor", getattr(layer, "name", "")))
             for layer in layers if not isinstance(layer, Conv | Pool)]
    assert steps == [("Keep", "1/2"), ("Keep", "1/4"), ("Upsample", 2), ("AppendKept", "1/4"),
                     ("Upsample", 2), ("AppendKept", "1/2"), ("Upsample", 2),
                     ("AppendInput", "")]
    ladder = [layer for layer in layers if isinstance(layer, Conv)
              and layer.module in LADDER_CONVS]
    assert [(c.kernel, c.in_channels, c.out_channels) for c in ladder] == [(3, 32, 16)] * 2
    paper = list(build_model().state_dict())
    keys = list(build_model(ModelConfig(architecture="ladder")).state_dict())
    assert [k for k in keys if k not in paper] == [
        f"{n}.{p}" for n in LADDER_CONVS for p in ("weight", "bias")]
    assert [k for k in keys if k in paper] == paper


def test_ladder_mac_count() -> None:
    # The paper's 737.12 M plus 3x3 convs of 32 -> 16 channels on 50 x 50 and 100 x 100.
    extra = 9 * 32 * 16 * (50 * 50 + 100 * 100)
    assert conv_macs(ModelConfig(architecture="ladder")) == 737_120_000 + extra


def test_paper_mac_count() -> None:
    # 5.76 + 64 + 62.7 + 38.9 (coarse) + 195.8 + 368.6 + 1.3 (fine) million
    assert conv_macs(ModelConfig()) == 737_120_000
