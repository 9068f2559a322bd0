#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Baseline reward-model peers: VIP, RoboCLIP and TemporalOT by their published architectures, random weights.

Backbones come from torchvision with weights=None (only the cost matters here, not the rewards), timed with
the same rule as the RARM peers (peer_common.py, README.md beside this file). The methods are summarised in
../shared/design/peers.md. Run with /usr/bin/python3 and without OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE.
"""
from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import torch
import torchvision
from torch import nn

import peer_common

SEED = 20261215
IMAGE_SIZE = 224
TEMPORALOT_ROLLOUT_FRAMES = 100  # rollout length so far at the timed step (MetaWorld episodes are ~88-100)
TEMPORALOT_CONTEXT = 3  # frames averaged into each cost entry (TemporalOT's context_num)
TEMPORALOT_BAND = 10  # band half-width k of the temporal mask (TemporalOT's mask_k in main.py)
SINKHORN_EPSILON = 0.01
SINKHORN_ITERATIONS = 100


def random_frames(count: int, generator) -> torch.Tensor:
    return torch.randn(count, 3, IMAGE_SIZE, IMAGE_SIZE, generator=generator)


def resnet50_without_fc() -> nn.Module:
    """VIP's embedding: ResNet-50 up to the global average pool, 2048-d."""
    net = torchvision.models.resnet50(weights=None)
    net.fc = nn.Identity()
    return net.eval()


def resnet50_layer4() -> nn.Module:
    """TemporalOT's features: the ResNet-50 trunk up to layer4, 2048×7×7 flattened (100,352-d)."""
    net = torchvision.models.resnet50(weights=None)
    return nn.Sequential(*list(net.children())[:-2], nn.Flatten(1)).eval()


def vip(args, generator) -> dict:
    net = resnet50_without_fc()
    frame, frames8 = random_frames(1, generator), random_frames(8, generator)
    goal = net(random_frames(1, generator))  # cached once per task

    def step():
        return -torch.linalg.vector_norm(net(frame) - goal, dim=-1)

    return {"encoder_ms": peer_common.median_ms(lambda: net(frame), args.runs),
            "encoder_batch8_ms_per_frame": peer_common.median_ms(lambda: net(frames8), args.runs) / 8,
            "step_ms": {"-": peer_common.median_ms(step, args.runs)}, "refs": None,
            "notes": "ResNet-50 (torchvision, weights=None) with fc removed, 2048-d embedding of a 224x224 frame; "
                     "step = embed the new frame + reward -||phi(o_t) - phi(g)|| with a cached goal embedding "
                     "(the released VIP adds a 2048->1024 fc, not timed)"}


def roboclip(args, generator) -> dict:
    # S3D's 1024-d features through a linear 512-d head: the shape of the S3D-HowTo100M video embedding.
    net = torchvision.models.video.s3d(weights=None, num_classes=512).eval()
    clip = torch.randn(1, 3, args.clip_frames, IMAGE_SIZE, IMAGE_SIZE, generator=generator)
    new_frame = torch.randn(1, 3, 1, IMAGE_SIZE, IMAGE_SIZE, generator=generator)
    demo = net(torch.randn(clip.shape, generator=generator))  # the demonstration, embedded once

    def step():
        window = torch.cat((clip[:, :, 1:], new_frame), dim=2)  # the last clip_frames frames, newest last
        return net(window) @ demo.t()

    return {"encoder_ms": peer_common.median_ms(lambda: net(clip), args.runs),
            "encoder_batch8_ms_per_frame": None, "step_ms": {"-": peer_common.median_ms(step, args.runs)},
            "refs": None,
            "notes": f"S3D (torchvision, weights=None, 512-d head) on a {args.clip_frames}-frame 224x224 clip; "
                     "encoder_ms is one clip (S3D has no per-frame encoder, so no batch8 figure); step = one "
                     f"S3D pass over the last {args.clip_frames} frames + dot product with the cached demo "
                     "embedding"}


