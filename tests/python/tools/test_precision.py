# SPDX-License-Identifier: Apache-2.0
"""rarm_ref.precision: the model's products stay exactly float32 by default, and inside
products(torch.bfloat16) they run on bfloat16 operands with results close to float32."""
import pytest
import torch

import make_tiny_model
from rarm_ref import precision
from rarm_ref.model import RarmModel


def tiny_model_and_clips():
    torch.manual_seed(0)
    model = RarmModel(make_tiny_model.TINY)
    make_tiny_model.randomize(model, 3)
    cfg = make_tiny_model.TINY
    clips = torch.rand(4, cfg.clip_length, 3, cfg.image_size, cfg.image_size)
    return model.eval(), clips


def scores(model: RarmModel, clips: torch.Tensor) -> torch.Tensor:
    n, T = clips.shape[:2]
    pooled = model.encode_frames(clips.flatten(0, 1)).unflatten(0, (n, T))
    x = model.encode_clips(pooled)
    return model.comparator.score_matrix(x, x)


def test_default_products_are_the_plain_float32_ones():
    x, w, b = torch.randn(5, 7), torch.randn(3, 7), torch.randn(3)
    assert torch.equal(precision.linear(x, w, b), torch.nn.functional.linear(x, w, b))
    with precision.products(None):
        assert torch.equal(precision.matmul(x, w.t()), x @ w.t())


def test_bf16_products_round_the_operands_and_return_the_input_dtype():
    x, w = torch.randn(16, 64), torch.randn(8, 64)
    with precision.products(torch.bfloat16):
        y = precision.linear(x, w, None)
    assert y.dtype == torch.float32
    expected = x.bfloat16().float() @ w.bfloat16().float().t()  # products of the rounded operands
    assert torch.allclose(y, expected, rtol=1e-2, atol=1e-2)
    assert not torch.equal(y, x @ w.t())


def test_model_scores_under_bf16_products_stay_close_to_float32():
    model, clips = tiny_model_and_clips()
    with torch.no_grad():
        reference = scores(model, clips)
        with precision.products(torch.bfloat16):
            low = scores(model, clips)
    assert low.dtype == torch.float32 and low.shape == reference.shape == (4, 4)
    assert not torch.equal(low, reference)
    assert (low - reference).abs().max() < 0.05 * reference.abs().max() + 0.05


def gradients(dtype) -> dict:
    model, clips = tiny_model_and_clips()
    with precision.products(dtype):
        scores(model.train(), clips).sum().backward()
    return {name: p.grad for name, p in model.named_parameters() if p.grad is not None}


def test_gradients_flow_through_bf16_products_to_the_same_float32_parameters():
    full, low = gradients(None), gradients(torch.bfloat16)
    assert low.keys() == full.keys() and "encoder.layer.0.attention.q_proj.weight" in low
    assert all(g.dtype == torch.float32 and torch.isfinite(g).all() for g in low.values())


def test_the_context_restores_the_previous_dtype_after_an_error():
    with pytest.raises(RuntimeError):
        with precision.products(torch.bfloat16):
            raise RuntimeError("inside")
    x, w = torch.randn(4, 4), torch.randn(4, 4)
    assert torch.equal(precision.linear(x, w, None), x @ w.t())


def test_training_dtype_choices(monkeypatch):
    cpu = torch.device("cpu")
    assert precision.training_dtype("f32", cpu) is None
    assert precision.training_dtype("bf16", cpu) is torch.bfloat16
    monkeypatch.setattr(precision, "cpu_has_bf16", lambda: True)
    assert precision.training_dtype("auto", cpu) is torch.bfloat16
    monkeypatch.setattr(precision, "cpu_has_bf16", lambda: False)
    assert precision.training_dtype("auto", cpu) is None
    with pytest.raises(ValueError, match="fp16"):
        precision.training_dtype("fp16", cpu)
