// SPDX-License-Identifier: Apache-2.0
// rarm::Step and rarm::RewardMode: what a scored frame yields, and how its reward is computed (model.md §3).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace rarm {

/// How a scored step's reward is computed from the progress p_t.
enum class RewardMode {
  kBinary,      ///< r = 1 when p_t > p_{t−1}, else 0 (the paper)
  kDelta,       ///< r = p_t − p_{t−1}; the rewards of an episode sum to its final progress
  kUngated,     ///< ablation: like kBinary with every best match accepted (Δ = ∞)
  kSimilarity,  ///< ablation: r = max_j g(c_t, r_j), the paper's "similarity reward"
};

/// "binary", "delta", "ungated", "similarity"; `parse_reward_mode` throws rarm::Error(kArgument).
const char* reward_mode_name(RewardMode mode) noexcept;
RewardMode parse_reward_mode(const std::string& name);

/// What one pushed frame produced. Unscored frames carry reward 0 and the progress so far.
struct Step {
  int64_t frame_index = 0;  ///< 0-based index of the frame in the episode
  bool scored = false;      ///< a full clip existed and this frame was due for scoring
  float reward = 0.0f;
  float progress = 0.0f;    ///< p_t after this frame
  int matched_clip = -1;    ///< j* (scored steps only): the row's best match, or the tracked one
  float match_score = std::numeric_limits<float>::quiet_NaN();  ///< g(c_t, r_{j*})
  float threshold = std::numeric_limits<float>::quiet_NaN();    ///< δ_{j*}
  bool confident = false;   ///< match_score ≥ threshold (always true in kUngated), and the clip is not blank
  /// Scored steps only: a frame of the clip is blank (is_blank_frame). Such a step is never confident and
  /// earns nothing, in every mode: no progress, reward 0 (also in kSimilarity, where 0 is what an unscored
  /// step earns). Frames given to `push_encoded` are never taken as blank.
  bool blank = false;
  std::vector<float> scores;  ///< g(c_t, r_j) for all j, when `keep_scores`
};

}  // namespace rarm
