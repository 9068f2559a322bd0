// SPDX-License-Identifier: Apache-2.0
// A comparator whose rollouts are first aligned to each reference's view (rarm/experimental/view_align.h) and/or
// colour-matched to it (rarm/experimental/colour_match.h), as a RewardSession with the view_alignment() and
// colour_matching() transforms treats them; for `rarm eval --align-view` and `--match-colour`.
#pragma once

#include "comparator.h"

namespace rarm::eval {

/// Which of a session's per-episode maps to apply to every rollout.
struct RolloutMatching {
  bool align_view = false;
  bool match_colour = false;

  bool any() const { return align_view || match_colour; }
};

/// `inner` with every rollout aligned, then colour-matched, to each reference before it is scored against that
/// reference, as `matching` asks. With several references each rollout is then scored once per reference, so
/// it costs that many times the scoring.
NamedComparator matched_to_reference(NamedComparator inner, RolloutMatching matching);

}  // namespace rarm::eval
