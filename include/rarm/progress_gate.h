// SPDX-License-Identifier: Apache-2.0
// rarm::ProgressGate: the reward rule (model.md §3) applied to score rows: best match, confidence gate,
// monotone progress, reward by mode. It knows nothing about how the scores were computed: RewardSession
// uses it, and so can a caller who replays stored score rows (Step::scores) under another reward mode.
#pragma once

#include <vector>

#include "rarm/session.h"

namespace rarm {

class ProgressGate {
 public:
  /// One progress label π_j and one threshold δ_j per reference clip.
  ProgressGate(std::vector<float> progress_labels, std::vector<float> thresholds, RewardMode mode);

  /// Fills the scored fields of `step` (scored, matched clip, score, threshold, confident, reward,
  /// progress) from the row g(c_t, r_j), j = 0…M−1, and advances the progress. A row holding NaN throws
  /// rarm::Error(kArgument) and changes nothing.
  void score(const float* row, Step& step);
  /// Fills an unscored step: reward 0, the progress so far.
  void skip(Step& step) const;
  void reset() { progress_ = 0.0f; }
  float progress() const { return progress_; }
  int clip_count() const { return static_cast<int>(labels_.size()); }

 private:
  std::vector<float> labels_;
  std::vector<float> thresholds_;
  RewardMode mode_;
  float progress_ = 0.0f;
};

}  // namespace rarm
