#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Chooses a checkpoint's default gate slack in units of the reference's score spread, on held-out
training-domain clips only (never benchmark rollouts), and writes it into the checkpoint's config.

  /usr/bin/python3 -m train.choose_slack --model M.safetensors --data ../runs/play-heldout [--write]

Each held-out clip serves as a reference. The gate (model.md §3: confident ⇔ g(c, r_j*) ≥ m_j* − κ·spread)
should accept a copy of the clip that looks different (a random crop and colour jitter, like a rollout
under other lighting and object placement) when it matches the right moment (within --tolerance clips),
and reject the clip played backwards and clips of other videos. κ is chosen from a grid to maximise
(true accepts − false accepts), with the false rate the mean over reversed and other-video clips.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys

import numpy as np
import torch

TOOLS = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(TOOLS))
from rarm_ref import checkpoint, safetensors_io  # noqa: E402
from rarm_ref.preprocess import preprocess  # noqa: E402
from train.adapt import encode_view  # noqa: E402
from train.sampler import ClipSampler, SamplerConfig  # noqa: E402
from train.videos import load_videos  # noqa: E402

GRID = np.round(np.arange(0.25, 6.01, 0.25), 2)
# The "changed copy": milder than training's augmentation, like a rollout under other lighting and object
# placement filmed by the same camera.
CHANGE = SamplerConfig(crop_scale=(0.8, 1.0), jitter=0.15)


def off_diagonal_std(scores: np.ndarray) -> float:
    """The runtime's score spread (src/session: calibrate_gate)."""
    m = scores.shape[0]
    return float(scores[~np.eye(m, dtype=bool)].std()) if m > 1 else 0.0


@torch.no_grad()
def gate_rates(model, videos: list[dict], tolerance: int, seed: int) -> dict[str, np.ndarray]:
    """Per κ of GRID: rate of accepted correct matches of the changed copy, and accept rates of the reversed
    clip and of another video's clips; means over `videos`."""
    cfg = model.cfg
    sampler = ClipSampler(None, cfg, CHANGE, seed)
    pooled = [encode_view(model, np.stack([preprocess(f, cfg) for f in v["frames"]])) for v in videos]
    stride = cfg.frame_stride
    true_accept, reversed_accept, other_accept = [], [], []
    for i, video in enumerate(videos):
        x_ref = model.encode_clips(model.clips(pooled[i], stride))
        scores = model.comparator.score_matrix(x_ref, x_ref).numpy()
        spread, m = off_diagonal_std(scores), scores.max(axis=1)
        changed = encode_view(model, sampler.augment(video["frames"], flip=False))
        queries = {
            "changed": model.encode_clips(model.clips(changed, stride)),
            "reversed": model.encode_clips(model.clips(torch.flip(pooled[i], dims=[0]), stride)),
            "other": model.encode_clips(model.clips(pooled[(i + 1) % len(videos)], stride)),
        }
        rows = {k: model.comparator.score_matrix(q, x_ref).numpy() for k, q in queries.items()}
        for kind, out in (("changed", true_accept), ("reversed", reversed_accept), ("other", other_accept)):
            r = rows[kind]
            best = r.argmax(axis=1)
            best_score = r[np.arange(len(best)), best]
            accepted = best_score[None, :] >= m[best][None, :] - GRID[:, None] * spread
            if kind == "changed":
                accepted &= np.abs(best - np.arange(len(best)))[None, :] <= tolerance
            out.append(accepted.mean(axis=1))
    return {"true": np.mean(true_accept, axis=0), "reversed": np.mean(reversed_accept, axis=0),
            "other": np.mean(other_accept, axis=0)}


def write_slack(path: pathlib.Path, kappa: float) -> None:
    tensors, metadata = safetensors_io.read(path)
    config = json.loads(metadata[checkpoint.CONFIG_KEY])
    config["gate_slack"], config["gate_slack_unit"] = float(kappa), "spread"
    metadata[checkpoint.CONFIG_KEY] = json.dumps(config)
    safetensors_io.write(path, tensors, metadata)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=pathlib.Path, required=True)
    parser.add_argument("--data", type=pathlib.Path, required=True,
                        help="held-out clips (manifest.json + frame folders), e.g. rarm-sim play with seeds "
                             "outside the training set")
    parser.add_argument("--tolerance", type=int, default=2, help="clips a correct match may be off by")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--write", action="store_true", help="store the chosen κ in --model's config")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    model = checkpoint.load(args.model).eval()
    span = (model.cfg.clip_length - 1) * model.cfg.frame_stride + 1
    videos = load_videos(args.data, span + 2)
    if len(videos) < 2:
        raise SystemExit(f"{args.data}: need at least 2 videos of {span + 2}+ frames, found {len(videos)}")
    rates = gate_rates(model, videos, args.tolerance, args.seed)
    false = (rates["reversed"] + rates["other"]) / 2
    best = int(np.argmax(rates["true"] - false))
    print(f"{len(videos)} held-out clips; accept rates per slack κ (units of score spread):")
    print(f"{'κ':>6} {'changed copy, right place':>26} {'reversed':>9} {'other video':>12}")
    for k, kappa in enumerate(GRID):
        mark = "  <- chosen" if k == best else ""
        print(f"{kappa:6.2f} {rates['true'][k]:26.3f} {rates['reversed'][k]:9.3f} {rates['other'][k]:12.3f}{mark}")
    if args.write:
        write_slack(args.model, GRID[best])
        print(f"wrote gate_slack {GRID[best]} (spread) into {args.model}")


if __name__ == "__main__":
    main()
