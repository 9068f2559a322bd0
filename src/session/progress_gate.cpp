// SPDX-License-Identifier: Apache-2.0
#include "rarm/progress_gate.h"

#include <cmath>

#include "util/check.h"

namespace rarm {

const char* reward_mode_name(RewardMode mode) noexcept {
  switch (mode) {
    case RewardMode::kBinary: return "binary";
    case RewardMode::kDelta: return "delta";
    case RewardMode::kUngated: return "ungated";
    case RewardMode::kSimilarity: return "similarity";
  }
  return "unknown";
}

RewardMode parse_reward_mode(const std::string& name) {
  for (RewardMode m : {RewardMode::kBinary, RewardMode::kDelta, RewardMode::kUngated,
                       RewardMode::kSimilarity}) {
    if (name == reward_mode_name(m)) return m;
  }
  fail(ErrorCode::kArgument, "unknown reward mode '", name,
       "' (expected binary, delta, ungated or similarity)");
}

ProgressGate::ProgressGate(std::vector<float> progress_labels, std::vector<float> thresholds,
                           RewardMode mode)
    : labels_(std::move(progress_labels)), thresholds_(std::move(thresholds)), mode_(mode) {
  RARM_CHECK(!labels_.empty() && labels_.size() == thresholds_.size(), ErrorCode::kArgument,
             "ProgressGate needs one threshold per progress label, got ", labels_.size(), " labels and ",
             thresholds_.size(), " thresholds");
}

void ProgressGate::skip(Step& step) const {
  step.scored = false;
  step.reward = 0.0f;
  step.progress = progress_;
}

void ProgressGate::score(const float* row, Step& step) {
  int best = 0;
  for (int j = 0; j < clip_count(); ++j) {
    RARM_CHECK(!std::isnan(row[j]), ErrorCode::kArgument, "score of reference clip ", j,
               " is NaN (does the checkpoint hold NaN or Inf weights?)");
    if (row[j] > row[best]) best = j;  // strict: ties keep the lowest j
  }
  step.scored = true;
  step.matched_clip = best;
  step.match_score = row[best];
  step.threshold = thresholds_[best];
  step.confident = mode_ == RewardMode::kUngated || row[best] >= thresholds_[best];
  const float previous = progress_;
  if (step.confident && labels_[best] > previous) progress_ = labels_[best];
  step.progress = progress_;
  switch (mode_) {
    case RewardMode::kBinary:
    case RewardMode::kUngated: step.reward = progress_ > previous ? 1.0f : 0.0f; break;
    case RewardMode::kDelta: step.reward = progress_ - previous; break;
    case RewardMode::kSimilarity: step.reward = row[best]; break;
  }
}

}  // namespace rarm
