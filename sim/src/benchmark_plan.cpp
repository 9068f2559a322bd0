// SPDX-License-Identifier: Apache-2.0
#include "rarm/sim/benchmark_plan.h"

#include <stdexcept>

#include "rarm/sim/policy.h"

namespace rarm::sim {

std::string_view role_name(EpisodeRole role) {
  switch (role) {
    case EpisodeRole::kReference: return "reference";
    case EpisodeRole::kSuccess: return "success";
    case EpisodeRole::kFailure: return "failure";
  }
  throw std::invalid_argument("unknown EpisodeRole");
}

std::string_view split_name(BenchmarkSplit split) {
  switch (split) {
    case BenchmarkSplit::kTest: return "test";
    case BenchmarkSplit::kValidation: return "validation";
  }
  throw std::invalid_argument("unknown BenchmarkSplit");
}

BenchmarkSplit parse_split(std::string_view name) {
  for (BenchmarkSplit split : {BenchmarkSplit::kTest, BenchmarkSplit::kValidation}) {
    if (name == split_name(split)) return split;
  }
  throw std::invalid_argument("unknown benchmark split '" + std::string(name) + "' (test or validation)");
}

RenderOptions benchmark_render_options() {
  RenderOptions options;
  options.width = 128;
  options.height = 128;
  options.camera = "corner2";
  options.shadows = false;
  options.reflections = false;
  options.msaa_samples = 0;
  return options;
}

std::vector<PlannedEpisode> benchmark_plan(BenchmarkSplit split) {
  const std::uint64_t offset = split == BenchmarkSplit::kValidation ? kValidationSeedOffset : 0;
  std::vector<PlannedEpisode> plan;
  for (TaskId task : kAllTasks) {
    std::vector<std::string> success_policies;
    std::vector<std::string> failure_policies;
    for (const PolicyInfo& info : policies_for(task))
      (info.scripted_to_succeed() ? success_policies : failure_policies).push_back(info.name);
    if (success_policies.empty() || failure_policies.empty())
      throw std::logic_error("task " + std::string(task_name(task)) + " lacks a success or a failure policy");

    plan.push_back({task, EpisodeRole::kReference, success_policies.front(), kReferenceSeed + offset});
    for (int i = 0; i < kEpisodesPerRole; ++i)
      plan.push_back({task, EpisodeRole::kSuccess, success_policies.front(), kFirstSuccessSeed + offset + i});
    for (int i = 0; i < kEpisodesPerRole; ++i)
      plan.push_back(
          {task, EpisodeRole::kFailure, failure_policies[i % failure_policies.size()], kFirstFailureSeed + offset + i});
  }
  return plan;
}

}  // namespace rarm::sim
