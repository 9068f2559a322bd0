# SPDX-License-Identifier: Apache-2.0
"""Training videos: frame folders listed in a manifest, decoded once into memory."""
from __future__ import annotations

import json
import pathlib

import cv2
import numpy as np


def video_ids(root: pathlib.Path) -> list[str]:
    """The ids root/manifest.json lists."""
    return [entry["id"] for entry in json.loads((root / "manifest.json").read_text())]


def load_videos(root: pathlib.Path, min_frames: int, short_side: int = 160, ids=None) -> list[dict]:
    """Every sequence of root/manifest.json (or only those in `ids`) as {"id", "frames": uint8 [N, H, W, 3]
    RGB}, skipping ones with fewer than `min_frames` frames. Frames with a short side above `short_side` are
    shrunk to it (smaller ones are kept: the random resized crop scales them anyway)."""
    videos = []
    for video_id in video_ids(root):
        if ids is not None and video_id not in ids:
            continue
        folder = root / video_id
        files = sorted(p for p in folder.iterdir() if p.suffix.lower() in (".jpg", ".jpeg", ".png"))
        if len(files) < min_frames:
            continue
        frames = []
        for path in files:
            bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
            if bgr is None:
                raise IOError(f"{path}: cannot decode")
            h, w = bgr.shape[:2]
            scale = short_side / min(h, w)
            if scale < 1.0:
                bgr = cv2.resize(bgr, (round(w * scale), round(h * scale)), interpolation=cv2.INTER_AREA)
            frames.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
        videos.append({"id": video_id, "frames": np.stack(frames)})
    return videos
