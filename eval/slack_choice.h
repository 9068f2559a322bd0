// SPDX-License-Identifier: Apache-2.0
// Choosing a comparator's gate slack on held-out training-domain videos only (never benchmark rollouts):
// each video is a reference; the gate (confident ⇔ g(c, r_j*) ≥ m_j* − κ·spread) should accept a copy of
// it that looks different (a random crop and colour change, like a rollout under other lighting) where the
// copy matches the right moment, and reject the video played backwards and another video. The same rule
// for every comparator, so a learned model and the pixel baseline each get the slack that suits its
// own score scale.
#pragma once

#include <cstdint>
#include <vector>

#include "comparator.h"

namespace rarm::eval {

struct SlackChoiceOptions {
  ScoringOptions scoring;  ///< frame stride and threads; every clip is a reference clip and scored
  int tolerance = 2;       ///< reference clips a correct match may be off by
  uint32_t seed = 0;       ///< of the changed copies
  ProgressCallback progress;  ///< called with (videos done, videos total)
};

/// Accept rates per slack κ (spread units) of the grid, means over the videos, and the chosen κ.
struct SlackChoice {
  std::vector<double> slacks;    ///< 0.25, 0.5, …, 6
  std::vector<double> changed;   ///< accepted and within `tolerance` of the right clip
  std::vector<double> reversed;  ///< accepted, the video played backwards
  std::vector<double> other;     ///< accepted, another video against this reference
  int chosen = 0;                ///< argmax of changed − (reversed + other)/2, the first on ties
  double chosen_slack() const { return slacks[static_cast<size_t>(chosen)]; }
};

/// The changed copy of a video: one random resized crop (area 80–100 %, aspect 3:4–4:3, resized back to
/// the frame size) and one brightness, contrast and saturation change (±15 %) and tint (±5 %) for all
/// frames, drawn from `seed`.
std::vector<Image> changed_copy(const std::vector<Image>& frames, uint32_t seed);

/// Runs the rule of this header for `comparator` on `videos` (at least two). Throws rarm::Error(kArgument)
/// for fewer than two videos or one too short for a clip.
SlackChoice choose_slack(const NamedComparator& comparator, const std::vector<std::vector<Image>>& videos,
                         const SlackChoiceOptions& options);

/// Accept rates of one comparator's rows, for choose_slack and its tests: per κ of `slacks`, the fraction of
/// scored steps whose match clears m_j* − κ·spread (and, when `expected_clip` is given, lies within
/// `tolerance` clips of expected_clip(frame)).
std::vector<double> accept_rates(const std::vector<Step>& steps, const GateCalibration& calibration,
                                 const std::vector<double>& slacks, int tolerance,
                                 const std::vector<int64_t>* expected_clip);

}  // namespace rarm::eval
