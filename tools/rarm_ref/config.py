# SPDX-License-Identifier: Apache-2.0
"""ModelConfig: every size of the model, stored as JSON in the checkpoint's __metadata__["rarm.config"]."""
from __future__ import annotations

import dataclasses
import json
import math

FORMAT_VERSION = 1
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
FRAME_ENCODERS = ("dinov3_vit",)  # the architectures the runtime and this reference implement


@dataclasses.dataclass
class ModelConfig:
    image_size: int = 128
    patch_size: int = 16
    image_mean: tuple = IMAGENET_MEAN
    image_std: tuple = IMAGENET_STD
    encoder_dim: int = 192
    encoder_layers: int = 6
    encoder_heads: int = 3
    encoder_registers: int = 4
    encoder_mlp_dim: int = 768
    encoder_rope_base: float = 100.0
    encoder_rope_bf16_periods: bool = True
    layer_norm_eps: float = 1e-5
    lora_rank: int = 0
    lora_alpha: float = 0.0
    pool_grid: int = 4
    clip_length: int = 5
    frame_stride: int = 1
    temporal_dim: int = 128
    temporal_heads: int = 2
    temporal_mlp_dim: int = 512
    temporal_rope_base: float = 10000.0
    comparator_heads: int = 2
    comparator_proj_dim: int = 64
    gate_slack: float = 0.5
    gate_slack_unit: str = "score"
    format_version: int = FORMAT_VERSION
    frame_encoder: str = FRAME_ENCODERS[0]

    @property
    def grid(self) -> int:
        return self.image_size // self.patch_size

    @property
    def clip_tokens(self) -> int:
        return self.clip_length * self.pool_grid * self.pool_grid

    def validate(self) -> None:
        def need(cond, what):
            if not cond:
                raise ValueError(f"rarm.config: {what}")
        need(self.format_version == FORMAT_VERSION, f"format_version must be {FORMAT_VERSION}")
        need(self.frame_encoder in FRAME_ENCODERS,
             f"frame_encoder {self.frame_encoder!r} is not an architecture this reference has {FRAME_ENCODERS}")
        need(1 <= self.patch_size <= 64, "patch_size out of range")
        need(16 <= self.image_size <= 4096 and self.image_size % self.patch_size == 0,
             "image_size must be 16..4096 and a multiple of patch_size")
        need(len(self.image_mean) == 3 and len(self.image_std) == 3 and min(self.image_std) > 0,
             "image_mean/image_std need 3 values, std > 0")
        need(self.encoder_heads >= 1 and self.encoder_dim % self.encoder_heads == 0
             and (self.encoder_dim // self.encoder_heads) % 4 == 0,
             "encoder_dim / encoder_heads must be a multiple of 4")
        for name in ("temporal", "comparator"):
            heads = getattr(self, f"{name}_heads")
            need(heads >= 1 and self.temporal_dim % heads == 0 and (self.temporal_dim // heads) % 2 == 0,
                 f"temporal_dim / {name}_heads must be even")
        need(1 <= self.pool_grid <= self.grid, "pool_grid must be 1..image_size/patch_size")
        need(self.lora_rank == 0 or (math.isfinite(self.lora_alpha) and self.lora_alpha != 0),
             "lora_alpha must be finite and non-zero when lora_rank > 0")
        need(self.gate_slack_unit in ("score", "spread", "step"), "gate_slack_unit must be score, spread or step")

    def to_json(self) -> str:
        d = dataclasses.asdict(self)
        d["image_mean"] = list(self.image_mean)
        d["image_std"] = list(self.image_std)
        return json.dumps(d, sort_keys=True)

    @staticmethod
    def from_json(text: str) -> "ModelConfig":
        d = json.loads(text)
        known = {f.name for f in dataclasses.fields(ModelConfig)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"rarm.config: unknown keys {sorted(unknown)}")
        missing = known - set(d) - {"frame_encoder"}  # optional: older checkpoints are all dinov3_vit
        if missing:
            raise ValueError(f"rarm.config: missing keys {sorted(missing)}")
        d["image_mean"] = tuple(d["image_mean"])
        d["image_std"] = tuple(d["image_std"])
        cfg = ModelConfig(**d)
        cfg.validate()
        return cfg
