# SPDX-License-Identifier: Apache-2.0
"""The RARM model in PyTorch (model.md §2): DINOv3-style ViT, spatial pooling, clip encoder, comparator.

Module names are the checkpoint's tensor names, so `state_dict()` is the checkpoint (tensor_table.py).
Every stage is a method of its own, because the golden tests compare the C++ runtime stage by stage.
"""
from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from . import precision
from .config import ModelConfig


def rotate_half(x: torch.Tensor) -> torch.Tensor:
    x1, x2 = x.chunk(2, dim=-1)
    return torch.cat((-x2, x1), dim=-1)


def apply_rope(x: torch.Tensor, cos: torch.Tensor, sin: torch.Tensor) -> torch.Tensor:
    return x * cos + rotate_half(x) * sin


def encoder_rope_periods(cfg: ModelConfig) -> torch.Tensor:
    """DINOv3's periods base^(4j/dh), j < dh/4; the official release rounds them to bfloat16."""
    head_dim = cfg.encoder_dim // cfg.encoder_heads
    j = torch.arange(head_dim // 4, dtype=torch.float64)
    periods = cfg.encoder_rope_base ** (4.0 * j / head_dim)
    if cfg.encoder_rope_bf16_periods:
        periods = periods.float().to(torch.bfloat16).to(torch.float64)
    return periods


def encoder_rope_tables(cfg: ModelConfig, grid_h: int, grid_w: int) -> tuple[torch.Tensor, torch.Tensor]:
    """cos, sin of the axial 2D RoPE for the patch tokens: [grid_h·grid_w, head_dim], float64.

    Coordinates are patch centres normalised to (-1, 1) per axis ("separate"); within each half of the head,
    the first quarter of dims rotate with y and the second with x.
    """
    periods = encoder_rope_periods(cfg)
    cy = (torch.arange(grid_h, dtype=torch.float64) + 0.5) / grid_h * 2.0 - 1.0
    cx = (torch.arange(grid_w, dtype=torch.float64) + 0.5) / grid_w * 2.0 - 1.0
    yy, xx = torch.meshgrid(cy, cx, indexing="ij")
    coords = torch.stack((yy.flatten(), xx.flatten()), dim=-1)  # [HW, 2]
    angles = 2.0 * math.pi * coords[:, :, None] / periods[None, None, :]  # [HW, 2, dh/4]
    angles = angles.flatten(1, 2).tile(2)  # [HW, dh]
    return angles.cos(), angles.sin()


def temporal_rope_tables(head_dim: int, frames: int, tokens_per_frame: int, base: float):
    """cos, sin of 1D RoPE by frame index for frame-major tokens: [frames·tokens_per_frame, head_dim]."""
    inv_freq = base ** (-torch.arange(0, head_dim, 2, dtype=torch.float64) / head_dim)
    t = torch.arange(frames, dtype=torch.float64).repeat_interleave(tokens_per_frame)
    angles = t[:, None] * inv_freq[None, :]
    angles = torch.cat((angles, angles), dim=-1)
    return angles.cos(), angles.sin()


def attention(q, k, v, heads: int, q_rope=None, k_rope=None):
    """Multi-head softmax attention on [B, N, C] inputs; RoPE (cos, sin) [N, dh] per side if given."""
    B, Nq, Cq = q.shape
    Nk = k.shape[1]
    dh = Cq // heads
    q = q.view(B, Nq, heads, dh).transpose(1, 2)
    k = k.view(B, Nk, heads, dh).transpose(1, 2)
    v = v.view(B, Nk, heads, dh).transpose(1, 2)
    if q_rope is not None:
        q = apply_rope(q, *(t.to(q.dtype) for t in q_rope))
    if k_rope is not None:
        k = apply_rope(k, *(t.to(k.dtype) for t in k_rope))
    weights = torch.softmax(precision.matmul(q, k.transpose(-1, -2)) * dh ** -0.5, dim=-1)
    return precision.matmul(weights, v).transpose(1, 2).reshape(B, Nq, Cq)


class Linear(nn.Linear):
    """nn.Linear whose product follows precision.products."""

    def forward(self, x):
        return precision.linear(x, self.weight, self.bias)


class LoRALinear(Linear):
    """Linear plus an optional low-rank update (alpha/rank)·B·A, kept separate (the runtime merges it)."""

    def __init__(self, in_dim, out_dim, bias=True, rank=0, alpha=0.0):
        super().__init__(in_dim, out_dim, bias=bias)
        self.rank = rank
        if rank > 0:
            self.scale = alpha / rank
            self.lora_A = nn.Parameter(torch.randn(rank, in_dim) / math.sqrt(in_dim))
            self.lora_B = nn.Parameter(torch.zeros(out_dim, rank))

    def forward(self, x):
        y = super().forward(x)
        if self.rank > 0:
            y = y + self.scale * ((x @ self.lora_A.t()) @ self.lora_B.t())
        return y


class LayerScale(nn.Module):
    def __init__(self, dim, init=1e-5):
        super().__init__()
        self.lambda1 = nn.Parameter(torch.full((dim,), init))

    def forward(self, x):
        return x * self.lambda1


class Mlp(nn.Module):
    def __init__(self, dim, hidden):
        super().__init__()
        self.up_proj = Linear(dim, hidden)
        self.down_proj = Linear(hidden, dim)

    def forward(self, x):
        return self.down_proj(F.gelu(self.up_proj(x)))


class EncoderAttention(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        D, r, a = cfg.encoder_dim, cfg.lora_rank, cfg.lora_alpha
        self.heads = cfg.encoder_heads
        self.q_proj = LoRALinear(D, D, True, r, a)
        self.k_proj = LoRALinear(D, D, False, r, a)  # DINOv3 has no key bias
        self.v_proj = LoRALinear(D, D, True, r, a)
        self.o_proj = LoRALinear(D, D, True, r, a)

    def forward(self, x, rope, prefix: int):
        q, k, v = self.q_proj(x), self.k_proj(x), self.v_proj(x)
        cos, sin = rope
        # RoPE rotates the patch tokens only; CLS and registers stay as they are.
        ones = torch.ones(prefix, cos.shape[1], dtype=cos.dtype)
        cos = torch.cat((ones, cos))
        sin = torch.cat((torch.zeros_like(ones), sin))
        return self.o_proj(attention(q, k, v, self.heads, (cos, sin), (cos, sin)))


class EncoderLayer(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        D, eps = cfg.encoder_dim, cfg.layer_norm_eps
        self.norm1 = nn.LayerNorm(D, eps=eps)
        self.attention = EncoderAttention(cfg)
        self.layer_scale1 = LayerScale(D)
        self.norm2 = nn.LayerNorm(D, eps=eps)
        self.mlp = Mlp(D, cfg.encoder_mlp_dim)
        self.layer_scale2 = LayerScale(D)

    def forward(self, x, rope, prefix):
        x = x + self.layer_scale1(self.attention(self.norm1(x), rope, prefix))
        return x + self.layer_scale2(self.mlp(self.norm2(x)))


class Embeddings(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        D = cfg.encoder_dim
        self.cls_token = nn.Parameter(torch.randn(1, 1, D) * 0.02)
        if cfg.encoder_registers > 0:
            self.register_tokens = nn.Parameter(torch.randn(1, cfg.encoder_registers, D) * 0.02)
        self.mask_token = nn.Parameter(torch.zeros(1, 1, D))  # DINOv3 masked training only; unused here
        self.patch_embeddings = nn.Conv2d(3, D, kernel_size=cfg.patch_size, stride=cfg.patch_size)

    def forward(self, pixels):
        # [B, HW, D], row-major
        patches = precision.conv2d(pixels, self.patch_embeddings).flatten(2).transpose(1, 2)
        prefix = [self.cls_token.expand(pixels.shape[0], -1, -1)]
        if hasattr(self, "register_tokens"):
            prefix.append(self.register_tokens.expand(pixels.shape[0], -1, -1))
        return torch.cat(prefix + [patches], dim=1)


class VitEncoder(nn.Module):
    """DINOv3 ViT forward (dinov3.md §1): [CLS, registers, patches], 2D RoPE, pre-norm blocks, final norm."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.cfg = cfg
        self.embeddings = Embeddings(cfg)
        self.layer = nn.ModuleList(EncoderLayer(cfg) for _ in range(cfg.encoder_layers))
        self.norm = nn.LayerNorm(cfg.encoder_dim, eps=cfg.layer_norm_eps)
        cos, sin = encoder_rope_tables(cfg, cfg.grid, cfg.grid)
        self.register_buffer("rope_cos", cos, persistent=False)
        self.register_buffer("rope_sin", sin, persistent=False)

    @property
    def prefix(self) -> int:
        return 1 + self.cfg.encoder_registers

    def forward(self, pixels, trace: dict | None = None):
        """pixels [B, 3, S, S] → normalised patch tokens [B, HW, D]; `trace` collects stage outputs."""
        x = self.embeddings(pixels)
        rope = (self.rope_cos.to(x.dtype), self.rope_sin.to(x.dtype))
        if trace is not None:
            trace["encoder.embed"] = x
        for i, layer in enumerate(self.layer):
            x = layer(x, rope, self.prefix)
            if trace is not None and i == 0:
                trace["encoder.layer0"] = x
        return self.norm(x)[:, self.prefix:]


class ClipEncoder(nn.Module):
    """The temporal processor (model.md §2.4): in_proj, one pre-norm block with temporal RoPE, norm_out."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        C, eps = cfg.temporal_dim, cfg.layer_norm_eps
        self.heads = cfg.temporal_heads
        self.in_proj = Linear(cfg.encoder_dim, C)
        self.norm1 = nn.LayerNorm(C, eps=eps)
        self.attn = nn.Module()
        for proj in ("q_proj", "k_proj", "v_proj", "o_proj"):
            setattr(self.attn, proj, Linear(C, C))
        self.norm2 = nn.LayerNorm(C, eps=eps)
        self.mlp = Mlp(C, cfg.temporal_mlp_dim)
        self.norm_out = nn.LayerNorm(C, eps=eps)
        cos, sin = temporal_rope_tables(C // cfg.temporal_heads, cfg.clip_length, cfg.pool_grid ** 2,
                                        cfg.temporal_rope_base)
        self.register_buffer("rope_cos", cos, persistent=False)
        self.register_buffer("rope_sin", sin, persistent=False)

    def forward(self, clip_tokens):
        """[B, T, G², D] pooled frame tokens → clip representation [B, T·G², C]."""
        x = self.in_proj(clip_tokens.flatten(1, 2))
        h = self.norm1(x)
        rope = (self.rope_cos, self.rope_sin)
        a = self.attn
        x = x + a.o_proj(attention(a.q_proj(h), a.k_proj(h), a.v_proj(h), self.heads, rope, rope))
        x = x + self.mlp(self.norm2(x))
        return self.norm_out(x)


class Comparator(nn.Module):
    """g(X, Y) (model.md §2.5): X queries Y by cross-attention; a small head scores the result."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        C, c, eps = cfg.temporal_dim, cfg.comparator_proj_dim, cfg.layer_norm_eps
        self.heads = cfg.comparator_heads
        self.norm_q = nn.LayerNorm(C, eps=eps)
        self.norm_kv = nn.LayerNorm(C, eps=eps)
        self.q_proj, self.k_proj = Linear(C, C), Linear(C, C)
        self.v_proj, self.o_proj = Linear(C, C), Linear(C, C)
        self.norm_z = nn.LayerNorm(C, eps=eps)
        self.down_proj = Linear(C, c)
        self.head = Linear(c, 1)
        cos, sin = temporal_rope_tables(C // cfg.comparator_heads, cfg.clip_length, cfg.pool_grid ** 2,
                                        cfg.temporal_rope_base)
        self.register_buffer("rope_cos", cos, persistent=False)
        self.register_buffer("rope_sin", sin, persistent=False)

    def _rope(self, x):
        B, N, C = x.shape
        dh = C // self.heads
        x = x.view(B, N, self.heads, dh).transpose(1, 2)
        x = apply_rope(x, self.rope_cos.to(x.dtype), self.rope_sin.to(x.dtype))
        return x.transpose(1, 2).reshape(B, N, C)

    def queries(self, x):
        """Q(X) with RoPE applied: computed once per rollout clip."""
        return self._rope(self.q_proj(self.norm_q(x)))

    def keys_values(self, y):
        """K(Y) with RoPE, V(Y): computed once per reference clip and cached."""
        h = self.norm_kv(y)
        return self._rope(self.k_proj(h)), self.v_proj(h)

    def score_pair(self, x, q, k, v, trace: dict | None = None):
        """Scores [B] for B (query, reference) pairs whose projections are already computed."""
        z = x + self.o_proj(attention(q, k, v, self.heads))
        u_mean = F.gelu(self.down_proj(self.norm_z(z))).mean(dim=1)
        if trace is not None:
            trace["comparator.z"], trace["comparator.u_mean"] = z, u_mean
        return self.head(u_mean).squeeze(-1)

    def forward(self, x, y):
        k, v = self.keys_values(y)
        return self.score_pair(x, self.queries(x), k, v)

    def score_grid(self, x, q, k, v):
        """g(x[i], y[j]) for every i < A and j < N: [A, N], from x [A, n, C], its queries q and the keys and
        values k, v [N, n, C] of the y side. Same scores as score_pair on every pair, but no pair operand is
        copied and the output projection is applied to each y's values once (per head) instead of to every
        pair's attention output: the training loss scores every anchor against every clip of its batch."""
        A, n, C = q.shape
        N, h = k.shape[0], self.heads
        dh = C // h
        qh = q.reshape(A * n, h, dh).transpose(0, 1)                     # [h, A·n, dh]
        kh = k.reshape(N * n, h, dh).permute(1, 2, 0)                    # [h, dh, N·n]
        weights = torch.softmax(precision.matmul(qh, kh).view(h, A, n, N, n) * dh ** -0.5, dim=-1)
        vh = v.reshape(N, n, h, dh).permute(0, 2, 1, 3)                  # [N, h, n, dh]
        # [N, h, n, C]: v_h · W_o,hᵀ
        folded = precision.matmul(vh, self.o_proj.weight.view(C, h, dh).permute(1, 2, 0))
        weights = weights.permute(3, 1, 2, 0, 4).reshape(N, A * n, h * n)  # [N, A·n, h·n]
        attended = precision.matmul(weights, folded.reshape(N, h * n, C)).view(N, A, n, C).transpose(0, 1)
        z = x[:, None] + attended + self.o_proj.bias
        u_mean = F.gelu(self.down_proj(self.norm_z(z))).mean(dim=2)
        return self.head(u_mean).squeeze(-1)

    def score_matrix(self, queries_x, refs_y):
        """g(queries_x[i], refs_y[j]) for all i, j: [Mq, Mr], each side projected once."""
        k, v = self.keys_values(refs_y)
        return self.score_grid(queries_x, self.queries(queries_x), k, v)


class RarmModel(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        cfg.validate()
        self.cfg = cfg
        self.encoder = VitEncoder(cfg)
        self.temporal = ClipEncoder(cfg)
        self.comparator = Comparator(cfg)

    def pool(self, patch_tokens):
        """[B, HW, D] → [B, G², D] by adaptive average pooling of the patch grid."""
        B, _, D = patch_tokens.shape
        s = self.cfg.grid
        grid = patch_tokens.transpose(1, 2).reshape(B, D, s, s)
        return F.adaptive_avg_pool2d(grid, self.cfg.pool_grid).flatten(2).transpose(1, 2)

    def encode_frames(self, pixels, trace: dict | None = None):
        """[N, 3, S, S] → pooled frame tokens [N, G², D]."""
        tokens = self.encoder(pixels, trace)
        if trace is not None:
            trace["encoder.out"] = tokens
        return self.pool(tokens)

    def clips(self, pooled, stride: int):
        """Every clip of the frame sequence with window step 1: [M, T, G², D], M = N − (T−1)·stride."""
        T = self.cfg.clip_length
        span = (T - 1) * stride
        if pooled.shape[0] <= span:
            raise ValueError(f"{pooled.shape[0]} frames are too few for clips of {T} frames at stride {stride}")
        idx = torch.arange(pooled.shape[0] - span)[:, None] + stride * torch.arange(T)[None, :]
        return pooled[idx]

    def encode_clips(self, clip_tokens):
        return self.temporal(clip_tokens)

    def forward(self, x_clips, y_clips):
        """g for B pairs of clips given as pooled frame tokens [B, T, G², D]."""
        return self.comparator(self.temporal(x_clips), self.temporal(y_clips))
