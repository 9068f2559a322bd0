// SPDX-License-Identifier: Apache-2.0
// The non-learned baseline of `rarm eval` (training-notes.md: "always report a non-learned baseline"):
// downsampled-pixel clips (pixel_features.h) through the same clips, schedule and gate as a learned model.
#pragma once

#include "comparator.h"
#include "rarm/config.h"

namespace rarm::eval {

/// The comparator "pixels". Its clips are those of a model with config `like`: `like.clip_length` frames
/// at the scoring options' frame stride (else `like.frame_stride`), reference clips every `window_step`
/// frames; the reference's self-scores calibrate the gate with the options' slack and unit (else `like`'s).
/// Runs on one thread: it is cheap next to a learned model.
Comparator pixel_comparator(const ModelConfig& like);

}  // namespace rarm::eval
