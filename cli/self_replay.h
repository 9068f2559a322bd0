// SPDX-License-Identifier: Apache-2.0
// How the confidence gate treats the reference itself: each reference clip r_j replayed as a rollout clip,
// scored against every reference clip (row j of the self-score matrix). A gate that rejects the
// demonstration it was calibrated on, or matches its clips to far-away ones, will not reward rollouts well.
#pragma once

#include <vector>

namespace rarm::cli {

/// What the gate made of the reference's own clips.
struct SelfReplay {
  int clips = 0;           ///< M
  int passed = 0;          ///< clips j whose best match j* clears the gate: g(r_j, r_{j*}) ≥ δ_{j*}
  int self_matched = 0;    ///< clips j whose best match is j itself
  double mean_offset = 0;  ///< mean |j* − j|, in clips

  double pass_fraction() const { return static_cast<double>(passed) / clips; }
  double match_fraction() const { return static_cast<double>(self_matched) / clips; }
};

/// Replays the row-major M×M self-score matrix g(r_j, r_k) (row = query clip j) through a binary-mode gate
/// with the reference's progress labels and thresholds (one each per clip; j* = argmax, ties → lowest k).
/// Throws rarm::Error(kArgument) when the sizes disagree, there is no clip, or a score is NaN.
SelfReplay replay_reference(const std::vector<float>& self_scores, const std::vector<float>& progress_labels,
                            const std::vector<float>& thresholds);

}  // namespace rarm::cli
