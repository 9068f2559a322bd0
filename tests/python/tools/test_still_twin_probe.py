# SPDX-License-Identifier: Apache-2.0
"""tools/still_twin_probe.py: which clips it probes and how it sums rewards, on hand-made reports."""
import json
import math

import pytest

from still_twin_probe import moved_clips, summarise


def report(clip_id, comparator, clip_reward, twin_reward, clip_progress=1.0, twin_progress=0.5):
    clean = {"success_reward": clip_reward, "failure_reward": twin_reward,
             "success_final_progress": clip_progress, "failure_final_progress": twin_progress}
    mean = {"task": "mean", "comparator": comparator, "modes": {"binary": {"clean": {**clean, "success_reward": 99}}}}
    return {"tasks": [{"task": clip_id, "comparator": comparator, "modes": {"binary": {"clean": clean}}}, mean]}


def test_rewards_are_summed_over_clips_before_the_ratio():
    reports = [report("play/00000", "m", 10.0, 10.0), report("play/00001", "m", 30.0, 0.0, twin_progress=0.1),
               report("play/00000", "pixels", 0.0, 0.0)]
    summary = summarise(reports)
    assert summary["m"]["binary"]["ratio"] == pytest.approx(10.0 / 40.0)  # not the mean of 1.0 and 0.0
    assert summary["m"]["binary"]["twin_progress"] == pytest.approx(0.3)
    assert math.isnan(summary["pixels"]["binary"]["ratio"])  # nothing paid to the clip: no ratio


def test_only_clips_whose_objects_end_apart_are_probed(tmp_path):
    entries = [{"id": "play/00000", "twin": "twin/00000", "object_offset": [0.0, 0.05, 0.06]},
               {"id": "play/00001", "twin": "twin/00001", "object_offset": [0.0, 0.05, 0.01]},
               {"id": "play/00002", "twin": "twin/00002", "object_offset": [0.0, 0.0, 0.0]}]
    (tmp_path / "manifest.json").write_text(json.dumps(entries))
    assert [c["id"] for c in moved_clips(tmp_path)] == ["play/00000"]
