// SPDX-License-Identifier: Apache-2.0
// The perturbations `rarm eval` measures robustness under: the RARM paper's four appearance changes and
// three time warps. All are deterministic.
#pragma once

#include <string>
#include <vector>

#include "rarm/video.h"

namespace rarm::eval {

enum class Perturbation {
  kNone,
  kGlare,        ///< bright elliptical spots, as from a light reflecting off the table
  kColourShift,  ///< a green tint with lowered contrast
  kOcclusion,    ///< a grey box over a quarter of the frame
  kWarp,         ///< a perspective warp, as from a moved camera
  kSlower,       ///< 2× slower: every frame twice
  kFaster,       ///< 2× faster: every other frame
  kPauses,       ///< the robot stops: a frame held for a quarter of the length, twice
};

const std::vector<Perturbation>& all_perturbations();
const char* perturbation_name(Perturbation p);

/// The perturbed rollout. Appearance changes keep the frame count; time warps change it.
std::vector<Image> perturb(const std::vector<Image>& frames, Perturbation p);

/// Time-reversed copy.
std::vector<Image> reversed(const std::vector<Image>& frames);
/// The middle frame repeated frames.size() times (a rollout that does nothing).
std::vector<Image> frozen(const std::vector<Image>& frames);
/// A seeded random permutation of the frames.
std::vector<Image> shuffled(const std::vector<Image>& frames, unsigned seed);

}  // namespace rarm::eval