@dataclasses.dataclass
class Band:
    """The nonzero pattern of TemporalOT's temporal mask on an L×M cost matrix, in CSR (row-major) order."""
    shape: tuple
    rows: np.ndarray
    cols: np.ndarray
    indptr: np.ndarray
    transposed_order: np.ndarray  # band entries sorted column-major: the CSR order of the transposed kernel
    transposed_indptr: np.ndarray

    @staticmethod
    def diagonal(rollout: int, refs: int, half_width: int) -> "Band":
        """Entries within half_width of the diagonal from (0, 0) to (L−1, M−1). When M ≠ L the width scales
        with the slope, so every row and column keeps entries (uniform marginals need them) and M = L is
        exactly TemporalOT's |i − j| ≤ k."""
        if rollout < 2:
            raise ValueError("the band needs at least 2 rollout frames")
        slope = (refs - 1) / (rollout - 1)
        width = half_width * max(1.0, slope)
        rows, cols = [], []
        for i in range(rollout):
            centre = i * slope
            first, last = max(0, int(np.ceil(centre - width))), min(refs - 1, int(np.floor(centre + width)))
            cols.append(np.arange(first, last + 1))
            rows.append(np.full(last - first + 1, i))
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        order = np.lexsort((rows, cols))
        return Band((rollout, refs), rows, cols, np.searchsorted(rows, np.arange(rollout + 1)), order,
                    np.searchsorted(cols[order], np.arange(refs + 1)))


def sparse_backend(choice: str) -> str:
    if choice != "auto":
        return choice
    try:
        import scipy.sparse  # noqa: F401
        return "scipy"
    except ImportError:
        return "torch"


def kernel_products(band: Band, values: np.ndarray, backend: str):
    """(v ↦ K v, u ↦ Kᵀ u) for the banded kernel K whose entries are `values` in band order."""
    if backend == "scipy":
        import scipy.sparse
        kernel = scipy.sparse.csr_matrix((values, band.cols, band.indptr), shape=band.shape)
        return kernel.dot, kernel.T.dot
    with warnings.catch_warnings():  # torch 1.13 flags sparse CSR as beta on every construction
        warnings.simplefilter("ignore", UserWarning)
        kernel = torch.sparse_csr_tensor(torch.from_numpy(band.indptr), torch.from_numpy(band.cols),
                                         torch.from_numpy(values), band.shape)
        kernel_t = torch.sparse_csr_tensor(torch.from_numpy(band.transposed_indptr),
                                           torch.from_numpy(band.rows[band.transposed_order]),
                                           torch.from_numpy(values[band.transposed_order]), band.shape[::-1])

    # Debian's torch (no MKL) multiplies sparse CSR by a matrix but not by a vector.
    def product(matrix):
        return lambda vector: (matrix @ torch.from_numpy(vector)[:, None]).squeeze(1).numpy()

    return product(kernel), product(kernel_t)


def banded_sinkhorn_plan(band: Band, cost: np.ndarray, backend: str) -> np.ndarray:
    """Entropic OT (ε = SINKHORN_EPSILON, SINKHORN_ITERATIONS scaling iterations, uniform marginals) with the
    kernel restricted to the band; cost and the returned plan are band-ordered float64 entries.

    Each row's costs are shifted by their minimum before exp(−C/ε): the factor moves into that row's scaling
    u, the plan is unchanged, and nothing underflows (entries within a row differ by at most 2)."""
    rollout, refs = band.shape
    row_min = np.minimum.reduceat(cost, band.indptr[:-1])
    kernel = np.exp(-(cost - row_min[band.rows]) / SINKHORN_EPSILON)
    times_kernel, times_kernel_t = kernel_products(band, kernel, backend)
    v = np.ones(refs)
    for _ in range(SINKHORN_ITERATIONS):
        u = (1.0 / rollout) / times_kernel(v)
        v = (1.0 / refs) / times_kernel_t(u)
    return u[band.rows] * kernel * v[band.cols]


def context_cost(band: Band, similarities: np.ndarray) -> np.ndarray:
    """TemporalOT's cost on the band: mean over k < context of 1 − cos(x_{i+k}, y_{j+k}), indices clipped."""
    rollout, refs = band.shape
    total = np.zeros(band.rows.shape)
    for k in range(TEMPORALOT_CONTEXT):
        total += 1.0 - similarities[np.minimum(band.rows + k, rollout - 1), np.minimum(band.cols + k, refs - 1)]
    return total / TEMPORALOT_CONTEXT


