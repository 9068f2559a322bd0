# SPDX-License-Identifier: Apache-2.0
"""tools/convert_dinov3.py: DINOv3 backbone weights (official .pth or Hugging Face safetensors) → rarm checkpoint.

The converted encoder is compared with a forward pass written here straight from the official state dict
(shared/design/dinov3.md §1), not with rarm_ref's modules, so a naming or layout mistake in the conversion
cannot cancel out against the same mistake in the reference model.
"""
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import torch

import convert_dinov3
from rarm_ref import checkpoint, safetensors_io
from rarm_ref.config import ModelConfig
from rarm_ref.model import RarmModel

# A DINOv3-shaped backbone small enough to run in milliseconds: 64-wide heads, 4 registers, a 4×4 patch grid.
D, LAYERS, HEADS, REGISTERS, PATCH, IMAGE = 128, 2, 2, 4, 16, 64
HEAD_DIM, MLP = D // HEADS, 4 * D
# The official checkpoints' periods (dinov3.md §1.3): 100^(j/16) rounded to bfloat16.
BF16_PERIODS = [1.0, 1.3359375, 1.78125, 2.375, 3.15625, 4.21875, 5.625, 7.5, 10.0, 13.3125, 17.75, 23.75,
                31.625, 42.25, 56.25, 75.0]
CONVERTER = pathlib.Path(__file__).resolve().parents[3] / "tools/convert_dinov3.py"


