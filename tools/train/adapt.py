#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Adapts a RARM checkpoint to one reference video (beyond the paper; issue 7).

  /usr/bin/python3 -m train.adapt --reference REF.mp4 --model ../models/rarm-tiny.safetensors --out M2
                                  [--minutes 3] [--data DIR ...]                    (from tools/)

The frame encoder stays frozen; the clip encoder and the comparator are fine-tuned with the training
objective on the reference alone: anchors, positives, disjoint and time-reversed negatives all come from the
reference, seen through several fixed augmentations ("views"), so that a rollout that differs in colour,
framing or object placement still matches the right part of it. Clips of other videos are negatives too,
and those videos also contribute anchors of their own (rehearsal), which keeps the comparator from
collapsing onto the reference (a plain fine-tune on the reference made every score equal; see
../shared/design/training-notes.md). Encoder outputs are computed once per view, so a step only runs the
small clip encoder and comparator. Writes a checkpoint the runtime loads like any other.
"""
from __future__ import annotations

import argparse
import pathlib
import sys
import time

import cv2
import numpy as np
import torch

TOOLS = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(TOOLS))
from rarm_ref import checkpoint  # noqa: E402
from rarm_ref.model import RarmModel  # noqa: E402
from rarm_ref.preprocess import preprocess  # noqa: E402
from train.loss import snn_loss_on_clips  # noqa: E402
from train.sampler import ClipSampler, SamplerConfig, clip_roles, min_frames  # noqa: E402
from train.train import learning_rate, parse_source  # noqa: E402
from train.videos import load_videos, video_ids  # noqa: E402

ROOT = TOOLS.parent


def read_video(path: pathlib.Path) -> np.ndarray:
    """uint8 RGB [N, H, W, 3] from a video file or a folder of images (sorted by name)."""
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in (".png", ".jpg", ".jpeg"))
        frames = [cv2.imread(str(p), cv2.IMREAD_COLOR) for p in files]
    else:
        capture = cv2.VideoCapture(str(path))
        frames = []
        while True:
            ok, frame = capture.read()
            if not ok:
                break
            frames.append(frame)
    if not frames or any(f is None for f in frames):
        raise IOError(f"{path}: no readable frames")
    return np.stack([cv2.cvtColor(f, cv2.COLOR_BGR2RGB) for f in frames])


@torch.no_grad()
def encode_view(model: RarmModel, pixels: np.ndarray, batch: int = 32) -> torch.Tensor:
    """Pooled frame tokens [N, G², D] of preprocessed frames [N, 3, S, S]."""
    return torch.cat([model.encode_frames(torch.from_numpy(pixels[i:i + batch]))
                      for i in range(0, len(pixels), batch)])


class CachedVideo:
    """A video's pooled frame tokens under one or more fixed augmentations."""

    def __init__(self, views: list[torch.Tensor]):
        self.views = views
        self.frames = views[0].shape[0]


def cache_video(model: RarmModel, frames: np.ndarray, sampler: ClipSampler, n_views: int) -> CachedVideo:
    """View 0 is the plain preprocessing the runtime applies; the others are random crops and jitters."""
    cfg = model.cfg
    views = [encode_view(model, np.stack([preprocess(f, cfg) for f in frames]))]
    for _ in range(n_views - 1):
        views.append(encode_view(model, sampler.augment(frames, flip=False)))
    return CachedVideo(views)


def batch_tokens(videos: list[CachedVideo], sampler: ClipSampler, rng: np.random.Generator) -> torch.Tensor:
    """Pooled tokens [V·K, T, G², D] of one clip plan per video, each clip from a random view."""
    clips = []
    for video in videos:
        indices, _, _ = sampler.clip_plan(video.frames)
        for idx in indices:
            clips.append(video.views[int(rng.integers(len(video.views)))][torch.from_numpy(idx)])
    return torch.stack(clips)


