// SPDX-License-Identifier: Apache-2.0
// The learned comparator of `rarm eval`: a checkpoint, through Reference and RewardSession.
#pragma once

#include <memory>
#include <string>

#include "comparator.h"
#include "rarm/model.h"

namespace rarm::eval {

/// Scores rollouts with `model`, exactly as a RewardSession rewards them.
NamedComparator model_comparator(std::string name, std::shared_ptr<const Model> model);

}  // namespace rarm::eval