def fp32_periods() -> torch.Tensor:
    """The periods as the official code computes them before any rounding."""
    return 100.0 ** (2 * torch.arange(HEAD_DIM // 4, dtype=torch.float32) / (HEAD_DIM // 2))


def official_state_dict(periods: torch.Tensor | None = None) -> dict:
    """Random weights in the official naming; biases, norms and LayerScale far from their trivial values."""
    gen = torch.Generator().manual_seed(3)

    def rand(*shape, offset=0.0, scale=1.0):
        return offset + scale * torch.randn(*shape, generator=gen)

    sd = {"cls_token": rand(1, 1, D), "storage_tokens": rand(1, REGISTERS, D), "mask_token": rand(1, D),
          "patch_embed.proj.weight": rand(D, 3, PATCH, PATCH, scale=(3 * PATCH * PATCH) ** -0.5),
          "patch_embed.proj.bias": rand(D, scale=0.2),
          "rope_embed.periods": torch.tensor(BF16_PERIODS, dtype=torch.bfloat16) if periods is None else periods}
    for i in range(LAYERS):
        b = f"blocks.{i}."
        sd[b + "norm1.weight"], sd[b + "norm1.bias"] = rand(D, offset=1.0, scale=0.2), rand(D, scale=0.2)
        sd[b + "attn.qkv.weight"] = rand(3 * D, D, scale=D ** -0.5)
        sd[b + "attn.qkv.bias"] = rand(3 * D, scale=0.5)  # the key third too: only bias_mask removes it
        sd[b + "attn.qkv.bias_mask"] = torch.cat((torch.ones(D), torch.zeros(D), torch.ones(D)))
        sd[b + "attn.proj.weight"], sd[b + "attn.proj.bias"] = rand(D, D, scale=D ** -0.5), rand(D, scale=0.2)
        sd[b + "ls1.gamma"] = rand(D, offset=0.5, scale=0.2)
        sd[b + "norm2.weight"], sd[b + "norm2.bias"] = rand(D, offset=1.0, scale=0.2), rand(D, scale=0.2)
        sd[b + "mlp.fc1.weight"], sd[b + "mlp.fc1.bias"] = rand(MLP, D, scale=D ** -0.5), rand(MLP, scale=0.2)
        sd[b + "mlp.fc2.weight"], sd[b + "mlp.fc2.bias"] = rand(D, MLP, scale=MLP ** -0.5), rand(D, scale=0.2)
        sd[b + "ls2.gamma"] = rand(D, offset=0.5, scale=0.2)
    sd["norm.weight"], sd["norm.bias"] = rand(D, offset=1.0, scale=0.2), rand(D, scale=0.2)
    return sd


def layer_norm(x, weight, bias, eps=1e-5):
    mean = x.mean(-1, keepdim=True)
    var = ((x - mean) ** 2).mean(-1, keepdim=True)
    return (x - mean) / torch.sqrt(var + eps) * weight + bias


def official_forward(sd: dict, pixels: torch.Tensor) -> torch.Tensor:
    """Normalised patch tokens [B, HW, D] of the official DINOv3 forward (dinov3.md §1), in float64."""
    w = {name: value.double() for name, value in sd.items()}
    B, grid, prefix = pixels.shape[0], IMAGE // PATCH, 1 + REGISTERS
    # Patch embedding as a matmul on (c, ky, kx)-ordered patch vectors, patches row-major.
    patches = pixels.reshape(B, 3, grid, PATCH, grid, PATCH).permute(0, 2, 4, 1, 3, 5).reshape(B, grid * grid, -1)
    x = patches @ w["patch_embed.proj.weight"].reshape(D, -1).T + w["patch_embed.proj.bias"]
    x = torch.cat((w["cls_token"].expand(B, -1, -1), w["storage_tokens"].expand(B, -1, -1), x), dim=1)

    # RoPE: patch centres in (-1, 1) per axis; per half of a head, 16 dims turn with y then 16 with x.
    centres = (torch.arange(grid, dtype=torch.float64) + 0.5) / grid * 2 - 1
    cy, cx = torch.meshgrid(centres, centres, indexing="ij")
    coords = torch.stack((cy.flatten(), cx.flatten()), dim=-1)
    angles = (2 * math.pi * coords[:, :, None] / w["rope_embed.periods"][None, None, :]).flatten(1).tile(2)
    cos, sin = angles.cos(), angles.sin()

    def rope(t):  # [B, heads, N, dh]: rotate-half pairs dim d with d + dh/2; CLS and registers stay
        patch = t[:, :, prefix:]
        rotated = torch.cat((-patch[..., HEAD_DIM // 2:], patch[..., :HEAD_DIM // 2]), dim=-1)
        return torch.cat((t[:, :, :prefix], patch * cos + rotated * sin), dim=2)

    for i in range(LAYERS):
        block = f"blocks.{i}."
        p = {name.removeprefix(block): value for name, value in w.items() if name.startswith(block)}
        h = layer_norm(x, p["norm1.weight"], p["norm1.bias"])
        qkv = h @ p["attn.qkv.weight"].T + p["attn.qkv.bias"] * p["attn.qkv.bias_mask"]
        q, k, v = qkv.reshape(B, -1, 3, HEADS, HEAD_DIM).permute(2, 0, 3, 1, 4)
        attn = torch.softmax(rope(q) @ rope(k).transpose(-1, -2) / math.sqrt(HEAD_DIM), dim=-1) @ v
        attn = attn.transpose(1, 2).reshape(B, -1, D) @ p["attn.proj.weight"].T + p["attn.proj.bias"]
        x = x + p["ls1.gamma"] * attn
        h = layer_norm(x, p["norm2.weight"], p["norm2.bias"]) @ p["mlp.fc1.weight"].T + p["mlp.fc1.bias"]
        h = 0.5 * h * (1 + torch.erf(h / math.sqrt(2)))
        x = x + p["ls2.gamma"] * (h @ p["mlp.fc2.weight"].T + p["mlp.fc2.bias"])
    return layer_norm(x, w["norm.weight"], w["norm.bias"])[:, prefix:]


def hf_state_dict(sd: dict, prefix: str = "") -> dict:
    """The Hugging Face naming of an official state dict (dinov3.md §3.3), as numpy for safetensors_io."""
    hf = {"embeddings.cls_token": sd["cls_token"], "embeddings.register_tokens": sd["storage_tokens"],
          "embeddings.mask_token": sd["mask_token"].unsqueeze(1),
          "embeddings.patch_embeddings.weight": sd["patch_embed.proj.weight"],
          "embeddings.patch_embeddings.bias": sd["patch_embed.proj.bias"],
          "norm.weight": sd["norm.weight"], "norm.bias": sd["norm.bias"]}
    for i in range(LAYERS):
        official, layer = f"blocks.{i}.", f"layer.{i}."
        q, k, v = torch.chunk(sd[official + "attn.qkv.weight"], 3, dim=0)
        q_bias, _, v_bias = torch.chunk(sd[official + "attn.qkv.bias"] * sd[official + "attn.qkv.bias_mask"], 3)
        hf.update({layer + "attention.q_proj.weight": q, layer + "attention.q_proj.bias": q_bias,
                   layer + "attention.k_proj.weight": k,
                   layer + "attention.v_proj.weight": v, layer + "attention.v_proj.bias": v_bias,
                   layer + "layer_scale1.lambda1": sd[official + "ls1.gamma"],
                   layer + "layer_scale2.lambda1": sd[official + "ls2.gamma"]})
        for old, new in (("norm1", "norm1"), ("norm2", "norm2"), ("attn.proj", "attention.o_proj"),
                         ("mlp.fc1", "mlp.up_proj"), ("mlp.fc2", "mlp.down_proj")):
            for part in ("weight", "bias"):
                hf[f"{layer}{new}.{part}"] = sd[f"{official}{old}.{part}"]
    return {prefix + name: value.numpy() for name, value in hf.items()}


def convert(source, out, *options) -> int:
    return convert_dinov3.main(["--dinov3", str(source), "--out", str(out), "--image-size", str(IMAGE), *options])


def save_official(tmp_path, sd, name="dinov3.pth"):
    path = tmp_path / name
    torch.save(sd, path)
    return path


def head_checkpoint(path, encoder_dim=D):
    """A rarm checkpoint with a head unlike the defaults, every parameter random."""
    cfg = ModelConfig(image_size=IMAGE, patch_size=PATCH, encoder_dim=encoder_dim, encoder_layers=1,
                      encoder_heads=encoder_dim // 64, encoder_registers=0, encoder_mlp_dim=64, pool_grid=2,
                      clip_length=3, frame_stride=2, temporal_dim=48, temporal_heads=2, temporal_mlp_dim=96,
                      temporal_rope_base=500.0, comparator_heads=3, comparator_proj_dim=16, gate_slack=0.25,
                      gate_slack_unit="spread")
    torch.manual_seed(5)
    model = RarmModel(cfg)
    with torch.no_grad():
        for param in model.parameters():
            param.copy_(torch.randn_like(param))
    checkpoint.export(model, path)
    return cfg


@pytest.mark.parametrize("periods", ["bf16", "fp32"])
def test_pth_conversion_matches_the_official_forward(tmp_path, periods):
    sd = official_state_dict(None if periods == "bf16" else fp32_periods())
    out = tmp_path / "rarm.safetensors"
    assert convert(save_official(tmp_path, sd), out, "--seed", "0") == 0

    model = checkpoint.load(out)
    cfg = model.cfg
    assert (cfg.encoder_dim, cfg.encoder_layers, cfg.encoder_heads, cfg.encoder_registers, cfg.encoder_mlp_dim,
            cfg.patch_size, cfg.image_size) == (D, LAYERS, HEADS, REGISTERS, MLP, PATCH, IMAGE)
    assert cfg.encoder_rope_bf16_periods == (periods == "bf16")
    assert torch.equal(model.encoder.embeddings.mask_token, sd["mask_token"].reshape(1, 1, D))
    pixels = torch.randn(2, 3, IMAGE, IMAGE, generator=torch.Generator().manual_seed(4), dtype=torch.float64)
    with torch.no_grad():
        got = model.double().encoder(pixels)
    want = official_forward(sd, pixels)
    assert want.std() > 0.5  # a meaningful comparison, not of near-constant tokens
    assert (got - want).abs().max() < 1e-6


@pytest.mark.parametrize("file_name, prefix", [("dinov3.safetensors", ""), ("named_like_a.pth", "encoder.")])
def test_hf_safetensors_give_the_same_checkpoint_as_the_pth(tmp_path, file_name, prefix):
    sd = official_state_dict()
    from_pth, from_hf = tmp_path / "from_pth.safetensors", tmp_path / "from_hf.safetensors"
    assert convert(save_official(tmp_path, sd), from_pth, "--seed", "7") == 0
    safetensors_io.write(tmp_path / file_name, hf_state_dict(sd, prefix))
    assert convert(tmp_path / file_name, from_hf, "--seed", "7") == 0

    (want, want_meta), (got, got_meta) = safetensors_io.read(from_pth), safetensors_io.read(from_hf)
    assert got_meta == want_meta
    assert list(got) == list(want)
    for name in want:
        assert np.array_equal(got[name], want[name]), name


def corrupt_k_bias(sd):
    for i in range(LAYERS):
        sd[f"blocks.{i}.attn.qkv.bias_mask"] = torch.ones(3 * D)


def drop_block_tensor(sd):
    del sd["blocks.1.mlp.fc2.bias"]


def unround_periods(sd):
    sd["rope_embed.periods"] = fp32_periods() * 1.001


def add_swiglu_tensor(sd):
    sd["blocks.0.mlp.w3.weight"] = torch.zeros(MLP, D)


def misshape_gamma(sd):
    sd["blocks.0.ls2.gamma"] = torch.ones(D + 1)


@pytest.mark.parametrize("corrupt, message", [
    (corrupt_k_bias, "blocks.0.attn.qkv.bias: the key bias"),
    (drop_block_tensor, "missing tensors (official naming): blocks.1.mlp.fc2.bias"),
    (unround_periods, "rope_embed.periods"),
    (add_swiglu_tensor, "unexpected tensors (official naming): blocks.0.mlp.w3.weight"),
    (misshape_gamma, "blocks.0.ls2.gamma: shape [129], expected [128]"),
])
def test_bad_official_weights_are_refused(tmp_path, capsys, corrupt, message):
    sd = official_state_dict()
    corrupt(sd)
    out = tmp_path / "rarm.safetensors"
    assert convert(save_official(tmp_path, sd), out, "--seed", "0") == 1
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_a_file_of_neither_format_is_refused(tmp_path, capsys):
    (tmp_path / "weights.pth").write_bytes(b"not a checkpoint at all")
    assert convert(tmp_path / "weights.pth", tmp_path / "rarm.safetensors", "--seed", "0") == 1
    assert "neither a PyTorch state dict nor a safetensors file" in capsys.readouterr().err


def test_head_from_reuses_the_head_bit_exactly(tmp_path):
    head_cfg = head_checkpoint(tmp_path / "head.safetensors")
    pth = save_official(tmp_path, official_state_dict())
    out, fresh = tmp_path / "rarm.safetensors", tmp_path / "fresh.safetensors"
    # No --image-size: a reused head keeps the frame size it was trained on.
    assert convert_dinov3.main(["--dinov3", str(pth), "--out", str(out),
                                "--head-from", str(tmp_path / "head.safetensors")]) == 0
    assert convert(pth, fresh, "--seed", "0") == 0

    head, _ = safetensors_io.read(tmp_path / "head.safetensors")
    (got, meta), (fresh_tensors, _) = safetensors_io.read(out), safetensors_io.read(fresh)
    head_names = [name for name in head if name.startswith(("temporal.", "comparator."))]
    assert sorted(head_names) == sorted(name for name in got if not name.startswith("encoder."))
    for name in head_names:
        assert got[name].tobytes() == head[name].tobytes(), name
    for name in got:
        if name.startswith("encoder."):
            assert np.array_equal(got[name], fresh_tensors[name]), name
    cfg = ModelConfig.from_json(meta[checkpoint.CONFIG_KEY])
    for field in convert_dinov3.HEAD_DEFAULTS:
        assert getattr(cfg, field) == getattr(head_cfg, field), field
    assert cfg.image_size == head_cfg.image_size and cfg.encoder_registers == REGISTERS


def test_head_from_with_another_encoder_dim_is_refused(tmp_path, capsys):
    head_checkpoint(tmp_path / "head.safetensors", encoder_dim=64)
    pth = save_official(tmp_path, official_state_dict())
    assert convert(pth, tmp_path / "rarm.safetensors", "--head-from", str(tmp_path / "head.safetensors")) == 1
    assert "encoder_dim 64, but the backbone has encoder_dim 128" in capsys.readouterr().err


def test_head_options_conflict_with_head_from(tmp_path, capsys):
    head_checkpoint(tmp_path / "head.safetensors")
    pth = save_official(tmp_path, official_state_dict())
    assert convert(pth, tmp_path / "rarm.safetensors", "--head-from", str(tmp_path / "head.safetensors"),
                   "--pool-grid", "2") == 1
    assert "drop --pool-grid" in capsys.readouterr().err


def test_command_line(tmp_path):
    pth = save_official(tmp_path, official_state_dict())
    out = tmp_path / "rarm.safetensors"
    result = subprocess.run([sys.executable, str(CONVERTER), "--dinov3", str(pth), "--out", str(out),
                             "--image-size", str(IMAGE), "--seed", "0"], capture_output=True, text=True, check=True)
    assert "for training only" in result.stdout
    assert checkpoint.load(out).cfg.encoder_dim == D
