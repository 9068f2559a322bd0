# SPDX-License-Identifier: Apache-2.0
"""Frame preprocessing (model.md §2.1), written to match src/model/preprocess.cpp bit for bit."""
from __future__ import annotations

import cv2
import numpy as np

from .config import ModelConfig


def resize_interpolation(src_h: int, src_w: int, size: int) -> int:
    """INTER_AREA when neither side grows, INTER_LINEAR as soon as one does."""
    return cv2.INTER_AREA if src_h >= size and src_w >= size else cv2.INTER_LINEAR


def preprocess(frame_rgb: np.ndarray, cfg: ModelConfig) -> np.ndarray:
    """uint8 RGB [H, W, 3] → float32 [3, S, S], square resize (no crop), /255, per-channel normalise."""
    if frame_rgb.dtype != np.uint8 or frame_rgb.ndim != 3 or frame_rgb.shape[2] != 3:
        raise ValueError(f"expected a uint8 H×W×3 frame, got {frame_rgb.dtype} {frame_rgb.shape}")
    S = cfg.image_size
    h, w = frame_rgb.shape[:2]
    resized = cv2.resize(frame_rgb, (S, S), interpolation=resize_interpolation(h, w, S))
    x = resized.astype(np.float32) / np.float32(255.0)
    mean = np.asarray(cfg.image_mean, dtype=np.float32)
    std = np.asarray(cfg.image_std, dtype=np.float32)
    return np.ascontiguousarray(((x - mean) / std).transpose(2, 0, 1))
