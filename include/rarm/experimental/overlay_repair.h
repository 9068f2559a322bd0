// SPDX-License-Identifier: Apache-2.0
// Overlay repair (beyond the paper): a highlight or an occluder that stays put in the camera's image for a whole
// episode is found on the episode's first frame, where that frame looks unlike anything the demonstration ever
// shows at the same pixel, and both sides are repaired there: under the overlay every frame of the episode and of
// the demonstration shows the demonstration's first frame, and the demonstration is encoded again for that
// episode. The model then compares what the overlay leaves visible, on both sides alike. What the overlay hides
// stays hidden, and an overlay that looks like what the demonstration shows where it lies (a grey box over a grey
// wall) is not found there. An episode whose overlay covers less than `min_area` of the frame is scored as it
// is, so that objects that start elsewhere than in the demonstration are never painted over.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "rarm/model.h"
#include "rarm/reference.h"
#include "rarm/session.h"
#include "rarm/video.h"

namespace rarm {

struct OverlayRepairOptions {
  /// A pixel is unlike the demonstration when, against every demonstration frame, some channel differs by more.
  int level = 40;
  /// Pixels the overlay is grown by (a highlight's faint rim), after specks are dropped and holes filled.
  int grow = 3;
  /// The least share of the frame an overlay must cover to be repaired (clean benchmark rollouts: ≤ 0.027).
  double min_area = 0.08;
};

/// The overlay of an episode whose first frame is `first_frame` against `demonstration` (frames of
/// `first_frame`'s size): width·height bytes, 1 under the overlay, row-major; empty when it covers less than
/// `min_area`. Throws rarm::Error(kArgument) for frames of different sizes, no demonstration or a bad option.
std::vector<uint8_t> find_overlay(const std::vector<Image>& demonstration, const FrameView& first_frame,
                                  const OverlayRepairOptions& options = {});

/// A RewardSession that repairs each episode's overlay. Not thread-safe, like a session; the Model may be shared.
class OverlayRepairSession {
 public:
  /// Encodes `demonstration` (time order, all of one size) as Reference::from_frames does with
  /// `reference_options` (its transforms apply to the episode's frames after the repair).
  OverlayRepairSession(std::shared_ptr<const Model> model, const std::vector<FrameView>& demonstration,
                       const ReferenceOptions& reference_options = {}, const SessionOptions& session_options = {},
                       const OverlayRepairOptions& repair = {});
  ~OverlayRepairSession();
  OverlayRepairSession(OverlayRepairSession&&) noexcept;
  OverlayRepairSession& operator=(OverlayRepairSession&&) noexcept;

  /// As RewardSession::push. The first frame of an episode sets its overlay; with one, that frame also encodes
  /// the repaired demonstration (the cost of a Reference). Frames must have the demonstration's size.
  Step push(const FrameView& frame);
  /// As RewardSession::push_all.
  std::vector<Step> push_all(const std::vector<FrameView>& frames);
  /// Starts a new episode.
  void reset();

  float progress() const noexcept;
  int64_t frames_seen() const noexcept;
  /// The share of the frame repaired in this episode; 0 with no overlay or before its first frame.
  double overlay_area() const noexcept;
  /// The reference this (or, until the next episode's first frame, the last) episode is scored against: the
  /// demonstration's, or its repaired copy.
  const std::shared_ptr<const Reference>& reference() const noexcept;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace rarm
