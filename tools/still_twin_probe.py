#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Does a comparator follow the objects or only the arm? Scores held-out still twins against their clips.

  /usr/bin/python3 tools/still_twin_probe.py --model models/rarm-tiny.safetensors [--model M2 ...]

Held-out play clips rendered with still twins (`rarm-sim play --twins --object-share 1 --start-above-object`,
seeds 7910000+, never trained on): in each clip whose objects end up at least 4 cm from their twin's, the
clip is the reference and the success rollout, its twin (the same arm motion, every object held) the failure.
`rarm eval` scores both, with each model at its own default slack and the pixel baseline at the slack its
rule chose (as on docs/reward-quality.md). A comparator that sees only the arm pays the twin what it pays
the clip itself (ratio 1); one that follows the objects stops paying once they differ, so its ratio falls
towards the share of each clip before the objects first moved, printed as the floor.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
from reward_quality import choose_pixel_slack, run  # noqa: E402

HELDOUT_TWINS = (40, 7910000)  # clips, first seed
MOVED = 0.04  # metres between an object and its twin at the clip's last frame
MODES = ("binary", "ungated")


def render_twins(sim: pathlib.Path, out: pathlib.Path, threads: int) -> None:
    if not (out / "manifest.json").exists():
        clips, seed = HELDOUT_TWINS
        run([sim, "play", "--assets", ROOT.parent / "shared/data/metaworld/assets", "--out", out, "--clips", clips,
             "--frames", 64, "--seed", seed, "--jobs", threads, "--twins", "--object-share", 1,
             "--start-above-object", "--quiet"])


def moved_clips(folder: pathlib.Path) -> list[dict]:
    return [e for e in json.loads((folder / "manifest.json").read_text()) if e["object_offset"][-1] >= MOVED]


def summarise(reports: list[dict]) -> dict[str, dict[str, dict]]:
    """comparator → mode → {twin/clip reward ratio over all clips, mean final progress of both}."""
    totals: dict[str, dict[str, dict]] = {}
    for report in reports:
        for task in report["tasks"]:
            if task["task"] == "mean":
                continue
            for mode, result in task["modes"].items():
                clean = result["clean"]
                t = totals.setdefault(task["comparator"], {}).setdefault(mode, {"clip": [], "twin": [],
                                                                              "clip_p": [], "twin_p": []})
                t["clip"].append(clean["success_reward"])
                t["twin"].append(clean["failure_reward"])
                t["clip_p"].append(clean["success_final_progress"])
                t["twin_p"].append(clean["failure_final_progress"])
    return {name: {mode: {"ratio": sum(t["twin"]) / sum(t["clip"]) if sum(t["clip"]) else float("nan"),
                          "clip_progress": float(np.mean(t["clip_p"])), "twin_progress": float(np.mean(t["twin_p"]))}
                   for mode, t in modes.items()}
            for name, modes in totals.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", type=pathlib.Path, default=ROOT / "build")
    parser.add_argument("--model", type=pathlib.Path, action="append", required=True)
    parser.add_argument("--twins", type=pathlib.Path, default=ROOT / "runs/play-twins-heldout",
                        help="held-out clips with twins (rendered there if missing)")
    parser.add_argument("--heldout", type=pathlib.Path, default=ROOT / "runs/play-heldout",
                        help="the play clips the pixel baseline's slack is chosen on (rendered there if missing)")
    parser.add_argument("--work", type=pathlib.Path, default=ROOT / "runs/still-twin-probe")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--skip-done", action="store_true", help="reuse the reports of an interrupted run")
    args = parser.parse_args()
    rarm, sim = args.build / "cli/rarm", args.build / "sim/rarm-sim"
    twins, work = args.twins.resolve(), args.work.resolve()
    work.mkdir(parents=True, exist_ok=True)
    render_twins(sim, twins, args.threads)
    clips = moved_clips(twins)
    if not clips:
        sys.exit(f"{twins}: no clip whose objects moved {MOVED} m")
    pixel_slack = choose_pixel_slack(rarm, sim, args.model[0].resolve(), args.heldout.resolve(),
                                     work / "pixel-slack.json", args)
    reports = []
    for m, model in enumerate(args.model):
        baselines = ["--baselines", "pixels", "--pixel-slack", pixel_slack] if m == 0 else ["--baselines", "none"]
        for clip in clips:
            report = work / f"{model.stem}-{pathlib.Path(clip['id']).name}.json"
            if not (args.skip_done and report.exists()):
                run([rarm, "eval", "--reference", twins / clip["id"], "--task", clip["id"], "--model",
                     model.resolve(), "--successes", twins / clip["id"], "--failures", twins / clip["twin"],
                     *baselines, "--modes", ",".join(MODES), "--no-audit", "--threads", args.threads, "--quiet",
                     "--json", report], stdout=sys.stderr)
            reports.append(json.loads(report.read_text()))
    first_moved = [next(i for i, o in enumerate(c["object_offset"]) if o >= MOVED) / len(c["object_offset"])
                   for c in clips]
    summary = summarise(reports)
    (work / "summary.json").write_text(json.dumps({"clips": [c["id"] for c in clips], "floor": np.mean(first_moved),
                                                   "comparators": summary}, indent=1))
    print(f"{len(clips)} held-out clips whose objects moved >= {MOVED} m ({twins}); floor "
          f"{np.mean(first_moved):.2f} (share of each clip before its objects differ)\n")
    print("| comparator | mode | twin/clip reward ↓ | clip final progress | twin final progress |")
    print("|---|---|---|---|---|")
    for name, modes in summary.items():
        for mode, s in modes.items():
            print(f"| {name} | {mode} | {s['ratio']:.2f} | {s['clip_progress']:.2f} | {s['twin_progress']:.2f} |")


if __name__ == "__main__":
    main()
