// SPDX-License-Identifier: Apache-2.0
// A comparator whose rollouts first go through frame transforms (rarm/frame_transform.h) prepared from each
// reference, as a RewardSession on a Reference made with those transforms treats them; for `rarm eval
// --align-view`, `--match-colour` and `--rebase-changes`, with every comparator.
#pragma once

#include <memory>
#include <vector>

#include "comparator.h"
#include "rarm/frame_transform.h"

namespace rarm::eval {

/// `inner` with every rollout passed through `transforms`, in order, each prepared from the reference and set
/// from the rollout's first frame, before it is scored against that reference. With several references each
/// rollout is then scored once per reference, so it costs that many times the scoring.
NamedComparator transformed_for_reference(NamedComparator inner,
                                          std::vector<std::shared_ptr<const FrameTransform>> transforms);

}  // namespace rarm::eval
