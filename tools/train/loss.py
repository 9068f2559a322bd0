# SPDX-License-Identifier: Apache-2.0
"""The soft-nearest-neighbours objective of model.md §4 over one batch of sampled clips, and (beyond the paper)
a twin-difference objective that asks the pooled frame tokens where a clip and its still twin differ."""
from __future__ import annotations

import math

import torch

from rarm_ref.model import RarmModel

from .sampler import ANCHOR, POSITIVE


def encode_sampled_frames(model: RarmModel, clips: torch.Tensor) -> torch.Tensor:
    """Pooled frame tokens [N, T, G², D] of sampled clips [N, T, 3, S, S]."""
    return model.encode_frames(clips.flatten(0, 1)).unflatten(0, clips.shape[:2])


def encode_sampled_clips(model: RarmModel, clips: torch.Tensor) -> torch.Tensor:
    """Clip representations [N, n, C] of sampled clips [N, T, 3, S, S]."""
    return model.encode_clips(encode_sampled_frames(model, clips))


class TwinDifferenceHead(torch.nn.Module):
    """Training only, never exported: a logit per pool cell, from |token − twin's token|, that the cell differs.

    The still twins' objects cover a few pixels, and the contrastive loss alone did not teach the comparator to
    tell a twin from its clip (docs/experiment-log.md). A linear read-out of the token difference can only say where
    the clips differ if the encoder keeps a few-pixel change in the tokens of its own cell."""

    def __init__(self, dim: int):
        super().__init__()
        self.linear = torch.nn.Linear(dim, 1)

    def forward(self, pooled: torch.Tensor, twin_pooled: torch.Tensor) -> torch.Tensor:
        return self.linear((pooled - twin_pooled).abs()).squeeze(-1)


def twin_difference_loss(head: TwinDifferenceHead, pooled: torch.Tensor, roles: list[int], twins: torch.Tensor,
                         twin_masks: torch.Tensor) -> torch.Tensor:
    """pooled [V·K, T, G², D] in `roles` order per video; twins (bool [V·K]) marks the still twins' clips, each
    at its video's anchor frames under the anchor's augmentation, and twin_masks [V·K, T, G, G] where they
    differ. Binary cross-entropy of TwinDifferenceHead per cell, the differing and the equal cells weighted
    alike (the objects fill few cells). 0 for a batch without twins."""
    still = torch.nonzero(twins).squeeze(1)
    if still.numel() == 0:
        return pooled.sum() * 0.0
    anchors = still - still % len(roles) + roles.index(ANCHOR)
    logits = head(pooled[still], pooled[anchors])
    target = twin_masks[still].flatten(2).to(logits.dtype)
    per_cell = torch.nn.functional.binary_cross_entropy_with_logits(logits, target, reduction="none")
    differs = target > 0.5
    parts = [per_cell[cells].mean() for cells in (differs, ~differs) if cells.any()]
    return torch.stack(parts).mean()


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
