// SPDX-License-Identifier: Apache-2.0
// Scripted, state-based policies: per task one that solves it and several plausible ways to fail.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "rarm/sim/mujoco_env.h"
#include "rarm/sim/task.h"

namespace rarm::sim {

class Policy {
 public:
  virtual ~Policy() = default;
  /// The action for the env's current state. A policy is made for one episode and keeps its phase.
  virtual Action act(const MujocoEnv& env) = 0;
};

/// The kinds of failure the benchmark spreads its failures over.
enum class FailureMode {
  kNone,         ///< a success policy
  kMissedGrasp,  ///< wrong grasp / contact height, or the handle/object missed
  kStall,        ///< stops half way and stays there
  kWrongWay,     ///< pushes or pulls in the wrong direction
  kOffCourse,    ///< knocks or drags the object off course
  kUndo,         ///< reaches the goal, then undoes it
};

/// "none", "missed_grasp", "stall", "wrong_way", "off_course", "undo".
std::string_view failure_mode_name(FailureMode mode);

struct PolicyInfo {
  std::string name;  ///< "success" for the success policy; the failure's name otherwise
  FailureMode failure_mode = FailureMode::kNone;
  std::string description;
  bool scripted_to_succeed() const { return failure_mode == FailureMode::kNone; }
};

/// Every policy of `task`, the success policy first.
const std::vector<PolicyInfo>& policies_for(TaskId task);

/// The policy of `task` called `name`; throws std::invalid_argument listing the task's policies.
const PolicyInfo& find_policy(TaskId task, std::string_view name);

/// A fresh policy for one episode. `seed` draws its noise (σ 0.1 per action axis) and its per-episode
/// variations (heights, pause lengths, where it stalls), so (task, name, seed) fixes the episode.
/// Throws std::invalid_argument for an unknown name, as find_policy does.
std::unique_ptr<Policy> make_policy(TaskId task, std::string_view name, std::uint64_t seed);

}  // namespace rarm::sim
