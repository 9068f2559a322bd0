# SPDX-License-Identifier: Apache-2.0
"""How often each kind of negative outscores every positive of its anchor, under the training sampler.

A check of what the training objective has taught a checkpoint, in minutes rather than a benchmark run: each
video gives anchors as train.train draws them (its anchor region, positives, a disjoint clip, a time-reversed
clip and, for a video rendered with a still twin, the twin's clip at the anchor's frames once the objects
differ), and for each kind of negative the tool counts the anchors where one of them scores above every
positive. A comparator that cannot tell that kind from a positive is beaten by it about as often as a third of
the time (one negative against two positives); one that has learned it, rarely. Each kind is measured with
the training augmentation (each clip its own crop and colour change) and without it.

    cd tools && /usr/bin/python3 -m train.negatives_check --model ../models/rarm-tiny.safetensors \\
        --data ../runs/play-twins --videos 100 [--json OUT.json]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys

import numpy as np
import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
from rarm_ref import checkpoint  # noqa: E402
from rarm_ref.model import RarmModel  # noqa: E402
from train.loss import encode_sampled_clips  # noqa: E402
from train.sampler import (DISJOINT, POSITIVE, REVERSED, STILL, ClipSampler, SamplerConfig,  # noqa: E402
                           clip_roles, min_frames)
from train.videos import load_videos, video_ids  # noqa: E402

KINDS = {"disjoint": DISJOINT, "reversed": REVERSED, "still twin": STILL}


def sampler_config(augment: bool) -> SamplerConfig:
    """The sampler of `train.train --still-twins`, its twinned anchors always where the objects differ;
    without `augment`, no crop and no colour change."""
    cfg = SamplerConfig(disjoint_negatives=1, still_negatives=1, still_bias=1.0)
    return cfg if augment else dataclasses.replace(cfg, crop_scale=(1.0, 1.0), crop_ratio=(1.0, 1.0), jitter=0.0)


def anchor_scores(model: RarmModel, clips: np.ndarray) -> torch.Tensor:
    """g(anchor, c) for every clip c of one video's clips [K, T, 3, S, S], the anchor first."""
    z = encode_sampled_clips(model, torch.from_numpy(clips))
    return model.comparator.score_matrix(z[:1], z)[0]


def negative_wins(model: RarmModel, videos: list[dict], augment: bool, anchors_per_video: int = 2,
                  seed: int = 0) -> dict:
    """Per kind of negative: anchors that had one, and the fraction of them where one outscored every positive.
    A video's still slot counts as a twin only where the twin's clip was drawn (elsewhere it is disjoint)."""
    cfg = sampler_config(augment)
    sampler = ClipSampler(None, model.cfg, cfg, seed)
    roles = np.asarray(clip_roles(cfg))
    counts = {kind: [0, 0] for kind in KINDS}  # kind: [anchors, wins]
    with torch.no_grad():
        for video in videos:
            for _ in range(anchors_per_video):
                drawn = sampler.video_clips(video)
                scores = anchor_scores(model, np.stack(drawn.clips)).numpy()
                best_positive = scores[roles == POSITIVE].max()
                kind_of = roles.copy()
                kind_of[(roles == STILL) & ~np.asarray(drawn.from_twin)] = DISJOINT
                for kind, role in KINDS.items():
                    if (kind_of == role).any():
                        counts[kind][0] += 1
                        counts[kind][1] += int(scores[kind_of == role].max() > best_positive)
    return {kind: {"anchors": n, "beats_every_positive": wins / n if n else None}
            for kind, (n, wins) in counts.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", type=pathlib.Path, required=True)
    parser.add_argument("--data", type=pathlib.Path, required=True, help="a folder of videos with a manifest.json")
    parser.add_argument("--videos", type=int, default=100,
                        help="the manifest's first N videos, those long enough for the sampler (default 100)")
    parser.add_argument("--anchors", type=int, default=2, help="anchors drawn per video (default 2)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--json", type=pathlib.Path)
    args = parser.parse_args()
    if args.videos < 1 or args.anchors < 1:
        parser.error("--videos and --anchors need at least 1")
    torch.set_num_threads(args.threads)
    model = checkpoint.load(args.model).eval()
    ids = set(video_ids(args.data)[:args.videos])
    videos = load_videos(args.data, min_frames(model.cfg, sampler_config(True)), ids=ids)
    if not videos:
        sys.exit(f"{args.data}: no video long enough for the sampler")
    report = {"model": str(args.model), "data": str(args.data), "videos": len(videos),
              "anchors_per_video": args.anchors}
    for augment in (True, False):
        report["augmented" if augment else "plain"] = negative_wins(model, videos, augment, args.anchors, args.seed)
    print(f"{args.model}, {len(videos)} videos of {args.data}: anchors where a negative beats every positive")
    for kind in KINDS:
        cells = []
        for setting in ("augmented", "plain"):
            r = report[setting][kind]
            cells.append(f"{setting} {r['beats_every_positive']:.2f} of {r['anchors']}" if r["anchors"]
                         else f"{setting} -")
        print(f"  {kind:10s}  " + ", ".join(cells))
    if args.json:
        args.json.write_text(json.dumps(report, indent=1) + "\n")


if __name__ == "__main__":
    main()
