# SPDX-License-Identifier: Apache-2.0
"""tools/train/choose_slack.py: runs `rarm choose-slack` on held-out clips and stores its κ in the config."""
import json
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np

import pytest

from rarm_ref import checkpoint, safetensors_io
from square_videos import write_video_folder

TOOLS = pathlib.Path(__file__).resolve().parents[3] / "tools"
TINY_MODEL = pathlib.Path(__file__).resolve().parents[2] / "data/tiny_model.safetensors"
RARM = pathlib.Path(os.environ.get("RARM_BUILD_DIR", TOOLS.parent / "build")).resolve() / "cli" / "rarm"
pytestmark = pytest.mark.skipif(not RARM.exists(), reason=f"{RARM} is not built")


def test_choose_slack_writes_a_spread_slack(tmp_path):
    clips = tmp_path / "heldout"
    write_video_folder(clips, 20, [(0, 0, 255), (0, 255, 0), (255, 0, 0)], 3)
    model = tmp_path / "model.safetensors"
    shutil.copy(TINY_MODEL, model)
    result = subprocess.run([sys.executable, "-m", "train.choose_slack", "--model", str(model), "--data",
                             str(clips), "--write", "--threads", "1", "--rarm", str(RARM)],
                            cwd=TOOLS, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    chosen = [line for line in result.stdout.splitlines() if line.endswith("<- chosen")]
    assert len(chosen) == 1
    rates = [float(x) for x in chosen[0].split()[1:4]]
    assert all(0.0 <= r <= 1.0 for r in rates)
    config = json.loads(safetensors_io.read(model)[1][checkpoint.CONFIG_KEY])
    assert config["gate_slack_unit"] == "spread"
    assert config["gate_slack"] == float(chosen[0].split()[0])
    before, _ = safetensors_io.read(TINY_MODEL)
    after, _ = safetensors_io.read(model)
    assert all(np.array_equal(before[k], after[k]) for k in before)  # only the config changed
    checkpoint.load(model)


def test_choose_slack_needs_two_clips(tmp_path):
    clips = tmp_path / "heldout"
    write_video_folder(clips, 20, [(0, 0, 255)], 0)
    result = subprocess.run([sys.executable, "-m", "train.choose_slack", "--model", str(TINY_MODEL), "--data",
                             str(clips), "--rarm", str(RARM)], cwd=TOOLS, capture_output=True, text=True, timeout=300)
    assert result.returncode != 0 and "at least 2 videos" in result.stderr
