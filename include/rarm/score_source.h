// SPDX-License-Identifier: Apache-2.0
// rarm::ScoreSource: where a RewardSession's score rows come from when they do not come from a Reference of
// the learned model. A source cuts the demonstration into clips as a Reference does, calibrates the gate on
// them, and scores a rollout's clip against every one of them; the session keeps the episode's frames, the
// schedule, the blank-frame rule and the gate, so that any comparator gives rewards by the same rules.
#pragma once

#include <vector>

#include "rarm/frame.h"
#include "rarm/progress_gate.h"

namespace rarm {

/// Immutable and thread-safe, like a Reference: many sessions may share one.
class ScoreSource {
 public:
  virtual ~ScoreSource() = default;

  /// T: frames per clip.
  virtual int clip_length() const = 0;
  /// s: frames between consecutive frames of a clip.
  virtual int frame_stride() const = 0;
  /// Frames between the starts of consecutive reference clips (what match tracking's pace is measured in).
  virtual int window_step() const = 0;
  /// The reference clips' progress labels and thresholds, one per clip.
  virtual const GateCalibration& calibration() const = 0;

  /// What the source keeps of one rollout frame, computed once per frame that a scored clip holds. Throws
  /// rarm::Error naming what is wrong with the frame (already checked by validate_frame).
  virtual std::vector<float> encode(const FrameView& frame) const = 0;
  /// The score row of the rollout clip whose frames' encodings are `clip` (T of them, oldest first) against
  /// every reference clip: row[j] = g(c_t, r_j), one per reference clip.
  virtual void score(const std::vector<const std::vector<float>*>& clip, std::vector<float>& row) const = 0;
};

}  // namespace rarm
