// SPDX-License-Identifier: Apache-2.0
#include "self_replay.h"

#include <cstdlib>
#include <string>

#include "rarm/error.h"
#include "rarm/progress_gate.h"

namespace rarm::cli {

SelfReplay replay_reference(const std::vector<float>& self_scores, const std::vector<float>& progress_labels,
                            const std::vector<float>& thresholds) {
  // The gate checks that there are clips and one threshold per label.
  ProgressGate gate(progress_labels, thresholds, RewardMode::kBinary);
  SelfReplay replay;
  replay.clips = gate.clip_count();
  const size_t row_length = static_cast<size_t>(replay.clips);
  if (self_scores.size() != row_length * row_length) {
    const std::string m = std::to_string(replay.clips);
    throw Error(ErrorCode::kArgument, m + " reference clips need a " + m + "x" + m +
                                          " self-score matrix, got " + std::to_string(self_scores.size()) +
                                          " scores");
  }
  long offset_sum = 0;
  for (int j = 0; j < replay.clips; ++j) {
    Step step;
    gate.score(self_scores.data() + j * row_length, step);  // confidence does not depend on past progress
    replay.passed += step.confident;
    replay.self_matched += step.matched_clip == j;
    offset_sum += std::abs(step.matched_clip - j);
  }
  replay.mean_offset = static_cast<double>(offset_sum) / replay.clips;
  return replay;
}

}  // namespace rarm::cli
