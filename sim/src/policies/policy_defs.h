// SPDX-License-Identifier: Apache-2.0
// How each task declares its policies: a description plus a script builder (internal).
#pragma once

#include <functional>
#include <vector>

#include "policies/scripted_policy.h"
#include "rarm/sim/policy.h"
#include "rarm/sim/rng.h"

namespace rarm::sim::detail {

struct PolicyDef {
  PolicyInfo info;
  /// The phases of one episode; draws the episode's variations (heights, pauses, ...) from `rng`.
  std::function<std::vector<Phase>(Rng& rng)> script;
};

/// Each task's policies, the success policy first.
std::vector<PolicyDef> drawer_open_policies();
std::vector<PolicyDef> button_press_wall_policies();
std::vector<PolicyDef> coffee_pull_policies();
std::vector<PolicyDef> soccer_policies();

}  // namespace rarm::sim::detail
