#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""What the paper's binary reward pays on a benchmark split when the comparator knows the task's progress.

  /usr/bin/python3 tools/progress_oracle.py --benchmark runs/benchmark/manifest.json [--rotate-references]
      [--stride 2 --clip-length 5 --score-every 5 --window-step 4] [--json OUT.json]

The benchmark's sidecars hold each frame's task progress (Meta-World's own measure, e.g. the drawer's opening
over its travel). This oracle stands in for the comparator: at each scored frame of a rollout its match is the
reference clip whose last frame's task progress is nearest to the rollout's (ties: the lowest clip), and the
match is always accepted. Everything else is the runtime's rule (model.md §3): the clips, the frames that are
scored, the progress labels j/(M−1), the latched progress and its binary reward. So its failure/success ratio
is what a comparator that sees exactly the task's progress, and nothing of the arm, would earn under this
reward on these rollouts: a ceiling for the metric, not a model.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys


def binary_reward(reference: list[float], rollout: list[float], span: int, score_every: int,
                  window_step: int) -> float:
    """The binary reward's sum over `rollout` (per-frame task progress) against `reference`'s clips."""
    last_frames = range(span, len(reference), window_step)
    clip_progress = [reference[f] for f in last_frames]
    count = len(clip_progress)
    if count == 0:
        raise ValueError(f"a reference of {len(reference)} frames is too short for one clip spanning {span + 1}")
    labels = [j / (count - 1) if count > 1 else 1.0 for j in range(count)]
    progress, total = 0.0, 0
    for t in range(span, len(rollout), score_every):
        match = min(range(count), key=lambda j: (abs(clip_progress[j] - rollout[t]), j))
        if labels[match] > progress:
            progress = labels[match]
            total += 1
    return float(total)


def oracle(manifest: pathlib.Path, rotate: bool, span: int, score_every: int, window_step: int) -> dict:
    """Per task and as the mean over tasks: the failure/success ratio, and each failure's share by mode."""
    data = json.loads(manifest.read_text())
    progress = {}
    for e in data["episodes"]:
        sidecar = manifest.parent / e["sidecar"]
        curve = json.loads(sidecar.read_text()).get("progress")
        if not curve:
            raise ValueError(f"{sidecar} has no per-frame 'progress' (is it a rarm-sim benchmark sidecar?)")
        progress[e["video"]] = curve
    tasks, by_mode = {}, {}
    for task in dict.fromkeys(e["task"] for e in data["episodes"]):
        episodes = [e for e in data["episodes"] if e["task"] == task]
        successful = [e for e in episodes if e["role"] in ("reference", "success")]
        failures = [e for e in episodes if e["role"] == "failure"]
        references = successful if rotate else [e for e in successful if e["role"] == "reference"]
        if len(successful) < 2 or not failures or not references:
            raise ValueError(f"{manifest}: task {task} needs a reference, a success and a failure")
        ratios = []
        for ref in references:
            def reward(e):
                return binary_reward(progress[ref["video"]], progress[e["video"]], span, score_every, window_step)
            success = sum(reward(e) for e in successful if e is not ref) / (len(successful) - 1)
            failure = [reward(e) for e in failures]
            ratios.append(sum(failure) / len(failure) / success if success > 0 else float("nan"))
            for e, f in zip(failures, failure):
                by_mode.setdefault(e["failure_mode"], []).append(f / success if success > 0 else float("nan"))
        tasks[task] = sum(ratios) / len(ratios)
    return {"failure_success_ratio": tasks,
            "mean": sum(tasks.values()) / len(tasks),
            "failure_modes": {mode: sum(v) / len(v) for mode, v in by_mode.items()}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--benchmark", type=pathlib.Path, required=True, help="a benchmark split's manifest.json")
    parser.add_argument("--rotate-references", action="store_true",
                        help="each successful episode in turn as the reference, as rarm eval --rotate-references")
    parser.add_argument("--stride", type=int, default=2, help="frames between a clip's frames (rarm-tiny: 2)")
    parser.add_argument("--clip-length", type=int, default=5, help="frames of a clip (rarm-tiny: 5)")
    parser.add_argument("--score-every", type=int, default=5)
    parser.add_argument("--window-step", type=int, default=4)
    parser.add_argument("--json", type=pathlib.Path, help="write the result here as JSON")
    args = parser.parse_args()
    if min(args.stride, args.clip_length, args.score_every, args.window_step) < 1:
        sys.exit("--stride, --clip-length, --score-every and --window-step must be >= 1")
    try:
        result = oracle(args.benchmark, args.rotate_references, (args.clip_length - 1) * args.stride,
                        args.score_every, args.window_step)
    except (OSError, ValueError, KeyError) as e:
        sys.exit(f"progress_oracle: {e}")
    print("| task | failure/success (binary, task-progress oracle) |\n|---|---|")
    for task, ratio in result["failure_success_ratio"].items():
        print(f"| {task} | {ratio:.2f} |")
    print(f"| mean | {result['mean']:.2f} |\n\nEach failure mode's reward over its task's mean success reward:")
    for mode, share in result["failure_modes"].items():
        print(f"- {mode}: {share:.2f}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
