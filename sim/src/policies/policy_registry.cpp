// SPDX-License-Identifier: Apache-2.0
// The table of every task's policies and the factory that turns (task, name, seed) into a policy.
#include <array>
#include <stdexcept>
#include <string>

#include "policies/policy_defs.h"

namespace rarm::sim {
namespace {

constexpr double kActionNoiseStd = 0.1;
constexpr std::uint64_t kPolicyStream = 1;  // the policy's draws never reuse the reset's (stream 0 = seed)

const std::vector<detail::PolicyDef>& definitions(TaskId task) {
  static const std::array<std::vector<detail::PolicyDef>, 4> table = {
      detail::drawer_open_policies(), detail::button_press_wall_policies(), detail::coffee_pull_policies(),
      detail::soccer_policies()};
  return table.at(static_cast<size_t>(task));
}

}  // namespace

std::string_view failure_mode_name(FailureMode mode) {
  switch (mode) {
    case FailureMode::kNone: return "none";
    case FailureMode::kMissedGrasp: return "missed_grasp";
    case FailureMode::kStall: return "stall";
    case FailureMode::kWrongWay: return "wrong_way";
    case FailureMode::kOffCourse: return "off_course";
    case FailureMode::kUndo: return "undo";
  }
  throw std::invalid_argument("unknown FailureMode");
}

const std::vector<PolicyInfo>& policies_for(TaskId task) {
  static const std::array<std::vector<PolicyInfo>, 4> infos = [] {
    std::array<std::vector<PolicyInfo>, 4> all;
    for (TaskId t : kAllTasks)
      for (const detail::PolicyDef& def : definitions(t)) all.at(static_cast<size_t>(t)).push_back(def.info);
    return all;
  }();
  return infos.at(static_cast<size_t>(task));
}

const PolicyInfo& find_policy(TaskId task, std::string_view name) {
  std::string valid;
  for (const PolicyInfo& info : policies_for(task)) {
    if (info.name == name) return info;
    valid += (valid.empty() ? "" : ", ") + info.name;
  }
  throw std::invalid_argument("task " + std::string(task_name(task)) + " has no policy '" + std::string(name) +
                              "' (policies: " + valid + ")");
}

std::unique_ptr<Policy> make_policy(TaskId task, std::string_view name, std::uint64_t seed) {
  for (const detail::PolicyDef& def : definitions(task)) {
    if (def.info.name != name) continue;
    // The script's variations are drawn first, then the same stream feeds the action noise.
    Rng rng(derive_seed(seed, kPolicyStream));
    std::vector<detail::Phase> phases = def.script(rng);
    return std::make_unique<detail::ScriptedPolicy>(std::move(phases), rng, kActionNoiseStd);
  }
  find_policy(task, name);  // throws, listing the task's policies
  throw std::logic_error("unreachable: find_policy knows a policy the table lacks");
}

}  // namespace rarm::sim
