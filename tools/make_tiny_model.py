#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Writes tests/data/tiny_model.safetensors: a seeded random RARM model small enough to commit.

Its sizes are chosen to exercise the awkward paths: a pooled grid that does not divide the patch grid
(overlapping adaptive-pooling cells), a frame stride of 2, LoRA adapters to merge, heads of width 8 and 12.
Run with /usr/bin/python3 (Debian's torch):  /usr/bin/python3 tools/make_tiny_model.py
"""
import argparse
import pathlib
import sys

import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from rarm_ref import checkpoint  # noqa: E402
from rarm_ref.config import ModelConfig  # noqa: E402
from rarm_ref.model import RarmModel  # noqa: E402
from rarm_ref.synthetic import synthetic_tensor  # noqa: E402

TINY = ModelConfig(image_size=32, patch_size=8, encoder_dim=32, encoder_layers=2, encoder_heads=2,
                   encoder_registers=4, encoder_mlp_dim=64, lora_rank=2, lora_alpha=4.0, pool_grid=3,
                   clip_length=3, frame_stride=2, temporal_dim=24, temporal_heads=2, temporal_mlp_dim=48,
                   comparator_heads=3, comparator_proj_dim=16)
SEED = 20261215


def randomize(model: RarmModel, seed: int) -> None:
    """Every parameter, including LayerNorm, LayerScale and LoRA B, gets non-trivial seeded values."""
    with torch.no_grad():
        for name, param in model.state_dict().items():
            param.copy_(torch.from_numpy(synthetic_tensor(name, tuple(param.shape), seed)))


def main() -> None:
    root = pathlib.Path(__file__).resolve().parent.parent
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=root / "tests/data/tiny_model.safetensors")
    args = parser.parse_args()
    model = RarmModel(TINY)
    randomize(model, SEED)
    checkpoint.export(model, args.out)
    print(f"wrote {args.out} ({sum(p.numel() for p in model.parameters())} parameters)")


if __name__ == "__main__":
    main()
