# SPDX-License-Identifier: Apache-2.0
"""Names and shapes of every checkpoint tensor for a config (mirrors src/model/tensor_table.cpp)."""
from __future__ import annotations

from .config import ModelConfig


def tensor_table(cfg: ModelConfig) -> list[tuple[str, tuple[int, ...], bool]]:
    """(name, shape, required) in the order the exporter writes them."""
    D, F, C = cfg.encoder_dim, cfg.encoder_mlp_dim, cfg.temporal_dim
    P, R, r = cfg.patch_size, cfg.encoder_registers, cfg.lora_rank
    rows = []

    def add(name, shape, required=True):
        rows.append((name, tuple(shape), required))

    def linear(name, out_dim, in_dim, bias=True):
        add(f"{name}.weight", (out_dim, in_dim))
        if bias:
            add(f"{name}.bias", (out_dim,))

    def norm(name, dim):
        add(f"{name}.weight", (dim,))
        add(f"{name}.bias", (dim,))

    add("encoder.embeddings.cls_token", (1, 1, D))
    if R > 0:
        add("encoder.embeddings.register_tokens", (1, R, D))
    add("encoder.embeddings.mask_token", (1, 1, D), required=False)
    add("encoder.embeddings.patch_embeddings.weight", (D, 3, P, P))
    add("encoder.embeddings.patch_embeddings.bias", (D,))
    for i in range(cfg.encoder_layers):
        p = f"encoder.layer.{i}"
        norm(f"{p}.norm1", D)
        for proj in ("q_proj", "k_proj", "v_proj", "o_proj"):
            linear(f"{p}.attention.{proj}", D, D, bias=proj != "k_proj")
            if r > 0:
                add(f"{p}.attention.{proj}.lora_A", (r, D))
                add(f"{p}.attention.{proj}.lora_B", (D, r))
        add(f"{p}.layer_scale1.lambda1", (D,))
        norm(f"{p}.norm2", D)
        linear(f"{p}.mlp.up_proj", F, D)
        linear(f"{p}.mlp.down_proj", D, F)
        add(f"{p}.layer_scale2.lambda1", (D,))
    norm("encoder.norm", D)

    linear("temporal.in_proj", C, D)
    norm("temporal.norm1", C)
    for proj in ("q_proj", "k_proj", "v_proj", "o_proj"):
        linear(f"temporal.attn.{proj}", C, C)
    norm("temporal.norm2", C)
    linear("temporal.mlp.up_proj", cfg.temporal_mlp_dim, C)
    linear("temporal.mlp.down_proj", C, cfg.temporal_mlp_dim)
    norm("temporal.norm_out", C)

    norm("comparator.norm_q", C)
    norm("comparator.norm_kv", C)
    for proj in ("q_proj", "k_proj", "v_proj", "o_proj"):
        linear(f"comparator.{proj}", C, C)
    norm("comparator.norm_z", C)
    linear("comparator.down_proj", cfg.comparator_proj_dim, C)
    linear("comparator.head", 1, cfg.comparator_proj_dim)
    return rows
