// SPDX-License-Identifier: Apache-2.0
// View alignment of a rollout to its reference (beyond the paper): the perspective map that best lays the
// rollout's first frame over the reference's first frame where the demonstration keeps still, undone on every
// frame of the episode. It undoes a camera moved or turned a little between the demonstration and the
// rollouts. Only the part of the view that stays still through the whole demonstration is compared: the arm
// and the objects start elsewhere in a rollout, and over the whole frame they would pull the map with them.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "rarm/frame.h"
#include "rarm/frame_transform.h"
#include "rarm/reference.h"

namespace rarm {

/// Alignment works on grey levels in [0, 1], on frames resized to this many pixels on a side (as the model's
/// preprocessing resizes them, whatever their aspect).
constexpr int kAlignmentSize = 128;

/// A pixel whose grey level moves by more than this over the demonstration (3 levels of 255), or lies within
/// 2 pixels (of the kAlignmentSize grid) of one that does, is not part of the still view.
constexpr double kStillTolerance = 3.0 / 255.0;

/// The least share of the frame the still view must cover for a view to be aligned to it.
constexpr double kMinStillShare = 0.1;

/// The least gain in correlation over the still view that makes an alignment worth using: eight times the most
/// that the clean rollouts of `rarm-sim benchmark`'s validation split gain (0.0025), filmed by the reference's
/// camera; under the benchmark's perspective warp they gain at least 0.23.
constexpr double kMinAlignmentGain = 0.02;

/// One frame as alignment sees it: grey levels in [0, 1], kAlignmentSize × kAlignmentSize, row-major.
class AlignmentImage {
 public:
  /// Throws rarm::Error(kArgument) for an invalid frame.
  explicit AlignmentImage(const FrameView& frame);

  const std::vector<float>& grey() const noexcept { return grey_; }

 private:
  std::vector<float> grey_;
};

/// What a demonstration gives alignment: its first frame and the pixels that stay still through it.
class ViewTemplate {
 public:
  /// Throws rarm::Error(kArgument) for no frames or an invalid one.
  explicit ViewTemplate(const std::vector<FrameView>& frames);

  const AlignmentImage& first_frame() const noexcept { return first_; }
  /// 1 where the view stays still, else 0; kAlignmentSize × kAlignmentSize, row-major.
  const std::vector<uint8_t>& still() const noexcept { return still_; }
  double still_share() const noexcept { return still_share_; }
  /// Throws rarm::Error(kArgument), saying why, unless a view can be aligned to this one: the still view covers
  /// kMinStillShare of the frame or more, and has contrast.
  void check_alignable() const;

 private:
  AlignmentImage first_;
  std::vector<uint8_t> still_;
  double still_share_ = 0;
};

/// The map from one episode's view to the reference's, estimated from the episode's first frame.
class ViewAlignment {
 public:
  /// Searches, coarse to fine, for the perspective map under which `rollout` best correlates with the
  /// reference's first frame over the still view (OpenCV's ECC), starting from no change. The map is kept only
  /// when it raises that correlation by kMinAlignmentGain or more; otherwise, or when the search does not
  /// converge, frames go through unchanged (moves() is false). Throws rarm::Error(kArgument) naming
  /// `rollout_name` when it has no contrast over the still view, or saying why `reference` cannot be aligned to.
  ViewAlignment(const AlignmentImage& rollout, const ViewTemplate& reference, const char* rollout_name);

  /// Whether apply() changes frames.
  bool moves() const noexcept { return moves_; }
  /// Correlation over the still view of the two first frames as they are, and with the rollout's seen through
  /// the map found, kept or not (the same as before where the search did not converge).
  double correlation_before() const noexcept { return before_; }
  double correlation_after() const noexcept { return after_; }
  /// Row-major 3×3 map from the reference's to the rollout's coordinates, in units of the frame's width and
  /// height (0…1 across the frame); the identity when !moves().
  const std::array<double, 9>& homography() const noexcept { return homography_; }

  /// Writes `frame` as the reference's camera would see it, tightly packed and in the frame's own channel
  /// order, to `out` (resized to fit) and returns a view of it; `frame` itself when !moves(). Parts of the
  /// view the rollout's camera did not see repeat the nearest edge pixels. Allocates nothing once `out` has
  /// the frame's size.
  FrameView apply(const FrameView& frame, std::vector<uint8_t>& out) const;

 private:
  bool moves_ = false;
  double before_ = 0;
  double after_ = 0;
  std::array<double, 9> homography_{1, 0, 0, 0, 1, 0, 0, 0, 1};
};

/// View alignment as a frame transform (ReferenceOptions::transforms): each episode's frames are mapped by the
/// perspective map its first frame sets (ViewAlignment). Put it before colour matching. `prepare` refuses a
/// reference with too little still view.
std::shared_ptr<const FrameTransform> view_alignment();

/// The first frame and still view that `reference`'s view alignment aligns rollouts to; null when the reference
/// was made without view alignment.
const ViewTemplate* reference_view(const Reference& reference) noexcept;

class RewardSession;
/// The map the episode's first frame set in `session`'s view alignment; null before the episode's first frame
/// or when the session has no view alignment.
const ViewAlignment* view_alignment_of(const RewardSession& session);

}  // namespace rarm
