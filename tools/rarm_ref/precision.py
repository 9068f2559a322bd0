# SPDX-License-Identifier: Apache-2.0
"""Arithmetic of the model's matrix products (linear layers, the patch convolution, attention).

By default every product runs in the dtype of its inputs: float32, or float64 in the golden tests. Inside
`products(torch.bfloat16)` the operands are rounded to bfloat16 and the results cast back to the input's
dtype; accumulation stays in float32 (oneDNN on CPUs with AVX512-BF16, tensor cores on CUDA). Training
can use it (`train --precision bf16|auto`): float32 products are most of a training step's time, and
bfloat16 ones are far faster on such CPUs (docs/experiment-log.md gives the measured step times, and how the
model of such a run scored). Norms, softmax, RoPE and the loss stay in the input dtype either way.
"""
from __future__ import annotations

import contextlib
import pathlib

import torch
import torch.nn.functional as F

_product_dtype: torch.dtype | None = None


@contextlib.contextmanager
def products(dtype: torch.dtype | None):
    """Runs the model's matrix products in `dtype` (None: the inputs' own dtype) inside the block."""
    global _product_dtype
    previous, _product_dtype = _product_dtype, dtype
    try:
        yield
    finally:
        _product_dtype = previous


def _lowered(*tensors):
    return [None if t is None else t.to(_product_dtype) for t in tensors]


def linear(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None) -> torch.Tensor:
    if _product_dtype is None:
        return F.linear(x, weight, bias)
    return F.linear(*_lowered(x, weight, bias)).to(x.dtype)


def matmul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    if _product_dtype is None:
        return a @ b
    low_a, low_b = _lowered(a, b)
    return (low_a @ low_b).to(a.dtype)


def conv2d(x: torch.Tensor, conv: torch.nn.Conv2d) -> torch.Tensor:
    """`conv(x)` for a convolution without dilation or groups (the patch embedding)."""
    if _product_dtype is None:
        return conv(x)
    return F.conv2d(*_lowered(x, conv.weight, conv.bias), conv.stride, conv.padding).to(x.dtype)


def cpu_has_bf16() -> bool:
    """Whether this CPU computes bfloat16 products natively (AVX512-BF16 or AMX); Linux only."""
    try:
        flags = pathlib.Path("/proc/cpuinfo").read_text()
    except OSError:
        return False
    return "avx512_bf16" in flags or "amx_bf16" in flags


def training_dtype(choice: str, device: torch.device) -> torch.dtype | None:
    """The product dtype of `train --precision CHOICE`: f32 → None, bf16 → bfloat16, auto → bfloat16 on
    CUDA devices and CPUs that support it natively, else None (emulated bfloat16 is slower than float32)."""
    if choice == "f32":
        return None
    if choice == "bf16":
        return torch.bfloat16
    if choice != "auto":
        raise ValueError(f"precision {choice!r}: expected auto, f32 or bf16")
    native = torch.cuda.is_bf16_supported() if device.type == "cuda" else cpu_has_bf16()
    return torch.bfloat16 if native else None
