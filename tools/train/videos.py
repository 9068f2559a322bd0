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


def frame_files(folder: pathlib.Path) -> list[pathlib.Path]:
    return sorted(p for p in folder.iterdir() if p.suffix.lower() in (".jpg", ".jpeg", ".png"))


def read_frames(files: list[pathlib.Path], short_side: int) -> np.ndarray:
    """uint8 [N, H, W, 3] RGB, shrunk so that the short side is at most `short_side`."""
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
    return np.stack(frames)


def load_videos(root: pathlib.Path, min_frames: int, short_side: int = 160, ids=None) -> list[dict]:
    """Every sequence of root/manifest.json (or only those in `ids`) as {"id", "frames": uint8 [N, H, W, 3]
    RGB}, skipping ones with fewer than `min_frames` frames. Frames with a short side above `short_side` are
    shrunk to it (smaller ones are kept: the random resized crop scales them anyway). An entry with a still
    twin (`rarm-sim play --twins`) also gets "twin" (its frames) and "object_offset" (metres, per frame)."""
    videos = []
    for entry in json.loads((root / "manifest.json").read_text()):
        if ids is not None and entry["id"] not in ids:
            continue
        files = frame_files(root / entry["id"])
        if len(files) < min_frames:
            continue
        video = {"id": entry["id"], "frames": read_frames(files, short_side)}
        if "twin" in entry:
            video["twin"] = read_frames(frame_files(root / entry["twin"]), short_side)
            video["object_offset"] = np.asarray(entry["object_offset"], np.float64)
            if video["twin"].shape != video["frames"].shape or len(video["object_offset"]) != len(files):
                raise ValueError(f"{root / entry['id']}: its twin {entry['twin']} or object_offset does not "
                                 f"match its {len(files)} frames")
        videos.append(video)
    return videos