@torch.no_grad()
def localisation_error(model: RarmModel, reference: CachedVideo, stride: int) -> float:
    """Mean |argmax_j g(c_i, r_j) − i| in clips, for the clips c_i of an augmented view against the plain
    view's clips r_j: how well the model finds each moment of the reference in a changed copy of it."""
    x_ref = model.encode_clips(model.clips(reference.views[0], stride))
    x_query = model.encode_clips(model.clips(reference.views[-1], stride))
    best = model.comparator.score_matrix(x_query, x_ref).argmax(dim=1)
    return float((best - torch.arange(len(best))).abs().float().mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference", type=pathlib.Path, required=True, help="video file or image folder")
    parser.add_argument("--model", type=pathlib.Path, default=ROOT / "models/rarm-tiny.safetensors")
    parser.add_argument("--out", type=pathlib.Path, required=True, help="the adapted checkpoint")
    parser.add_argument("--data", type=parse_source, action="append",
                        help="DIR[:WEIGHT] folders of other videos (negatives and rehearsal anchors); default: "
                             "the shared real videos and, if rendered, runs/play")
    parser.add_argument("--minutes", type=float, default=3.0, help="wall-clock budget of the schedule")
    parser.add_argument("--steps", type=int, default=0, help="fixed step count instead of --minutes")
    parser.add_argument("--views", type=int, default=4, help="augmented copies of the reference")
    parser.add_argument("--others", type=int, default=24, help="other videos drawn from --data")
    parser.add_argument("--anchors", type=int, default=6, help="reference anchors per step")
    parser.add_argument("--rehearsal", type=int, default=6, help="other-video anchors per step")
    parser.add_argument("--lr", type=float, default=1e-4)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    from tqdm import tqdm

    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)
    model = checkpoint.load(args.model)
    model.eval()  # no dropout anywhere; eval() only documents that the encoder is not trained
    for p in model.encoder.parameters():
        p.requires_grad_(False)
    cfg = model.cfg
    # Strides around the runtime's default, since rollouts may run slower or faster than the reference.
    sampler_cfg = SamplerConfig(strides=tuple(sorted({max(1, cfg.frame_stride - 1), cfg.frame_stride,
                                                      cfg.frame_stride + 1})))
    sampler = ClipSampler(None, cfg, sampler_cfg, args.seed)  # clip plans and augmentation only
    roles = clip_roles(sampler_cfg)

    frames = read_video(args.reference)
    if len(frames) < min_frames(cfg, sampler_cfg):
        raise SystemExit(f"{args.reference}: {len(frames)} frames; adaptation needs at least "
                         f"{min_frames(cfg, sampler_cfg)}")
    started = time.time()
    reference = cache_video(model, frames, sampler, args.views)
    data = args.data or [(ROOT.parent / "shared/data/videos", 1.0)] + (
        [(ROOT / "runs/play", 1.0)] if (ROOT / "runs/play/manifest.json").exists() else [])
    # Only the drawn videos are decoded: the play set alone is tens of thousands of frames.
    candidates = [(folder, i) for folder, _ in data for i in video_ids(folder)]
    order = rng.permutation(len(candidates))
    pool = []
    for start in range(0, len(order), args.others):
        if len(pool) >= args.others:
            break
        for folder, _ in data:
            ids = {candidates[k][1] for k in order[start:start + args.others] if candidates[k][0] == folder}
            pool += load_videos(folder, min_frames(cfg, sampler_cfg), ids=ids) if ids else []
    if not pool:
        raise SystemExit(f"no other videos of {min_frames(cfg, sampler_cfg)}+ frames in "
                         f"{', '.join(str(f) for f, _ in data)}: adaptation needs them as negatives")
    chosen = range(min(args.others, len(pool)))
    others = [cache_video(model, pool[i]["frames"], sampler, 1) for i in tqdm(chosen, desc="encode others")]
    print(f"reference: {len(frames)} frames x {args.views} views; {len(others)} other videos; encoded in "
          f"{time.time() - started:.0f} s", file=sys.stderr)

    before = localisation_error(model, reference, cfg.frame_stride)
    trainable = [p for p in model.parameters() if p.requires_grad]
    optimiser = torch.optim.AdamW(trainable, lr=args.lr, weight_decay=0.05)
    rehearsal_anchors = min(args.rehearsal, len(others))
    groups = [0] * args.anchors + list(range(1, rehearsal_anchors + 1))
    step, start = 0, time.time()
    bar = tqdm(total=args.steps or None, unit="step", desc="adapt")
    while True:
        elapsed = time.time() - start
        if args.steps:
            total = args.steps
            if step >= total:
                break
        else:
            if elapsed >= args.minutes * 60:
                break
            total = step + int((args.minutes * 60 - elapsed) / (elapsed / step)) if step >= 5 else 10 ** 9
        for group in optimiser.param_groups:
            group["lr"] = learning_rate(step, total, args.lr, warmup=10)
        rehearsal = [others[i] for i in rng.choice(len(others), size=rehearsal_anchors, replace=False)]
        tokens = batch_tokens([reference] * args.anchors + rehearsal, sampler, rng)
        loss, accuracy = snn_loss_on_clips(model, model.encode_clips(tokens), roles, groups=groups)
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(trainable, 1.0)
        optimiser.step()
        step += 1
        bar.update(1)
        bar.set_postfix(loss=f"{loss.item():.3f}", acc=f"{accuracy.item():.2f}")
    bar.close()
    after = localisation_error(model, reference, cfg.frame_stride)
    checkpoint.export(model, args.out)
    print(f"{step} steps in {(time.time() - start) / 60:.1f} min; localisation error of an augmented copy of "
          f"the reference: {before:.2f} -> {after:.2f} clips; wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
