// SPDX-License-Identifier: Apache-2.0
// View alignment of a rollout to its reference (beyond the paper): the perspective map that best lays the
// rollout's first frame over the reference's first frame, undone on every frame of the episode. It undoes a
// camera moved or turned a little between the demonstration and the rollouts. Objects that moved within the
// scene pull on the map too, so it is used only where it explains clearly more of the first frame than the
// camera as it was (kMinAlignmentGain).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "rarm/frame.h"

namespace rarm {

/// Alignment works on grey levels in [0, 1], on frames resized to this many pixels on a side (as the model's
/// preprocessing resizes them, whatever their aspect).
constexpr int kAlignmentSize = 128;

/// The least gain in correlation with the reference's first frame that makes an alignment worth using. On the
/// validation split of `rarm-sim benchmark` the rollouts, filmed by the reference's camera, gain at most 0.012
/// (their objects and arm are elsewhere; the most is from a last frame, where a reversed rollout starts); under
/// the benchmark's perspective warp they gain at least 0.27.
constexpr double kMinAlignmentGain = 0.05;

/// One frame as alignment sees it: grey levels in [0, 1], kAlignmentSize × kAlignmentSize, row-major.
class AlignmentImage {
 public:
  /// Throws rarm::Error(kArgument) for an invalid frame.
  explicit AlignmentImage(const FrameView& frame);

  const std::vector<float>& grey() const noexcept { return grey_; }

 private:
  std::vector<float> grey_;
};

/// The map from one episode's view to the reference's, estimated from their first frames.
class ViewAlignment {
 public:
  /// Searches, coarse to fine, for the perspective map that maximises the correlation of the reference's first
  /// frame with `rollout` seen through it (OpenCV's ECC), starting from no change. The map is kept only when
  /// it raises that correlation by kMinAlignmentGain or more; otherwise, or when the search does not converge,
  /// frames go through unchanged (moves() is false). Throws rarm::Error(kArgument) naming `rollout_name` or
  /// "the reference's first frame" when either has no contrast to correlate.
  ViewAlignment(const AlignmentImage& rollout, const AlignmentImage& reference, const char* rollout_name);

  /// Whether apply() changes frames.
  bool moves() const noexcept { return moves_; }
  /// Correlation of the two first frames as they are, and with the rollout's seen through the map found, kept
  /// or not (the same as before where the search did not converge).
  double correlation_before() const noexcept { return before_; }
  double correlation_after() const noexcept { return after_; }
  /// Row-major 3×3 map from the reference's to the rollout's coordinates, in units of the frame's width and
  /// height (0…1 across the frame); the identity when !moves().
  const std::array<double, 9>& homography() const noexcept { return homography_; }

  /// Writes `frame` as the reference's camera would see it, tightly packed and in the frame's own channel
  /// order, to `out` (resized to fit) and returns a view of it; `frame` itself when !moves(). Parts of the
  /// view the rollout's camera did not see repeat the nearest edge pixels.
  FrameView apply(const FrameView& frame, std::vector<uint8_t>& out) const;

 private:
  bool moves_ = false;
  double before_ = 0;
  double after_ = 0;
  std::array<double, 9> homography_{1, 0, 0, 0, 1, 0, 0, 0, 1};
};

}  // namespace rarm
