# SPDX-License-Identifier: Apache-2.0
"""Folders of 32×32 PNG frames of a sliding square, shared by the tests of `rarm adapt`, `train.adapt` and
`rarm choose-slack` (this folder is on sys.path, beside conftest.py)."""
import json
import pathlib

import cv2
import numpy as np


def write_square_video(folder: pathlib.Path, frames: int, colour, start: int) -> None:
    """A square sliding one pixel per frame across a 32×32 image: directed change, as in a rollout."""
    folder.mkdir(parents=True)
    for f in range(frames):
        image = np.full((32, 32, 3), 40, np.uint8)
        x = (start + f) % 24
        image[10:18, x:x + 8] = colour
        cv2.imwrite(str(folder / f"{f:04d}.png"), image)


def write_video_folder(folder: pathlib.Path, frames: int, colours, spacing: int) -> None:
    """One square video per colour (v0, v1, …, each starting `spacing` pixels further on) and their
    manifest.json: a folder of videos for --data."""
    for i, colour in enumerate(colours):
        write_square_video(folder / f"v{i}", frames, colour, spacing * i)
    (folder / "manifest.json").write_text(json.dumps([{"id": f"v{i}"} for i in range(len(colours))]))
