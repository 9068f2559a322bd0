# SPDX-License-Identifier: Apache-2.0
"""tools/train/adapt.py: fine-tunes only the clip encoder and comparator, on a reference video."""
import pathlib
import subprocess
import sys

import numpy as np

from rarm_ref import checkpoint, safetensors_io
from square_videos import write_square_video, write_video_folder

TOOLS = pathlib.Path(__file__).resolve().parents[3] / "tools"
TINY_MODEL = pathlib.Path(__file__).resolve().parents[2] / "data/tiny_model.safetensors"


def test_adapt_changes_only_the_temporal_parts(tmp_path):
    write_square_video(tmp_path / "reference", 40, (0, 0, 255), 0)
    others = tmp_path / "others"
    write_video_folder(others, 30, [(0, 255, 0), (255, 0, 0), (0, 255, 255)], 5)
    out = tmp_path / "adapted.safetensors"
    result = subprocess.run(
        [sys.executable, "-m", "train.adapt", "--reference", str(tmp_path / "reference"), "--model",
         str(TINY_MODEL), "--out", str(out), "--data", str(others), "--steps", "4", "--views", "2",
         "--others", "3", "--anchors", "2", "--rehearsal", "2", "--threads", "1"],
        cwd=TOOLS, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "4 steps" in result.stderr and "localisation error" in result.stderr

    before, _ = safetensors_io.read(TINY_MODEL)
    after, metadata = safetensors_io.read(out)
    assert set(before) == set(after)
    changed = {name for name in before if not np.array_equal(before[name], after[name])}
    assert changed, "adaptation left every weight as it was"
    assert all(name.startswith(("temporal.", "comparator.")) for name in changed), sorted(changed)
    assert any(name.startswith("comparator.") for name in changed)
    checkpoint.load(out)  # the runtime's format, config included


def test_adapt_rejects_a_reference_that_is_too_short(tmp_path):
    write_square_video(tmp_path / "reference", 6, (0, 0, 255), 0)
    result = subprocess.run(
        [sys.executable, "-m", "train.adapt", "--reference", str(tmp_path / "reference"), "--model",
         str(TINY_MODEL), "--out", str(tmp_path / "x.safetensors"), "--steps", "1"],
        cwd=TOOLS, capture_output=True, text=True, timeout=300)
    assert result.returncode != 0
    assert "6 frames" in result.stderr and "needs at least" in result.stderr
