#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Runs the PyTorch reference (in float64) on fixed frames and writes per-stage goldens for the C++ tests.

  /usr/bin/python3 tools/gen_golden.py       # writes tests/data/golden/{tiny,vits16}.safetensors

tiny:   tests/data/tiny_model.safetensors (tools/make_tiny_model.py), 9 frames of 40×48, every stage in full.
vits16: a DINOv3 ViT-S/16-shaped model at 224×224 with synthetic weights (rarm_ref/synthetic.py; the C++ test
        regenerates the same weights), 5 frames of 144×160 (so preprocessing enlarges), encoder stages for
        the first frame only to keep the file small.
rarm_tiny: the shipped trained model (models/rarm-tiny.safetensors), 11 frames of 96×128, encoder stages for
        the first frame: C++/PyTorch parity on real trained weights.
"""
import json
import pathlib
import sys

import numpy as np
import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from rarm_ref import checkpoint, safetensors_io  # noqa: E402
from rarm_ref.config import ModelConfig  # noqa: E402
from rarm_ref.model import RarmModel  # noqa: E402
from rarm_ref.preprocess import preprocess  # noqa: E402
from rarm_ref.synthetic import synthetic_tensor  # noqa: E402
from rarm_ref.tensor_table import tensor_table  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
VITS16 = ModelConfig(image_size=224, patch_size=16, encoder_dim=384, encoder_layers=12, encoder_heads=6,
                     encoder_registers=4, encoder_mlp_dim=1536, pool_grid=4, clip_length=4, frame_stride=1,
                     temporal_dim=256, temporal_heads=4, temporal_mlp_dim=1024, comparator_heads=4,
                     comparator_proj_dim=64)
VITS16_SEED = 16


def moving_square_video(n: int, height: int, width: int, seed: int) -> np.ndarray:
    """[n, H, W, 3] uint8 RGB: a colour gradient with noise and a bright square moving down-right."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:height, 0:width].astype(np.float64)
    frames = []
    for t in range(n):
        img = np.stack([40 + 150 * xx / width, 60 + 120 * yy / height, 90 + 60 * (xx + yy) / (width + height)],
                       axis=-1)
        side = max(4, height // 4)
        y0 = int((height - side) * t / max(1, n - 1))
        x0 = int((width - side) * t / max(1, n - 1))
        img[y0:y0 + side, x0:x0 + side] = (230, 200 - 10 * t, 40 + 15 * t)
        img += rng.normal(0, 6, img.shape)
        frames.append(np.clip(np.rint(img), 0, 255).astype(np.uint8))
    return np.stack(frames)


def run_stages(model: RarmModel, frames: np.ndarray, stride: int, encoder_frames: int, pair):
    cfg = model.cfg
    model = model.double().eval()
    pixels = np.stack([preprocess(f, cfg) for f in frames])
    out = {"frames": frames, "pixels": pixels[:encoder_frames]}
    with torch.no_grad():
        trace = {}
        model.encoder(torch.from_numpy(pixels[:encoder_frames]).double(), trace)
        pooled = model.encode_frames(torch.from_numpy(pixels).double())
        clips = model.encode_clips(model.clips(pooled, stride))
        q = model.comparator.queries(clips)
        k, v = model.comparator.keys_values(clips)
        pair_trace = {}
        i, j = pair
        model.comparator.score_pair(clips[i:i + 1], q[i:i + 1], k[j:j + 1], v[j:j + 1], pair_trace)
        scores = model.comparator.score_matrix(clips, clips)
        encoder_out = model.encoder(torch.from_numpy(pixels[:encoder_frames]).double())
    stages = {"encoder.embed": trace["encoder.embed"], "encoder.out": encoder_out, "pooled": pooled,
              "clips": clips, "comparator.q": q, "comparator.k": k, "comparator.v": v,
              "comparator.z": pair_trace["comparator.z"][0], "comparator.u_mean": pair_trace["comparator.u_mean"][0],
              "scores": scores}
    if "encoder.layer0" in trace:
        stages["encoder.layer0"] = trace["encoder.layer0"]
    for name, value in stages.items():
        out[name] = value.numpy().astype(np.float32)
    return out


def write_golden(name: str, model: RarmModel, frames, encoder_frames: int, pair, seed=None, model_file=None):
    stride = model.cfg.frame_stride
    tensors = run_stages(model, frames, stride, encoder_frames, pair)
    scenario = {"frame_stride": stride, "pair": list(pair), "synthetic_seed": seed, "model_file": model_file}
    path = ROOT / "tests/data/golden" / f"{name}.safetensors"
    path.parent.mkdir(parents=True, exist_ok=True)
    safetensors_io.write(path, tensors, {checkpoint.CONFIG_KEY: model.cfg.to_json(),
                                         "rarm.golden": json.dumps(scenario)})
    print(f"wrote {path}: " + ", ".join(f"{k} {list(v.shape)}" for k, v in tensors.items()))


def synthetic_model(cfg: ModelConfig, seed: int) -> RarmModel:
    model = RarmModel(cfg)
    tensors = {name: synthetic_tensor(name, shape, seed) for name, shape, _ in tensor_table(cfg)}
    checkpoint.load_state(model, tensors)
    return model


def main() -> None:
    torch.manual_seed(0)
    tiny = checkpoint.load(ROOT / "tests/data/tiny_model.safetensors")
    tiny_frames = moving_square_video(9, 40, 48, seed=1)
    write_golden("tiny", tiny, tiny_frames, encoder_frames=9, pair=(0, 4), model_file="tiny_model.safetensors")
    vits = synthetic_model(VITS16, VITS16_SEED)
    vits_frames = moving_square_video(5, 144, 160, seed=2)
    write_golden("vits16", vits, vits_frames, encoder_frames=1, pair=(1, 0), seed=VITS16_SEED)
    trained_path = ROOT / "models/rarm-tiny.safetensors"
    if trained_path.exists():
        trained = checkpoint.load(trained_path)
        write_golden("rarm_tiny", trained, moving_square_video(11, 96, 128, seed=3), encoder_frames=1,
                     pair=(1, 0), model_file="../../models/rarm-tiny.safetensors")


if __name__ == "__main__":
    main()
