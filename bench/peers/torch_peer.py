#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""PyTorch peer: the reference model (tools/rarm_ref) timed on one rarm checkpoint, in fp32 or bf16.

Measures encoder_ms, encoder_batch8_ms_per_frame and step_ms[M] as bench/peers/README.md defines them.
Run with /usr/bin/python3 and without OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE in the environment.
"""
from __future__ import annotations

import torch
from torch import nn

import peer_common  # also puts tools/, the reference model, on sys.path
from rarm_ref import checkpoint
from rarm_ref.model import RarmModel

SEED = 20261215
CHUNK = 16  # reference clips encoded at a time: the K/V cache itself stays the largest allocation
CHECKED_REFS = 3
CHECK_TOLERANCE = 1e-4


class ScoredStep(nn.Module):
    """One scored step on the reference model's own modules: encode the new frame, build the query clip from
    the T−1 cached pooled frames and it (newest last), encode the clip, and score it against M reference
    clips whose comparator keys/values are cached. `frame_encoder` replaces model.encode_frames (ONNX export).
    """

    def __init__(self, model: RarmModel, frame_encoder: nn.Module | None = None):
        super().__init__()
        self.model = model
        self.frame_encoder = frame_encoder

    def query(self, frame, cached_pooled):
        """frame [1, 3, S, S], cached_pooled [T−1, G², D] → clip representation x [1, n, C], its queries."""
        encode = self.frame_encoder if self.frame_encoder is not None else self.model.encode_frames
        clip = torch.cat((cached_pooled, encode(frame)))[None]
        x = self.model.encode_clips(clip)
        return x, self.model.comparator.queries(x)

    def score(self, x, q, ref_keys, ref_values):
        """g(query clip, reference j) for the M cached references: [M]."""
        refs = ref_keys.shape[0]
        return self.model.comparator.score_pair(x.expand(refs, -1, -1), q.expand(refs, -1, -1),
                                                ref_keys, ref_values)

    def forward(self, frame, cached_pooled, ref_keys, ref_values):
        return self.score(*self.query(frame, cached_pooled), ref_keys, ref_values)


def random_frames(cfg, count: int, generator) -> torch.Tensor:
    """Preprocessed frames [count, 3, S, S] (already normalised, so standard normal is a fair stand-in)."""
    return torch.randn(count, 3, cfg.image_size, cfg.image_size, generator=generator)


def reference_clip_chunks(cfg, count: int, seed: int):
    """Random pooled reference clips [≤CHUNK, T, G², D], the same sequence for the same seed."""
    generator = torch.Generator().manual_seed(seed)
    for start in range(0, count, CHUNK):
        yield torch.randn(min(CHUNK, count - start), cfg.clip_length, cfg.pool_grid ** 2, cfg.encoder_dim,
                          generator=generator)


def step_inputs(model: RarmModel, seed: int):
    """A new frame and T−1 cached pooled frames (really encoded, so the query clip is realistic)."""
    generator = torch.Generator().manual_seed(seed)
    frame = random_frames(model.cfg, 1, generator)
    cached_pooled = model.encode_frames(random_frames(model.cfg, model.cfg.clip_length - 1, generator))
    return frame, cached_pooled


def check_against_forward(model: RarmModel, step: ScoredStep, frame, cached_pooled, first_clips) -> None:
    """The batched step must give g(query clip, reference) as RarmModel.forward computes it."""
    n = min(CHECKED_REFS, first_clips.shape[0])
    x, q = step.query(frame, cached_pooled)
    keys, values = model.comparator.keys_values(model.encode_clips(first_clips[:n]))
    batched = step.score(x, q, keys, values)
    query_clip = torch.cat((cached_pooled, model.encode_frames(frame)))[None].expand(n, -1, -1, -1)
    direct = model(query_clip, first_clips[:n])
    diff = (batched - direct).abs().max().item()
    assert diff <= CHECK_TOLERANCE, f"batched step scores differ from RarmModel.forward by {diff}"


def cached_keys_values(model: RarmModel, count: int, dtype):
    """The comparator K/V cache of `count` reference clips, [count, n, C] each, filled a chunk at a time."""
    keys = torch.empty(count, model.cfg.clip_tokens, model.cfg.temporal_dim, dtype=dtype)
    values = torch.empty_like(keys)
    start = 0
    for clips in reference_clip_chunks(model.cfg, count, SEED + 1):
        end = start + clips.shape[0]
        keys[start:end], values[start:end] = model.comparator.keys_values(model.encode_clips(clips.to(dtype)))
        start = end
    return keys, values


def fp32_reference_scores(model: RarmModel, step: ScoredStep, frame, cached_pooled, count: int):
    """fp32 step scores against `count` references, one chunk of K/V at a time (so the bf16 run's peak RSS
    is not raised by a full fp32 cache)."""
    x, q = step.query(frame, cached_pooled)
    scores = [step.score(x, q, *model.comparator.keys_values(model.encode_clips(clips)))
              for clips in reference_clip_chunks(model.cfg, count, SEED + 1)]
    return torch.cat(scores)


def main() -> None:
    parser = peer_common.peer_arguments(__doc__.splitlines()[0])
    parser.add_argument("--model", required=True, help="rarm checkpoint (.safetensors)")
    parser.add_argument("--dtype", choices=("fp32", "bf16"), default="fp32")
    args = parser.parse_args()
    peer_common.configure_torch(args.threads)

    with torch.inference_mode():
        model = checkpoint.load(args.model).eval()
        cfg, max_refs = model.cfg, max(args.refs)
        step = ScoredStep(model)
        frame, cached_pooled = step_inputs(model, SEED)
        frames8 = random_frames(cfg, 8, torch.Generator().manual_seed(SEED + 2))
        check_clips = next(reference_clip_chunks(cfg, CHECKED_REFS, SEED + 3))
        check_against_forward(model, step, frame, cached_pooled, check_clips)

        dtype = torch.float32
        if args.dtype == "bf16":
            fp32_scores = fp32_reference_scores(model, step, frame, cached_pooled, max_refs)
            dtype = torch.bfloat16
            model.to(dtype)  # in place: the fp32 weights are released, not kept beside the bf16 ones
            frame, cached_pooled, frames8 = frame.to(dtype), cached_pooled.to(dtype), frames8.to(dtype)
        ref_keys, ref_values = cached_keys_values(model, max_refs, dtype)

        encoder_ms = peer_common.median_ms(lambda: model.encode_frames(frame), args.runs)
        batch8_ms = peer_common.median_ms(lambda: model.encode_frames(frames8), args.runs) / 8
        step_ms = {}
        for refs in args.refs:
            keys, values = ref_keys[:refs], ref_values[:refs]
            step_ms[str(refs)] = peer_common.median_ms(lambda: step(frame, cached_pooled, keys, values),
                                                       args.runs)
        scores = step(frame, cached_pooled, ref_keys, ref_values).float()

    notes = (f"image {cfg.image_size}, D {cfg.encoder_dim}, {cfg.encoder_layers} layers, T {cfg.clip_length}, "
             f"G {cfg.pool_grid}, C {cfg.temporal_dim}; step scores via Comparator.score_pair on the query "
             f"expanded to M, checked against RarmModel.forward on {CHECKED_REFS} references (fp32, "
             f"{CHECK_TOLERANCE}); random preprocessed frames and random pooled reference clips; peak RSS "
             f"includes loading the fp32 checkpoint; {peer_common.MALLOC_NOTE}")
    report = {"runtime": f"pytorch-{args.dtype}", "version": torch.__version__, "model": str(args.model),
              "threads": args.threads, "runs": args.runs, "refs": args.refs, "encoder_ms": encoder_ms,
              "encoder_batch8_ms_per_frame": batch8_ms, "step_ms": step_ms,
              "peak_rss_mb": peer_common.peak_rss_mb()}
    if args.dtype == "bf16":
        report["max_abs_diff_vs_fp32"] = (scores - fp32_scores).abs().max().item()
        notes += (f"; bf16 = model and inputs cast with .to(torch.bfloat16); max_abs_diff_vs_fp32 over "
                  f"{max_refs} references, fp32 scores span [{fp32_scores.min().item():.4g}, "
                  f"{fp32_scores.max().item():.4g}]")
    report["notes"] = notes
    peer_common.write_report(args.json, report)


if __name__ == "__main__":
    main()
