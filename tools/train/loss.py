# SPDX-License-Identifier: Apache-2.0
"""The soft-nearest-neighbours objective of model.md §4 over one batch of sampled clips."""
from __future__ import annotations

import torch

from rarm_ref.model import RarmModel

from .sampler import ANCHOR, POSITIVE


def snn_loss(model: RarmModel, clips: torch.Tensor, roles: list[int], tau: float = 0.1):
    """clips [V·K, T, 3, S, S] from V videos with K clips each (roles per clip of one video); see
    snn_loss_on_clips."""
    n_clips, T = clips.shape[:2]
    pooled = model.encode_frames(clips.flatten(0, 1)).unflatten(0, (n_clips, T))
    return snn_loss_on_clips(model, model.encode_clips(pooled), roles, tau)


def snn_loss_on_clips(model: RarmModel, x: torch.Tensor, roles: list[int], tau: float = 0.1,
                      groups: list[int] | None = None):
    """x [V·K, n, C]: clip representations of V videos with K clips each, in `roles` order.

    For each video's anchor a, the candidates are every other clip of the batch; positives are the same
    video's POSITIVE clips, all others are negatives (its disjoint and reversed clips, and every clip of the
    other videos). L = −log Σ_p e^{g(a,p)/τ} / Σ_c e^{g(a,c)/τ}, averaged over anchors.
    `groups` (one id per video, default all different): clips of another video of the anchor's group are
    left out of its candidates — for several anchors drawn from one long video, whose clips may overlap.
    Returns (loss, accuracy: how often the best-scoring candidate is a positive).
    """
    n_clips, n, C = x.shape
    per_video = len(roles)
    n_videos = n_clips // per_video
    anchors = torch.arange(n_videos) * per_video + roles.index(ANCHOR)
    comparator = model.comparator
    q = comparator.queries(x[anchors])
    k, v = comparator.keys_values(x)
    B = anchors.shape[0]
    scores = comparator.score_pair(
        x[anchors][:, None].expand(B, n_clips, n, C).reshape(B * n_clips, n, C),
        q[:, None].expand(B, n_clips, n, C).reshape(B * n_clips, n, C),
        k[None].expand(B, n_clips, n, C).reshape(B * n_clips, n, C),
        v[None].expand(B, n_clips, n, C).reshape(B * n_clips, n, C)).view(B, n_clips)
    role = torch.tensor(roles).repeat(n_videos)
    video = torch.arange(n_videos).repeat_interleave(per_video)
    own = video[None, :] == torch.arange(n_videos)[:, None]
    positive = own & (role[None, :] == POSITIVE)
    excluded = torch.zeros(B, n_clips, dtype=torch.bool)
    excluded[torch.arange(B), anchors] = True
    if groups is not None:
        group = torch.tensor(groups)[video]
        excluded |= (group[None, :] == torch.tensor(groups)[:, None]) & ~own
    logits = (scores / tau).masked_fill(excluded, float("-inf"))
    loss = (torch.logsumexp(logits, dim=1)
            - torch.logsumexp(logits.masked_fill(~positive, float("-inf")), dim=1)).mean()
    accuracy = positive[torch.arange(B), logits.argmax(dim=1)].float().mean()
    return loss, accuracy
