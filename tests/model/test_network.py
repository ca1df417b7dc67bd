"""MSFCN8: the paper's parameter count, the variants, the pooling origin."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as nnf

from hapdata.errors import ConfigError
from hapdata.model.config import ModelConfig
from hapdata.model.network import (
    MSFCN8,
    build_model,
    grow_state,
    parameter_count,
    set_memory_format,
)


def test_paper_parameter_count() -> None:
    assert parameter_count(build_model()) == 108_161


def test_ladder_parameter_count() -> None:
    # Two 3x3 convs of 2 x 16 -> 16 channels more than the paper's net.
    ladder = build_model(ModelConfig(architecture="ladder"))
    assert parameter_count(ladder) == 108_161 + 2 * (9 * 32 * 16 + 16) == 117_409


@pytest.mark.parametrize("in_channels", [1, 3])
def test_grown_ladder_computes_the_msfcn8_it_grew_from(in_channels: int) -> None:
    torch.manual_seed(0)
    paper = build_model(ModelConfig(in_channels=in_channels)).eval()
    with torch.no_grad():  # non-zero biases too, so that the identity is not a lucky zero
        for p in paper.parameters():
            p.add_(0.05 * torch.randn_like(p))
    config = ModelConfig(in_channels=in_channels, architecture="ladder")
    ladder = build_model(config).eval()
    ladder.load_state_dict(grow_state(paper.state_dict(), config))
    x = torch.rand(2, in_channels, 64, 48)
    with torch.no_grad():
        want = paper(x)
        assert want.abs().max() > 0
        torch.testing.assert_close(ladder(x), want, rtol=0, atol=0)
        fresh = build_model(config).eval()  # not by construction: other weights differ
        assert (fresh(x) - want).abs().max() > 1e-3


def variant_count(c: int, coarse: int = 16, fine: int = 32) -> int:
    """The count by hand: coarse convs, the fine convs on coarse + input channels, 1x1."""
    ks = (3, 5, 7, 7, 9, 9, 9)
    total, c_in = 0, c
    for k in ks:
        total += k * k * c_in * coarse + coarse
        c_in = coarse
    total += 9 * (coarse + c) * fine + fine
    total += 9 * fine * fine + fine
    return total + fine + 1


@pytest.mark.parametrize(("c", "coarse", "fine"), [(1, 16, 32), (4, 16, 32), (1, 24, 48)])
def test_variant_parameter_counts(c: int, coarse: int, fine: int) -> None:
    model = build_model(ModelConfig(in_channels=c, coarse_width=coarse, fine_width=fine))
    assert parameter_count(model) == variant_count(c, coarse, fine)


def test_shapes_and_heads() -> None:
    torch.manual_seed(0)
    x = torch.rand(2, 4, 32, 40)
    relu = build_model(ModelConfig(in_channels=4)).eval()
    out = relu(x)
    assert out.shape == (2, 1, 32, 40)
    assert (out >= 0).all()
    sig = build_model(ModelConfig(in_channels=4, head="sigmoid")).eval()
    p = sig.predict_tensor(x)
    assert ((p > 0) & (p < 1)).all()
    assert torch.equal(p, torch.sigmoid(sig(x)))


def test_channels_last_matches_contiguous() -> None:
    torch.manual_seed(1)
    model = build_model().eval()
    x = torch.rand(1, 1, 48, 48)
    with torch.inference_mode():
        ref = model(x)
        fast = set_memory_format(model)(x.contiguous(memory_format=torch.channels_last))
    torch.testing.assert_close(fast, ref, rtol=1e-5, atol=1e-6)


def test_theano_pool_origin_windows_start_at_minus_one() -> None:
    model = MSFCN8(ModelConfig(pool_origin=-1))
    x = torch.arange(16.0).reshape(1, 1, 4, 4)
    # windows [-1, 0], [1, 2] along each axis (the padding never wins a max)
    want = torch.tensor([[[[0.0, 2.0], [8.0, 10.0]]]])
    assert torch.equal(model.pool(x), want)
    standard = MSFCN8(ModelConfig()).pool(x)
    assert torch.equal(standard, nnf.max_pool2d(x, 2))


def test_keras_init_has_zero_biases() -> None:
    model = build_model()
    for conv in model.modules():
        if isinstance(conv, torch.nn.Conv2d):
            assert conv.bias is not None
            assert not conv.bias.any()


@pytest.mark.parametrize("bad", [{"in_channels": 0}, {"dropout": 1.0}, {"head": "tanh"},
                                 {"pool_origin": 1}])
def test_invalid_model_config(bad: dict[str, object]) -> None:
    with pytest.raises(ConfigError):
        ModelConfig(**bad)  # type: ignore[arg-type]
