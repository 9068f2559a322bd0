// SPDX-License-Identifier: Apache-2.0
// rarm::ProgressGate: the reward rule (model.md §3) applied to score rows: best match, confidence gate,
// monotone progress, reward by mode; with its calibration from a reference's self-scores, the frames a
// session scores, and the window of the optional match tracking (SessionOptions::track_pace, beyond the
// paper). It knows nothing about how the scores were computed: RewardSession uses it, and so can a caller
// who replays stored score rows (Step::scores) under another reward mode, or another comparator.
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
  std::vector<float> thresholds;       ///< δ_j = m_j − Δ_j
  /// Δ in score units: a kSpread slack times `score_spread`; with kStep, whose Δ_j differ per clip, their mean.
  float slack = 0.0f;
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

/// Reference clips a tracked match may move between two scored steps (SessionOptions::track_pace) when the
/// session scores every `score_every` frames and reference clips start every `window_step` frames:
/// ⌈track_pace · score_every / window_step⌉; 0 (off) when `track_pace` is 0. Throws rarm::Error(kArgument)
/// for a negative or non-finite pace, or for score_every or window_step below 1.
int tracking_window(double track_pace, int score_every, int window_step);

class ProgressGate {
 public:
  /// One progress label π_j and one threshold δ_j per reference clip; `window` from tracking_window()
  /// (default 0: off, the paper's rule).
  ProgressGate(std::vector<float> progress_labels, std::vector<float> thresholds, RewardMode mode,
               int window = 0);

  /// Fills the scored fields of `step` (scored, matched clip, score, threshold, confident, blank, reward,
  /// progress) from the row g(c_t, r_j), j = 0…M−1, and advances the progress. The matched clip is the
  /// row's best (ties: lowest j) or, with tracking, the end of the best path (ties: lowest j). A row holding
  /// NaN, or with tracking any non-finite score, throws rarm::Error(kArgument) and changes nothing. With
  /// `blank` (a frame of the clip is blank) the step is not confident in any mode and its reward is 0; the
  /// row still extends the tracked paths.
  void score(const float* row, Step& step, bool blank = false);
  /// Fills an unscored step: reward 0, the progress so far.
  void skip(Step& step) const;
  /// Starts a new episode: progress 0, and tracking starts over.
  void reset() {
    progress_ = 0.0f;
    tracked_ = false;
  }
  float progress() const { return progress_; }
  int clip_count() const { return static_cast<int>(labels_.size()); }

 private:
  // Extends the best paths by one row; returns the clip where the best of them ends.
  int track(const float* row);

  std::vector<float> labels_;
  std::vector<float> thresholds_;
  RewardMode mode_;
  int window_;
  float progress_ = 0.0f;
  bool tracked_ = false;  // path_score_ holds this episode's scored steps
  // path_score_[j]: score of the best path ending at clip j, less the best path's (so ≤ 0, and bounded).
  std::vector<double> path_score_, reachable_;
};

}  // namespace rarm
