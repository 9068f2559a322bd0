// SPDX-License-Identifier: Apache-2.0
// The features and score of the non-learned pixel comparator (training-notes.md, "what a pixel baseline
// does"): frames shrunk to 24×24 RGB, zero-mean and unit-norm; a clip is its T frames and its T−1 frame
// differences, so that the direction of motion counts.
#pragma once

#include <vector>

#include "rarm/video.h"

namespace rarm::eval {

/// Width and height frames are shrunk to.
constexpr int kPixelFeatureSide = 24;

/// 24×24×3 floats: zero mean and unit norm, or all zero for a uniform frame.
using PixelFeature = std::vector<float>;

/// The frame shrunk with cv::resize (INTER_AREA), as a PixelFeature. Throws rarm::Error(kArgument) for an
/// empty frame or one whose pixel buffer does not hold width × height × 3 bytes.
PixelFeature pixel_feature(const Image& frame);
/// The same of a frame view (RGB or BGR, any row stride; validate_frame's rules).
PixelFeature pixel_feature(const FrameView& frame);

/// One clip: its frames' features, oldest first, and the differences of consecutive ones, each scaled to
/// unit norm, or zero where the frames barely change (a still pair is no motion, not amplified noise).
struct PixelClip {
  std::vector<PixelFeature> frames;
  std::vector<PixelFeature> differences;
};

/// The clip of these frame features, oldest first.
PixelClip pixel_clip(const std::vector<const PixelFeature*>& frames);

/// The two terms of a clip comparison; `total()` is the comparator's score, in [−2, 2].
struct PixelScore {
  double frame_term = 0;       ///< mean cosine of corresponding frames
  double difference_term = 0;  ///< mean cosine of corresponding differences: negative for opposite motion
  double total() const { return frame_term + difference_term; }
};

/// Compares `query` with `reference` frame by frame and difference by difference. The difference term is
/// 0 for one-frame clips. Throws rarm::Error(kArgument) when the clips differ in length.
PixelScore pixel_score(const PixelClip& query, const PixelClip& reference);

}  // namespace rarm::eval
