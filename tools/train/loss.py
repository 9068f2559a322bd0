# SPDX-License-Identifier: Apache-2.0
"""The soft-nearest-neighbours objective of model.md §4 over one batch of sampled clips."""
from __future__ import annotations

import math

import torch

from rarm_ref.model import RarmModel

from .sampler import ANCHOR, POSITIVE


def encode_sampled_clips(model: RarmModel, clips: torch.Tensor) -> torch.Tensor:
    """Clip representations [N, n, C] of sampled clips [N, T, 3, S, S]."""
    return model.encode_clips(model.encode_frames(clips.flatten(0, 1)).unflatten(0, clips.shape[:2]))


def snn_loss(model: RarmModel, clips: torch.Tensor, roles: list[int], tau: float = 0.1,
             region_anchors: bool = False, twins: torch.Tensor | None = None, twin_weight: float = 1.0):
    """clips [V·K, T, 3, S, S] from V videos with K clips each (roles per clip of one video); see
    snn_loss_on_clips."""
    return snn_loss_on_clips(model, encode_sampled_clips(model, clips), roles, tau, region_anchors=region_anchors,
                             twins=twins, twin_weight=twin_weight)


def snn_loss_on_clips(model: RarmModel, x: torch.Tensor, roles: list[int], tau: float = 0.1,
                      groups: list[int] | None = None, region_anchors: bool = False,
                      twins: torch.Tensor | None = None, twin_weight: float = 1.0):
    """x [V·K, n, C]: clip representations of V videos with K clips each, in `roles` order.

    Each video's ANCHOR clip is an anchor a whose positives are the other clips of its anchor region (the
    POSITIVE clips). With `region_anchors`, every clip of the region is an anchor in turn, the region's
    others its positives (more anchors for one more comparator pass, no more encoded frames). Every other
    clip of the batch is a negative (the video's disjoint and reversed clips, every clip of the other videos).
    L = −log Σ_p e^{g(a,p)/τ} / Σ_c e^{g(a,c)/τ} over all candidates c ≠ a, averaged over anchors.
    `groups` (one id per video, default all different): clips of another video of the anchor's group are
    left out of its candidates — for several anchors drawn from one long video, whose clips may overlap.
    `twins` (bool per clip: a still twin's clip) with `twin_weight` W counts the anchor's own video's twin W
    times in the denominator, as if it were W negatives: a hard negative that the batch's easy ones should not
    drown.
    Returns (loss, accuracy: how often the best-scoring candidate is a positive).
    """
    n_clips = x.shape[0]
    per_video = len(roles)
    n_videos = n_clips // per_video
    role = torch.tensor(roles).repeat(n_videos)
    video = torch.arange(n_videos).repeat_interleave(per_video)
    in_region = (role == ANCHOR) | (role == POSITIVE)
    anchors = torch.nonzero(in_region if region_anchors else role == ANCHOR).squeeze(1)
    comparator = model.comparator
    k, v = comparator.keys_values(x)
    scores = comparator.score_grid(x[anchors], comparator.queries(x[anchors]), k, v)  # [anchors, clips]
    own = video[anchors][:, None] == video[None, :]
    excluded = anchors[:, None] == torch.arange(n_clips)[None, :]
    positive = own & in_region[None, :] & ~excluded
    if groups is not None:
        group = torch.tensor(groups)[video]
        excluded |= (group[anchors][:, None] == group[None, :]) & ~own
    logits = (scores / tau).masked_fill(excluded, float("-inf"))
    rows = torch.arange(anchors.shape[0])
    accuracy = positive[rows, logits.argmax(dim=1)].float().mean()
    if twins is not None and twin_weight != 1.0:
        own_twin = own & twins.to(own.device)[None, :]  # another video's twin is an easy negative like its others
        logits = logits + own_twin.to(logits.device).float() * math.log(twin_weight)
    loss = (torch.logsumexp(logits, dim=1)
            - torch.logsumexp(logits.masked_fill(~positive, float("-inf")), dim=1)).mean()
    return loss, accuracy
