// SPDX-License-Identifier: Apache-2.0
// The non-learned baseline of `rarm eval` (training-notes.md: "always report a non-learned baseline"):
// downsampled-pixel clips (pixel_features.h) through the same clips, schedule and gate as a learned model.
#pragma once

#include <memory>
#include <vector>

#include "comparator.h"
#include "rarm/config.h"
#include "rarm/score_source.h"

namespace rarm::eval {

/// The comparator "pixels". Its clips are those of a model with config `like`: `like.clip_length` frames
/// at the scoring options' frame stride (else `like.frame_stride`), reference clips every `window_step`
/// frames; the reference's self-scores calibrate the gate with the options' slack and unit (else `like`'s).
/// Runs on one thread: it is cheap next to a learned model.
NamedComparator pixel_comparator(const ModelConfig& like);

/// The pixel comparator on one reference (its frames) as a ScoreSource, so that a RewardSession can be
/// rewarded by it: clips and calibration as `pixel_comparator`'s, from `options`' stride, window step, slack
/// and unit (unset: `like`'s). Throws rarm::Error for a reference too short for one clip or a bad option.
std::shared_ptr<const ScoreSource> pixel_score_source(const std::vector<Image>& reference, const ModelConfig& like,
                                                      const ReferenceOptions& options = {});

}  // namespace rarm::eval
