# SPDX-License-Identifier: Apache-2.0
"""Synthetic weights that C++ (src/model/synthetic_checkpoint.cpp) generates identically from a seed.

Every value is a 20-bit integer times a power of two plus a small offset, so both sides produce the same
float32 bits without depending on rounding (docs/checkpoint-format.md, "Synthetic weights").
"""
from __future__ import annotations

import math

import numpy as np

_MASK = (1 << 64) - 1
_GAMMA = 0x9E3779B97F4A7C15


def fnv1a64(text: str) -> int:
    h = 0xCBF29CE484222325
    for byte in text.encode():
        h = ((h ^ byte) * 0x100000001B3) & _MASK
    return h


def _mix(z: np.ndarray) -> np.ndarray:
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def offset_and_amplitude(name: str, shape) -> tuple[float, float]:
    if name.endswith(".lambda1"):
        return 0.25, 0.125
    if len(shape) == 1 and "norm" in name and name.endswith(".weight"):
        return 1.0, 0.25
    if name.endswith(".bias"):
        return 0.0, 0.125
    if "token" in name:
        return 0.0, 1.0
    fan_in = int(np.prod(shape)) // shape[0]
    return 0.0, 2.0 ** round(math.log2(math.sqrt(3.0 / fan_in)))


def synthetic_tensor(name: str, shape, seed: int) -> np.ndarray:
    n = int(np.prod(shape))
    base = np.uint64((fnv1a64(name) ^ seed) & _MASK)
    with np.errstate(over="ignore"):
        i = np.arange(1, n + 1, dtype=np.uint64)
        h = _mix(base + i * np.uint64(_GAMMA))
    u = ((h >> np.uint64(44)).astype(np.int64) - (1 << 19)).astype(np.float64) * 2.0 ** -19
    offset, amplitude = offset_and_amplitude(name, shape)
    return (offset + amplitude * u).astype(np.float32).reshape(shape)
