#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Exports a rarm checkpoint to ONNX for ort_peer.js: the frame encoder and the scored step, with check data.

DIR/encoder.onnx: pixels [batch, 3, S, S] → pooled frame tokens [batch, G², D] (dynamic batch).
DIR/step.onnx: frame [1, 3, S, S], cached_pooled [T−1, G², D], ref_keys and ref_values [refs, n, C] → scores
[refs] (dynamic refs, so one file serves every M). DIR/meta.json gives the shapes; DIR/check/*.f32 hold inputs
and the PyTorch fp32 outputs (the reference model's own path) that ort_peer.js compares against.
"""
from __future__ import annotations

import argparse
import json
import pathlib

import torch
from torch import nn

import peer_common  # noqa: F401  (puts tools/, the reference model, on sys.path)
from rarm_ref import checkpoint
from rarm_ref.model import RarmModel
from torch_peer import SEED, ScoredStep, random_frames, reference_clip_chunks, step_inputs

OPSET = 17  # the first opset with LayerNormalization; onnxruntime 1.20 runs up to 21
TRACE_REFS = 2
CHECK_REFS = 5  # differs from TRACE_REFS, so the check proves the refs axis really is dynamic
CHECK_BATCH = 3
# ORT fuses LayerNorm, GELU and attention, so its float32 rounding differs from PyTorch's by ~1e-6 relative.
CHECK_RELATIVE_TOLERANCE = 1e-4


class PooledFrameEncoder(nn.Module):
    """model.encode_frames with the adaptive average pooling as a fixed [G², HW] matrix product: torch 1.13
    cannot export adaptive_avg_pool2d when G does not divide the patch grid. The matrix is model.pool applied
    to the identity, so it is the same linear map."""

    def __init__(self, model: RarmModel):
        super().__init__()
        self.encoder = model.encoder
        patches = model.cfg.grid ** 2
        self.register_buffer("pool_matrix", model.pool(torch.eye(patches)[None])[0])

    def forward(self, pixels):
        return self.pool_matrix @ self.encoder(pixels)


def save_check_tensors(out_dir: pathlib.Path, tensors: dict) -> dict:
    """Raw little-endian float32 files (Node reads them without a parser) → {name: {file, shape}}."""
    (out_dir / "check").mkdir(parents=True, exist_ok=True)
    entries = {}
    for name, tensor in tensors.items():
        relative = f"check/{name}.f32"
        tensor.detach().to(torch.float32).numpy().astype("<f4").tofile(out_dir / relative)
        entries[name] = {"file": relative, "shape": list(tensor.shape)}
    return entries


def tolerance(reference: torch.Tensor) -> float:
    return CHECK_RELATIVE_TOLERANCE * max(1.0, reference.abs().max().item())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", required=True, help="rarm checkpoint (.safetensors)")
    parser.add_argument("--out", required=True, type=pathlib.Path, help="output folder")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    model = checkpoint.load(args.model).eval()
    cfg = model.cfg
    pooled_encoder = PooledFrameEncoder(model)
    onnx_step = ScoredStep(model, frame_encoder=pooled_encoder)
    with torch.no_grad():
        frame, cached_pooled = step_inputs(model, SEED)
        pixels = random_frames(cfg, CHECK_BATCH, torch.Generator().manual_seed(SEED + 2))
        clips = next(reference_clip_chunks(cfg, CHECK_REFS, SEED + 1))
        ref_keys, ref_values = model.comparator.keys_values(model.encode_clips(clips))

        torch.onnx.export(pooled_encoder, (pixels,), args.out / "encoder.onnx", opset_version=OPSET,
                          input_names=["pixels"], output_names=["pooled"],
                          dynamic_axes={"pixels": {0: "batch"}, "pooled": {0: "batch"}})
        torch.onnx.export(onnx_step, (frame, cached_pooled, ref_keys[:TRACE_REFS], ref_values[:TRACE_REFS]),
                          args.out / "step.onnx", opset_version=OPSET,
                          input_names=["frame", "cached_pooled", "ref_keys", "ref_values"],
                          output_names=["scores"],
                          dynamic_axes={"ref_keys": {0: "refs"}, "ref_values": {0: "refs"}, "scores": {0: "refs"}})

        # The check outputs come from the reference path (adaptive pooling), not from the exported modules.
        pooled = model.encode_frames(pixels)
        scores = ScoredStep(model)(frame, cached_pooled, ref_keys, ref_values)
        assert torch.allclose(pooled_encoder(pixels), pooled, atol=1e-5), "matrix pooling differs from model.pool"

    n, channels, tokens = cfg.clip_tokens, cfg.temporal_dim, cfg.pool_grid ** 2
    meta = {
        "model": str(args.model), "torch_version": torch.__version__, "opset": OPSET,
        "config": json.loads(cfg.to_json()),
        "encoder": {"file": "encoder.onnx",
                    "inputs": {"pixels": ["batch", 3, cfg.image_size, cfg.image_size]},
                    "outputs": {"pooled": ["batch", tokens, cfg.encoder_dim]}},
        "step": {"file": "step.onnx",
                 "inputs": {"frame": [1, 3, cfg.image_size, cfg.image_size],
                            "cached_pooled": [cfg.clip_length - 1, tokens, cfg.encoder_dim],
                            "ref_keys": ["refs", n, channels], "ref_values": ["refs", n, channels]},
                 "outputs": {"scores": ["refs"]}},
        "check": {
            "encoder": {"inputs": save_check_tensors(args.out, {"pixels": pixels}),
                        "outputs": save_check_tensors(args.out, {"pooled": pooled}),
                        "tolerance": tolerance(pooled)},
            "step": {"inputs": save_check_tensors(args.out, {"frame": frame, "cached_pooled": cached_pooled,
                                                             "ref_keys": ref_keys, "ref_values": ref_values}),
                     "outputs": save_check_tensors(args.out, {"scores": scores}),
                     "tolerance": tolerance(scores)},
        },
    }
    (args.out / "meta.json").write_text(json.dumps(meta, indent=2) + "\n")
    sizes = ", ".join(f"{name} {(args.out / name).stat().st_size / 1e6:.1f} MB"
                      for name in ("encoder.onnx", "step.onnx"))
    print(f"exported {args.model} to {args.out} (opset {OPSET}; {sizes})")


if __name__ == "__main__":
    main()
