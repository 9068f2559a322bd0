# SPDX-License-Identifier: Apache-2.0
"""The soft-nearest-neighbours objective of model.md §4 over one batch of sampled clips."""
from __future__ import annotations

import torch

from rarm_ref.model import RarmModel

from .sampler import ANCHOR, POSITIVE


def snn_loss(model: RarmModel, clips: torch.Tensor, roles: list[int], tau: float = 0.1):
    """clips [V·K, T, 3, S, S] from V videos with K clips each (roles per clip of one video).

    For each video's anchor a, the candidates are every other clip of the batch; positives are the same
    video's POSITIVE clips, all others are negatives (its disjoint and reversed clips, and every clip of the
    other videos). L = −log Σ_p e^{g(a,p)/τ} / Σ_c e^{g(a,c)/τ}, averaged over anchors.
    Returns (loss, accuracy: how often the best-scoring candidate is a positive).
    """
    n_clips, T = clips.shape[:2]
    per_video = len(roles)
    n_videos = n_clips // per_video
    pooled = model.encode_frames(clips.flatten(0, 1)).unflatten(0, (n_clips, T))
    x = model.encode_clips(pooled)  # [n_clips, n, C]
    anchors = torch.arange(n_videos) * per_video + roles.index(ANCHOR)
    comparator = model.comparator
    q = comparator.queries(x[anchors])
    k, v = comparator.keys_values(x)
    B, n, C = q.shape
    scores = comparator.score_pair(
        x[anchors][:, None].expand(B, n_clips, n, C).reshape(B * n_clips, n, C),
        q[:, None].expand(B, n_clips, n, C).reshape(B * n_clips, n, C),
        k[None].expand(B, n_clips, n, C).reshape(B * n_clips, n, C),
        v[None].expand(B, n_clips, n, C).reshape(B * n_clips, n, C)).view(B, n_clips)
    role = torch.tensor(roles).repeat(n_videos)
    video = torch.arange(n_videos).repeat_interleave(per_video)
    positive = (video[None, :] == torch.arange(n_videos)[:, None]) & (role[None, :] == POSITIVE)
    is_self = torch.zeros(B, n_clips, dtype=torch.bool)
    is_self[torch.arange(B), anchors] = True
    logits = (scores / tau).masked_fill(is_self, float("-inf"))
    loss = (torch.logsumexp(logits, dim=1)
            - torch.logsumexp(logits.masked_fill(~positive, float("-inf")), dim=1)).mean()
    accuracy = positive[torch.arange(B), logits.argmax(dim=1)].float().mean()
    return loss, accuracy
