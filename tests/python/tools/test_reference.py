# SPDX-License-Identifier: Apache-2.0
"""The PyTorch reference: its tensor table, config, exporter, synthetic weights and committed goldens."""
import dataclasses
import json
import pathlib

import numpy as np
import pytest
import torch

import gen_golden
import make_tiny_model
from rarm_ref import checkpoint, safetensors_io
from rarm_ref.config import ModelConfig
from rarm_ref.model import RarmModel
from rarm_ref.synthetic import offset_and_amplitude, synthetic_tensor
from rarm_ref.tensor_table import tensor_table

DATA = pathlib.Path(__file__).resolve().parents[2] / "data"


@pytest.mark.parametrize("cfg", [
    make_tiny_model.TINY,
    dataclasses.replace(make_tiny_model.TINY, encoder_registers=0, lora_rank=0, lora_alpha=0.0),
    gen_golden.VITS16,
])
def test_tensor_table_is_the_state_dict(cfg):
    model = RarmModel(cfg)
    state = {k: tuple(v.shape) for k, v in model.state_dict().items()}
    table = {name: shape for name, shape, _ in tensor_table(cfg)}
    assert state == table


def test_config_round_trip_and_strictness():
    cfg = make_tiny_model.TINY
    assert ModelConfig.from_json(cfg.to_json()) == cfg
    d = json.loads(cfg.to_json())
    d["extra"] = 1
    with pytest.raises(ValueError, match="unknown keys"):
        ModelConfig.from_json(json.dumps(d))
    with pytest.raises(ValueError, match="multiple of 4"):
        dataclasses.replace(cfg, encoder_heads=16).validate()  # heads of 2 dims cannot carry 2D RoPE


def test_synthetic_values_are_exact_small_integers():
    for name, shape in [("encoder.layer.0.mlp.up_proj.weight", (64, 32)), ("encoder.norm.weight", (32,)),
                        ("encoder.layer.0.layer_scale1.lambda1", (32,)), ("comparator.head.bias", (1,))]:
        values = synthetic_tensor(name, shape, 3).astype(np.float64)
        offset, amplitude = offset_and_amplitude(name, shape)
        steps = (values - offset) / amplitude * 2 ** 19
        assert np.array_equal(steps, np.rint(steps)) and np.all(np.abs(steps) <= 2 ** 19)
        assert np.array_equal(values, synthetic_tensor(name, shape, 3))
        assert not np.array_equal(values, synthetic_tensor(name, shape, 4))


def test_export_then_load_gives_the_same_scores(tmp_path):
    model = RarmModel(make_tiny_model.TINY)
    make_tiny_model.randomize(model, 5)
    path = tmp_path / "m.safetensors"
    checkpoint.export(model, path)
    again = checkpoint.load(path)
    x = torch.randn(2, 3, 9, 32)
    y = torch.randn(2, 3, 9, 32)
    with torch.no_grad():
        assert torch.equal(model(x, y), again(x, y))


def test_lora_changes_the_encoder():
    model = RarmModel(make_tiny_model.TINY)
    make_tiny_model.randomize(model, 5)
    pixels = torch.randn(1, 3, 32, 32)
    with torch.no_grad():
        before = model.encoder(pixels)
        model.encoder.layer[0].attention.q_proj.lora_B.zero_()
        assert not torch.allclose(before, model.encoder(pixels))


def test_temporal_rope_tells_a_clip_from_its_reversal():
    model = RarmModel(make_tiny_model.TINY).double()
    make_tiny_model.randomize(model, 5)
    model = model.double()
    clip = torch.randn(1, 3, 9, 32, dtype=torch.float64)
    with torch.no_grad():
        forward = model(clip, clip)
        reversed_ = model(clip, clip.flip(1))
    assert abs(float(forward - reversed_)) > 1e-3


def test_score_grid_scores_every_pair_like_score_pair():
    """The training loss's all-pairs scorer (output projection folded into the values) equals pair-by-pair
    scoring, including for more queries than references."""
    cfg = make_tiny_model.TINY
    model = RarmModel(cfg)
    make_tiny_model.randomize(model, 6)
    model = model.double()
    comparator = model.comparator
    tokens = cfg.clip_length * cfg.pool_grid ** 2
    x = torch.randn(5, tokens, cfg.temporal_dim, dtype=torch.float64)
    y = torch.randn(3, tokens, cfg.temporal_dim, dtype=torch.float64)
    with torch.no_grad():
        q = comparator.queries(x)
        k, v = comparator.keys_values(y)
        grid = comparator.score_grid(x, q, k, v)
        pairs = torch.stack([comparator.score_pair(x[i:i + 1].expand(3, -1, -1), q[i:i + 1].expand(3, -1, -1),
                                                   k, v) for i in range(5)])
        assert grid.shape == (5, 3)
        assert torch.allclose(grid, pairs, rtol=0, atol=1e-12)
        assert torch.equal(comparator.score_matrix(x, y), grid)
        assert grid.std() > 1e-3  # distinct scores: a mix-up of pairs would show


def test_committed_tiny_goldens_are_current():
    """tools/gen_golden.py on the committed tiny model reproduces tests/data/golden/tiny.safetensors."""
    committed, _ = safetensors_io.read(DATA / "golden/tiny.safetensors")
    model = checkpoint.load(DATA / "tiny_model.safetensors")
    fresh = gen_golden.run_stages(model, committed["frames"], model.cfg.frame_stride,
                                  encoder_frames=committed["pixels"].shape[0], pair=(0, 4))
    assert fresh.keys() == committed.keys()
    for name, value in fresh.items():
        np.testing.assert_allclose(value, committed[name], rtol=1e-6, atol=1e-6, err_msg=name)
