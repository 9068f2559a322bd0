// SPDX-License-Identifier: Apache-2.0
// A comparator whose rollouts are colour-matched to each reference first (rarm/colour_match.h), as a
// RewardSession with SessionOptions::match_colour matches them; for `rarm eval --match-colour`.
#pragma once

#include "comparator.h"

namespace rarm::eval {

/// `inner` with every rollout matched to each reference before it is scored against that reference. With
/// several references each rollout is scored once per reference, so it costs that many times the scoring.
Comparator colour_matched(Comparator inner);

}  // namespace rarm::eval
