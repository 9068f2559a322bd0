# SPDX-License-Identifier: Apache-2.0
"""tools/progress_oracle.py on hand-made task-progress curves: the runtime's scoring schedule and binary rule."""
import json

import pytest

from progress_oracle import binary_reward, oracle

LINEAR = [t / 10 for t in range(11)]          # 0, 0.1, …, 1
STALLED = [min(t / 10, 0.5) for t in range(11)]  # stops at half


def test_a_copy_of_the_reference_is_paid_every_new_clip():
    # Clips of 2 frames at stride 1: clip j ends at frame j + 1 (progress (j+1)/10), 10 clips, labels j/9.
    # Scored frames 1…10 match clips 0…9: the latch rises at frames 2…10.
    assert binary_reward(LINEAR, LINEAR, span=1, score_every=1, window_step=1) == 9
    assert binary_reward(LINEAR, STALLED, span=1, score_every=1, window_step=1) == 4
    # Every second frame scored (1, 3, …, 9) against clips every second frame (ending at 1, 3, …, 9).
    assert binary_reward(LINEAR, LINEAR, span=1, score_every=2, window_step=2) == 4


def test_a_rollout_that_never_moves_the_task_earns_nothing():
    # Progress 0 is nearest to the first clip's 0.1: label 0, never above the latch.
    assert binary_reward(LINEAR, [0.0] * 11, span=1, score_every=1, window_step=1) == 0


def test_a_reference_too_short_for_a_clip_is_an_error():
    with pytest.raises(ValueError, match="too short"):
        binary_reward([0.0, 1.0], LINEAR, span=4, score_every=1, window_step=1)


def test_ratio_per_task_and_failure_mode(tmp_path):
    curves = {"reference": LINEAR, "success": LINEAR, "stall": STALLED, "idle": [0.0] * 11}
    episodes = []
    for name, curve in curves.items():
        (tmp_path / f"{name}.json").write_text(json.dumps({"progress": curve}))
        role = "failure" if name in ("stall", "idle") else name
        episodes.append({"task": "a", "role": role, "failure_mode": name, "video": f"{name}.mp4",
                         "sidecar": f"{name}.json"})
    (tmp_path / "manifest.json").write_text(json.dumps({"episodes": episodes}))
    for rotate in (False, True):  # both successful episodes are the same curve
        result = oracle(tmp_path / "manifest.json", rotate, span=1, score_every=1, window_step=1)
        assert result["failure_success_ratio"]["a"] == pytest.approx((4 + 0) / 2 / 9)
        assert result["mean"] == pytest.approx(2 / 9)
        assert result["failure_modes"] == pytest.approx({"stall": 4 / 9, "idle": 0.0})


def test_a_task_without_a_failure_or_a_sidecar_progress_is_an_error(tmp_path):
    (tmp_path / "ref.json").write_text(json.dumps({"progress": LINEAR}))
    (tmp_path / "bare.json").write_text(json.dumps({"steps": 10}))
    episodes = [{"task": "a", "role": "reference", "video": "ref.mp4", "sidecar": "ref.json"},
                {"task": "a", "role": "success", "video": "s.mp4", "sidecar": "ref.json"}]
    (tmp_path / "manifest.json").write_text(json.dumps({"episodes": episodes}))
    with pytest.raises(ValueError, match="task a needs a reference, a success and a failure"):
        oracle(tmp_path / "manifest.json", False, span=1, score_every=1, window_step=1)
    episodes.append({"task": "a", "role": "failure", "video": "f.mp4", "sidecar": "bare.json"})
    (tmp_path / "manifest.json").write_text(json.dumps({"episodes": episodes}))
    with pytest.raises(ValueError, match="bare.json has no per-frame 'progress'"):
        oracle(tmp_path / "manifest.json", False, span=1, score_every=1, window_step=1)
