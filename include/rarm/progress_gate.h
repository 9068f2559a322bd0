// SPDX-License-Identifier: Apache-2.0
// rarm::ProgressGate: the reward rule (model.md §3) applied to score rows: best match, confidence gate,
// monotone progress, reward by mode; with its calibration from a reference's self-scores and the frames a
// session scores. It knows nothing about how the scores were computed: RewardSession uses it, and so can a
// caller who replays stored score rows (Step::scores) under another reward mode, or another comparator.
#pragma once

#include <cstdint>
#include <vector>

#include "rarm/config.h"
#include "rarm/session.h"

namespace rarm {

/// What the gate needs from a reference's self-comparison (model.md §3), whatever computed the scores.
struct GateCalibration {
  std::vector<float> progress_labels;  ///< π_j = j/(M−1); 1 when M = 1
  std::vector<float> self_max;         ///< m_j = max_k g(r_j, r_k), k including j
  std::vector<float> thresholds;       ///< δ_j = m_j − Δ
  float slack = 0.0f;                  ///< Δ in score units (a kSpread slack times `score_spread`)
  /// Standard deviation of the off-diagonal self-scores g(r_j, r_k), j ≠ k; 0 when M = 1.
  float score_spread = 0.0f;
};

/// Calibrates the gate from the row-major M×M self-score matrix g(r_j, r_k) (row = query clip j),
/// M = `clip_count`, with slack `slack` in `unit`. Throws rarm::Error(kArgument) when M < 1, the matrix is
/// not M×M, a score is not finite, or the slack is negative or not finite.
GateCalibration calibrate_gate(const std::vector<float>& self_scores, int clip_count, double slack,
                               SlackUnit unit);

/// Whether a session scores frame `frame_index` (model.md §3): the clip ending there exists
/// (frame_index ≥ clip_span = (T−1)·stride), and it lies a multiple of `score_every` (≥ 1) frames after
/// the first such frame.
inline bool is_scored_frame(int64_t frame_index, int64_t clip_span, int score_every) {
  return frame_index >= clip_span && (frame_index - clip_span) % score_every == 0;
}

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
