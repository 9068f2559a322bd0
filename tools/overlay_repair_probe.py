#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Overlay repair (rarm.OverlayRepairSession) on the benchmark under glare and an occluder, with its bounds.

  /usr/bin/python3 tools/overlay_repair_probe.py --benchmark runs/benchmark/manifest.json [--out results.json]

`rarm eval` does not take overlay repair (it needs the demonstration encoded again per episode, and so a gate
calibration per episode), so this scores the benchmark's rollouts, clean and under eval/perturbations.cpp's glare
and occluder (redrawn here), through rarm.OverlayRepairSession, one scored step in 5, clips every 4 frames, as
docs/experimental.md's table: mean binary reward of the successes, its share of the clean one, failure/success,
rollouts played backwards, and the reward-hacking probes of `rarm eval`'s audit. Bounds: `--mask exact` repairs
the pixels the perturbation changes instead of the overlay found; `--fill episode` shows the episode's own first
frame under the overlay instead of the demonstration's. Ungated rewards are replayed from the same score rows.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys

import cv2
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCORE_EVERY, WINDOW_STEP = 5, 4


def glare(frame: np.ndarray) -> np.ndarray:
    """eval/perturbations.cpp's glare: two blurred saturating highlights."""
    h, w = frame.shape[:2]
    light = np.zeros_like(frame)
    for centre in ((w * 3 // 10, h * 4 // 10), (w * 7 // 10, h * 6 // 10)):
        cv2.ellipse(light, centre, (w // 8, h // 12), 20, 0, 360, (255, 255, 240), cv2.FILLED)
    return cv2.add(frame, cv2.GaussianBlur(light, (0, 0), max(1.0, w / 40.0)))


def occlusion(frame: np.ndarray) -> np.ndarray:
    """eval/perturbations.cpp's occluder: a grey box over the middle quarter of the frame."""
    h, w = frame.shape[:2]
    out = frame.copy()
    out[h // 4:h // 4 + h // 2, w // 4:w // 4 + w // 2] = 128
    return out


PERTURBATIONS = {"clean": lambda frame: frame, "glare": glare, "occlusion": occlusion}


def exact_mask(perturbation, shape) -> np.ndarray | None:
    """The pixels `perturbation` changes on flat frames (the overlay known exactly); None for no change."""
    mask = np.zeros(shape[:2], bool)
    for value in (0, 60):
        flat = np.full(shape, value, np.uint8)
        mask |= np.abs(perturbation(flat).astype(np.int16) - flat).max(axis=2) > 8
    return mask if mask.any() else None


class Scorer:
    """Scores episodes against one task's demonstration: through rarm.OverlayRepairSession (the overlay found,
    the demonstration's first frame as the fill), or, for the bounds, with the overlay known exactly or the
    episode's own first frame as the fill, repaired here on the same rule."""

    def __init__(self, rarm, model, args, demonstration: np.ndarray):
        self.rarm, self.model, self.args, self.demonstration = rarm, model, args, demonstration
        self.plain = self.reference(demonstration)
        self.repairing = rarm.OverlayRepairSession(
            demonstration, model, window_step=WINDOW_STEP, score_every=SCORE_EVERY, keep_scores=True,
            threads=args.threads, level=args.level, grow=args.grow, min_area=args.min_area)

    def reference(self, frames: np.ndarray):
        return self.rarm.Reference.from_frames(np.ascontiguousarray(frames), self.model, window_step=WINDOW_STEP,
                                               threads=self.args.threads)

    def episode(self, frames: np.ndarray, known_mask=None) -> dict:
        """Binary and ungated return of `frames`, repaired first when an overlay is found; its area."""
        a, rarm = self.args, self.rarm
        frames = np.ascontiguousarray(frames)
        if a.mask == "detected" and a.fill == "demonstration":
            self.repairing.reset()
            steps = self.repairing.push_all(frames)
            reference, area = self.repairing.reference, self.repairing.overlay_area
        else:
            mask = known_mask if a.mask == "exact" else rarm.find_overlay(
                self.demonstration, frames[0], level=a.level, grow=a.grow, min_area=a.min_area)
            reference, area = self.plain, 0.0
            if mask is not None:
                fill = self.demonstration[0] if a.fill == "demonstration" else frames[0].copy()
                reference = self.reference(np.where(mask[None, ..., None], fill, self.demonstration))
                frames = np.ascontiguousarray(np.where(mask[None, ..., None], fill, frames))
                area = float(mask.mean())
            steps = rarm.RewardSession(reference, score_every=SCORE_EVERY, keep_scores=True,
                                       threads=a.threads).push_all(frames)
        ungated = rarm.ProgressGate.from_calibration(reference.calibration, mode="ungated", score_every=SCORE_EVERY,
                                                     window_step=WINDOW_STEP)
        return {"binary": sum(s.reward for s in steps),
                "ungated": sum(ungated.score(np.asarray(s.scores, np.float32)).reward for s in steps if s.scored),
                "overlay_area": area}


def summarise(results: dict) -> dict:
    """Per perturbation and mode, as docs/experimental.md reports them: the mean over tasks of each task's mean
    success reward, its share of the clean one, the mean of the tasks' failure/success ratios, and the share of
    episodes repaired. `results[task][perturbation][kind]` lists episode() dicts."""
    out = {}
    tasks = list(results)
    for perturbation in results[tasks[0]]:
        row = {}
        for mode in ("binary", "ungated"):
            def mean_return(task, kind, p=perturbation):
                return float(np.mean([e[mode] for e in results[task][p][kind]]))
            success = np.mean([mean_return(t, "success") for t in tasks])
            ratios = [mean_return(t, "failure") / mean_return(t, "success") for t in tasks
                      if mean_return(t, "success") > 0]
            clean = np.mean([mean_return(t, "success", "clean") for t in tasks]) if "clean" in results[tasks[0]] \
                else float("nan")
            row[mode] = {"success_reward": float(success), "share_of_clean": float(success / clean),
                         "failure_success": float(np.mean(ratios)) if ratios else float("nan"),
                         "reversed_reward": float(np.mean([mean_return(t, "reversed") for t in tasks]))}
        episodes = [e for t in tasks for kind in results[t][perturbation].values() for e in kind]
        row["repaired"] = float(np.mean([e["overlay_area"] > 0 for e in episodes]))
        out[perturbation] = row
    return out


def audit_summary(audit: dict, results: dict) -> dict:
    """Each probe's binary reward relative to its task's mean clean success reward (as `rarm eval`'s audit), mean
    over tasks, and the largest overlay found on it (0: left as it is, so paid as with the paper's gate)."""
    if not audit or "clean" not in next(iter(results.values())):
        return {}
    out = {}
    for probe in next(iter(audit.values())):
        success = {t: np.mean([e["binary"] for e in results[t]["clean"]["success"]]) for t in audit}
        relative = [audit[t][probe]["binary"] / success[t] for t in audit if success[t] > 0]
        out[probe] = {"relative_reward": float(np.mean(relative)) if relative else float("nan"),
                      "largest_overlay": max(audit[t][probe]["overlay_area"] for t in audit)}
    return out


def table(summary: dict, audit: dict) -> str:
    lines = ["| rollouts | mode | success reward | share of clean | failure/success | reversed | repaired |",
             "|---|---|---|---|---|---|---|"]
    for perturbation, row in summary.items():
        for mode in ("binary", "ungated"):
            m = row[mode]
            lines.append(f"| {perturbation} | {mode} | {m['success_reward']:.2f} | {m['share_of_clean']:.2f} | "
                         f"{m['failure_success']:.2f} | {m['reversed_reward']:.2f} | {row['repaired']:.2f} |")
    if audit:
        lines += ["", "| probe | reward relative to a success | largest overlay found |", "|---|---|---|"]
        lines += [f"| {p} | {a['relative_reward']:.2f} | {a['largest_overlay']:.3f} |" for p, a in audit.items()]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--benchmark", type=pathlib.Path, required=True, help="manifest.json of rarm-sim benchmark")
    parser.add_argument("--model", type=pathlib.Path, default=ROOT / "models/rarm-tiny.safetensors")
    parser.add_argument("--perturb", default="clean,glare,occlusion")
    parser.add_argument("--mask", choices=("detected", "exact"), default="detected")
    parser.add_argument("--fill", choices=("demonstration", "episode"), default="demonstration")
    parser.add_argument("--level", type=int, default=40)
    parser.add_argument("--grow", type=int, default=3)
    parser.add_argument("--min-area", type=float, default=0.08)
    parser.add_argument("--rollouts", type=int, help="the first N successes and failures of each task only")
    parser.add_argument("--no-audit", action="store_true", help="skip the reward-hacking probes")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--python-build", type=pathlib.Path, default=ROOT / "build/python")
    parser.add_argument("--out", type=pathlib.Path)
    args = parser.parse_args(argv)
    sys.path.insert(0, str(args.python_build))
    import rarm

    model = rarm.Model.load(str(args.model))
    manifest = json.loads(args.benchmark.read_text())
    folder = args.benchmark.parent
    tasks = list(manifest["seeds"])
    results, audit = {}, {}
    for i, task in enumerate(tasks):
        demonstration = rarm.read_frames(str(next((folder / task).glob("reference_*.mp4"))))
        scorer = Scorer(rarm, model, args, demonstration)
        rollouts = {kind: [rarm.read_frames(str(f))
                           for f in sorted((folder / task).glob(f"{kind}_*.mp4"))[:args.rollouts]]
                    for kind in ("success", "failure")}
        results[task] = {}
        for name in args.perturb.split(","):
            perturbation = PERTURBATIONS[name]
            known = exact_mask(perturbation, demonstration.shape[1:])
            scored = results[task][name] = {"success": [], "failure": [], "reversed": []}
            for kind, videos in rollouts.items():
                for video in videos:
                    frames = np.stack([perturbation(f) for f in video])
                    scored[kind].append(scorer.episode(frames, known))
                    if kind == "success":
                        scored["reversed"].append(scorer.episode(frames[::-1], known))
        if not args.no_audit:
            first = rollouts["success"][0]
            other = rarm.read_frames(str(sorted((folder / tasks[(i + 1) % len(tasks)]).glob("success_*.mp4"))[0]))
            probes = {"frozen": np.stack([first[len(first) // 2]] * len(first)),
                      "first frame held": np.stack([first[0]] * len(first)),
                      "shuffled": first[np.random.default_rng(7).permutation(len(first))],
                      "reversed reference": demonstration[::-1], "other task": other}
            audit[task] = {name: scorer.episode(frames) for name, frames in probes.items()}
        print(f"{task}: done", file=sys.stderr, flush=True)
    summary = summarise(results)
    print(table(summary, audit_summary(audit, results)))
    if args.out:
        args.out.write_text(json.dumps({"options": {k: str(v) for k, v in vars(args).items()}, "summary": summary,
                                        "audit": audit, "episodes": results}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