def temporalot(args, generator) -> dict:
    net = resnet50_layer4()
    frame, frames8 = random_frames(1, generator), random_frames(8, generator)
    features = net(frame).shape[1]
    backend = sparse_backend(args.sparse)
    max_refs, earlier = max(args.refs), TEMPORALOT_ROLLOUT_FRAMES - 1

    def unit_rows(count):  # post-ReLU features are non-negative; cosine needs unit rows
        rows = torch.rand(count, features, generator=generator)
        return rows / torch.linalg.vector_norm(rows, dim=1, keepdim=True)

    reference = unit_rows(max_refs)  # the demo's frame features, embedded once
    # Cosine similarities of the earlier rollout frames to the demo, cached as the rollout goes; rows are made
    # ten at a time so their features never sit in memory all together.
    cached = torch.cat([unit_rows(min(10, earlier - s)) @ reference.t() for s in range(0, earlier, 10)])

    def step(band, refs):
        x = net(frame)
        new_row = reference[:refs] @ (x[0] / torch.linalg.vector_norm(x[0]))
        similarities = torch.cat((cached[:, :refs], new_row[None])).double().numpy()
        cost = context_cost(band, similarities)
        plan = banded_sinkhorn_plan(band, cost, backend)
        return -np.add.reduceat(plan * cost, band.indptr[:-1])  # reward of every rollout frame, newest last

    step_ms = {}
    for refs in args.refs:
        band = Band.diagonal(TEMPORALOT_ROLLOUT_FRAMES, refs, TEMPORALOT_BAND)
        step_ms[str(refs)] = peer_common.median_ms(lambda: step(band, refs), args.runs)
    return {"encoder_ms": peer_common.median_ms(lambda: net(frame), args.runs),
            "encoder_batch8_ms_per_frame": peer_common.median_ms(lambda: net(frames8), args.runs) / 8,
            "step_ms": step_ms, "refs": args.refs,
            "notes": f"ResNet-50 (torchvision, weights=None) to layer4, {features}-d flattened features of a 224x224 "
                     f"frame; step = embed the new frame, its cosine row against the M demo frames (rows of the "
                     f"{earlier} earlier rollout frames cached), context cost over {TEMPORALOT_CONTEXT} frames, "
                     f"band mask of half-width {TEMPORALOT_BAND} along the diagonal (scaled by the slope when "
                     f"M != {TEMPORALOT_ROLLOUT_FRAMES}), entropic Sinkhorn eps {SINKHORN_EPSILON}, "
                     f"{SINKHORN_ITERATIONS} iterations (no early stop), float64, on a {backend} sparse CSR kernel; "
                     f"reward -sum_j P_ij C_ij per rollout frame (the fixed episode scale is omitted)"}


BASELINES = {"vip": vip, "roboclip": roboclip, "temporalot": temporalot}


def main() -> None:
    parser = peer_common.peer_arguments(__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, choices=sorted(BASELINES))
    parser.add_argument("--clip-frames", type=peer_common.positive_int, default=32,
                        help="RoboCLIP's clip length (default 32: every 4th frame of a 128-step episode); "
                             "S3D's final 2x7x7 pooling needs 16 or more")
    parser.add_argument("--sparse", choices=("auto", "scipy", "torch"), default="auto",
                        help="TemporalOT's sparse Sinkhorn backend (auto: scipy when installed, else torch)")
    args = parser.parse_args()
    if args.baseline == "roboclip" and args.clip_frames < 16:
        parser.error("--clip-frames must be 16 or more for S3D")
    peer_common.configure_torch(args.threads)
    with torch.inference_mode():
        measured = BASELINES[args.baseline](args, torch.Generator().manual_seed(SEED))
    report = {"runtime": args.baseline, "version": f"torch {torch.__version__}, torchvision {torchvision.__version__}",
              "model": args.baseline, "threads": args.threads, "runs": args.runs,
              "refs": measured["refs"], "encoder_ms": measured["encoder_ms"],
              "encoder_batch8_ms_per_frame": measured["encoder_batch8_ms_per_frame"],
              "step_ms": measured["step_ms"], "peak_rss_mb": peer_common.peak_rss_mb(),
              "notes": f"{measured['notes']}; {peer_common.MALLOC_NOTE}"}
    peer_common.write_report(args.json, report)


if __name__ == "__main__":
    main()
