# SPDX-License-Identifier: Apache-2.0
"""tools/cross_split_eval.py: the manifest that pairs one split's references with another's rollouts."""
import json

import pytest

from cross_split_eval import swap_references


def manifest(folder, seed, tasks=("a", "b")):
    episodes = []
    for task in tasks:
        episodes.append({"task": task, "role": "reference", "seed": seed, "video": f"{task}/reference_{seed}.mp4"})
        episodes.append({"task": task, "role": "success", "seed": seed + 1, "video": f"{task}/success_{seed + 1}.mp4"})
        episodes.append({"task": task, "role": "failure", "seed": seed + 2, "frames_dir": f"{task}/failure_{seed + 2}"})
    folder.mkdir()
    path = folder / "manifest.json"
    path.write_text(json.dumps({"episodes": episodes}))
    return path


def test_references_come_from_one_split_and_rollouts_from_the_other(tmp_path):
    validation, test = manifest(tmp_path / "val", 3000), manifest(tmp_path / "test", 1000)
    out = json.loads(swap_references(validation, test, tmp_path / "out/manifest.json").read_text())
    by_task = {}
    for e in out["episodes"]:
        by_task.setdefault(e["task"], []).append(e)
    assert list(by_task) == ["a", "b"]
    for task, episodes in by_task.items():
        assert [e["role"] for e in episodes] == ["reference", "success", "failure"]
        assert episodes[0]["video"] == str(tmp_path / f"val/{task}/reference_3000.mp4")
        assert episodes[1]["video"] == str(tmp_path / f"test/{task}/success_1001.mp4")
        assert episodes[2]["frames_dir"] == str(tmp_path / f"test/{task}/failure_1002")


def test_splits_with_other_tasks_are_refused(tmp_path):
    with pytest.raises(SystemExit, match="has references for"):
        swap_references(manifest(tmp_path / "val", 3000, ("a",)), manifest(tmp_path / "test", 1000),
                        tmp_path / "out/manifest.json")
