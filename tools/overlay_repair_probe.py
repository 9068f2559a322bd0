#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Would repairing a static overlay on both sides hold the reward under glare or an occluder? A probe, not the runtime.

  /usr/bin/python3 tools/overlay_repair_probe.py --benchmark runs/benchmark/manifest.json [--out results.json]

Glare and an occluder that stay put in the camera's image for the whole episode are not undone by any frame
transform of the runtime, and the model does not match through them. This probe repairs them from the episode's
first frame: the overlay is where that frame looks unlike anything the demonstration ever shows at the same pixel
(by more than --level levels in some channel), cleaned up, with its holes filled and grown by --grow pixels; an
episode whose overlay covers less than --min-area of the frame is left as it is (objects that start elsewhere
than in the demonstration cover up to 3 % of the benchmark's frames). Under the overlay, every frame of the
rollout and of the demonstration shows the same fill (--fill demonstration: the demonstration's first frame;
episode: the episode's first frame), and the demonstration is encoded again for that episode. Rewards come from
the runtime's own RewardSession (binary; ungated replayed from the same score rows), one scored step in 5, clips
every 4 frames, as docs/experimental.md's table. The perturbations are eval/perturbations.cpp's, redrawn here.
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


def fill_holes(mask: np.ndarray) -> np.ndarray:
    """`mask` with every region it encloses (not reachable from the border) added."""
    outside = np.pad(~mask, 1, constant_values=True).astype(np.uint8)
    cv2.floodFill(outside, None, (0, 0), 2)
    return mask | (outside[1:-1, 1:-1] == 1)


def overlay_mask(demonstration: np.ndarray, first_frame: np.ndarray, level: int, grow: int,
                 min_area: float) -> np.ndarray | None:
    """Where `first_frame` looks unlike every frame of `demonstration` [N, H, W, 3] at that pixel; None if small."""
    unlike = np.full(first_frame.shape[:2], 255, np.int16)
    for frame in demonstration:  # per pixel, the least difference to any demonstration frame
        np.minimum(unlike, np.abs(frame.astype(np.int16) - first_frame).max(axis=2), out=unlike)
    mask = (unlike > level).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))  # specks
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))  # cracks
    mask = fill_holes(mask.astype(bool)).astype(np.uint8)
    if grow:
        mask = cv2.dilate(mask, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * grow + 1, 2 * grow + 1)))
    mask = mask.astype(bool)
    return mask if mask.mean() >= min_area else None


def exact_mask(perturbation, shape) -> np.ndarray | None:
    """The pixels `perturbation` changes on flat frames (the overlay known exactly); None for no change."""
    mask = np.zeros(shape[:2], bool)
    for value in (0, 60):
        flat = np.full(shape, value, np.uint8)
        mask |= np.abs(perturbation(flat).astype(np.int16) - flat).max(axis=2) > 8
    return mask if mask.any() else None


class Scorer:
    def __init__(self, rarm, model, args):
        self.rarm, self.model, self.args = rarm, model, args

    def reference(self, frames: np.ndarray):
        return self.rarm.Reference.from_frames(np.ascontiguousarray(frames), self.model, window_step=WINDOW_STEP,
                                               threads=self.args.threads)

    def episode(self, demonstration: np.ndarray, reference, frames: np.ndarray, known_mask=None) -> dict:
        """Binary and ungated return of `frames`, repaired first when an overlay is found; its area."""
        a = self.args
        mask = known_mask if a.mask == "exact" else overlay_mask(demonstration, frames[0], a.level, a.grow,
                                                                   a.min_area)
        if mask is not None:
            fill = demonstration[0] if a.fill == "demonstration" else frames[0].copy()
            demonstration = np.where(mask[None, ..., None], fill, demonstration)
            reference = self.reference(demonstration)
            frames = np.where(mask[None, ..., None], fill, frames)
        session = self.rarm.RewardSession(reference, score_every=SCORE_EVERY, keep_scores=True, threads=a.threads)
        steps = session.push_all(np.ascontiguousarray(frames))
        ungated = self.rarm.ProgressGate.from_calibration(reference.calibration, mode="ungated",
                                                          score_every=SCORE_EVERY, window_step=WINDOW_STEP)
        return {"binary": sum(s.reward for s in steps),
                "ungated": sum(ungated.score(np.asarray(s.scores, np.float32)).reward for s in steps if s.scored),
                "overlay_area": 0.0 if mask is None else float(mask.mean())}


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

    scorer = Scorer(rarm, rarm.Model.load(str(args.model)), args)
    manifest = json.loads(args.benchmark.read_text())
    folder = args.benchmark.parent
    tasks = list(manifest["seeds"])
    results, audit = {}, {}
    for i, task in enumerate(tasks):
        demonstration = rarm.read_frames(str(next((folder / task).glob("reference_*.mp4"))))
        reference = scorer.reference(demonstration)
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
                    scored[kind].append(scorer.episode(demonstration, reference, frames, known))
                    if kind == "success":
                        scored["reversed"].append(scorer.episode(demonstration, reference, frames[::-1], known))
        if not args.no_audit:
            first = rollouts["success"][0]
            other = rarm.read_frames(str(sorted((folder / tasks[(i + 1) % len(tasks)]).glob("success_*.mp4"))[0]))
            probes = {"frozen": np.stack([first[len(first) // 2]] * len(first)),
                      "first frame held": np.stack([first[0]] * len(first)),
                      "shuffled": first[np.random.default_rng(7).permutation(len(first))],
                      "reversed reference": demonstration[::-1], "other task": other}
            audit[task] = {name: scorer.episode(demonstration, reference, frames) for name, frames in probes.items()}
        print(f"{task}: done", file=sys.stderr, flush=True)
    summary = summarise(results)
    print(table(summary, audit_summary(audit, results)))
    if args.out:
        args.out.write_text(json.dumps({"options": {k: str(v) for k, v in vars(args).items()}, "summary": summary,
                                        "audit": audit, "episodes": results}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
