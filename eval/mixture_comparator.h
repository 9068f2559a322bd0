// SPDX-License-Identifier: Apache-2.0
// A comparator made of others: its score is the mean of theirs, each divided by the spread of its own
// reference self-scores so that no member's scale dominates. Its gate is calibrated on the mixed
// self-scores, so it gets its own slack like any comparator. Members must cut the same reference clips.
#pragma once

#include <vector>

#include "comparator.h"
#include "rarm/config.h"

namespace rarm::eval {

/// The mixture of `members` (at least two), named `name`. Its default slack and unit are `like`'s, used
/// where the scoring options give none. Calibrating throws rarm::Error(kArgument) when the members cut
/// different numbers of reference clips.
NamedComparator mixture_comparator(std::string name, std::vector<NamedComparator> members, const ModelConfig& like);

}  // namespace rarm::eval
