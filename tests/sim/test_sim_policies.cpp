// SPDX-License-Identifier: Apache-2.0
// The scripted policies do what they are scripted to: each success policy solves its task on at least
// 9 of 10 seeds, each failure mode fails on all 10 (undo modes reach the goal first), in Meta-World's
// 500-step episodes; and every episode of the benchmark set ends as its role says.
#include <ostream>
#include <set>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "rarm/sim/benchmark_plan.h"
#include "rarm/sim/episode.h"
#include "rarm/sim/policy.h"
#include "sim_test_support.h"

namespace rarm::sim {
namespace {

constexpr int kSeeds = 10;

struct TaskPolicy {
  TaskId task;
  std::string policy;
  friend void PrintTo(const TaskPolicy& p, std::ostream* os) { *os << task_name(p.task) << "/" << p.policy; }
};

std::vector<TaskPolicy> every_policy() {
  std::vector<TaskPolicy> all;
  for (TaskId task : kAllTasks)
    for (const PolicyInfo& info : policies_for(task)) all.push_back({task, info.name});
  return all;
}

class ScriptedPolicies : public ::testing::TestWithParam<TaskPolicy> {};

TEST_P(ScriptedPolicies, EndAsScriptedOnTenSeeds) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  const auto& [task, name] = GetParam();
  const PolicyInfo& info = find_policy(task, name);
  MujocoEnv env(assets, task);
  int successes = 0;
  int reached = 0;
  for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
    auto policy = make_policy(task, name, seed);
    const EpisodeResult result = run_episode(env, *policy, seed);
    EXPECT_FALSE(result.unstable) << "seed " << seed;
    EXPECT_EQ(result.steps, kMaxPathLength);
    EXPECT_EQ(result.progress.size(), static_cast<size_t>(kMaxPathLength) + 1);
    successes += result.success;
    reached += result.success_any;
    if (!info.scripted_to_succeed()) {
      EXPECT_FALSE(result.success) << "seed " << seed << " succeeded";
    }
  }
  if (info.scripted_to_succeed()) {
    EXPECT_GE(successes, 9);
  }
  if (info.failure_mode == FailureMode::kUndo) {
    EXPECT_GE(reached, 9) << "an undo mode should reach the goal first";
  }
}

INSTANTIATE_TEST_SUITE_P(AllTasks, ScriptedPolicies, ::testing::ValuesIn(every_policy()),
                         [](const ::testing::TestParamInfo<TaskPolicy>& param) {
                           std::string id = std::string(task_name(param.param.task)) + "_" + param.param.policy;
                           for (char& c : id)
                             if (c == '-') c = '_';
                           return id;
                         });

TEST(Episodes, SameSeedSameProgress) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  MujocoEnv env(assets, TaskId::kSoccer, 120);
  auto run = [&](std::uint64_t seed) {
    auto policy = make_policy(TaskId::kSoccer, "success", seed);
    return run_episode(env, *policy, seed).progress;
  };
  EXPECT_EQ(run(5), run(5));
  EXPECT_NE(run(5), run(6));
}

TEST(PolicyRegistry, EachTaskHasASuccessAndSeveralFailureModes) {
  for (TaskId task : kAllTasks) {
    const auto& policies = policies_for(task);
    ASSERT_FALSE(policies.empty());
    EXPECT_EQ(policies.front().name, "success");
    EXPECT_TRUE(policies.front().scripted_to_succeed());
    std::set<std::string> names;
    std::set<FailureMode> modes;
    for (const PolicyInfo& info : policies) {
      EXPECT_TRUE(names.insert(info.name).second) << "duplicate " << info.name;
      if (!info.scripted_to_succeed()) modes.insert(info.failure_mode);
    }
    EXPECT_GE(modes.size(), 4u) << task_name(task);
  }
  EXPECT_THROW(make_policy(TaskId::kSoccer, "no_such_policy", 0), std::invalid_argument);
  EXPECT_THROW(find_policy(TaskId::kSoccer, "no_such_policy"), std::invalid_argument);
}

constexpr BenchmarkSplit kSplits[] = {BenchmarkSplit::kTest, BenchmarkSplit::kValidation};

TEST(BenchmarkPlan, TwentyOneEpisodesPerTaskWithDisjointSeeds) {
  for (BenchmarkSplit split : kSplits) {
    const auto plan = benchmark_plan(split);
    ASSERT_EQ(plan.size(), kAllTasks.size() * (1 + 2 * kEpisodesPerRole));
    for (TaskId task : kAllTasks) {
      std::set<std::uint64_t> seeds;
      std::set<std::string> failure_policies;
      int references = 0;
      for (const PlannedEpisode& episode : plan) {
        if (episode.task != task) continue;
        EXPECT_TRUE(seeds.insert(episode.seed).second) << "seed " << episode.seed << " used twice";
        references += episode.role == EpisodeRole::kReference;
        if (episode.role == EpisodeRole::kFailure) failure_policies.insert(episode.policy);
        EXPECT_EQ(episode.role != EpisodeRole::kFailure, find_policy(task, episode.policy).scripted_to_succeed());
      }
      EXPECT_EQ(references, 1) << split_name(split);
      EXPECT_EQ(failure_policies.size(), policies_for(task).size() - 1) << "every failure mode is used";
    }
  }
}

TEST(BenchmarkPlan, TestAndValidationShareNoSeedAndKeepTheTestSeeds) {
  const auto test = benchmark_plan();  // the default split
  const auto validation = benchmark_plan(BenchmarkSplit::kValidation);
  std::set<std::uint64_t> test_seeds;
  for (const PlannedEpisode& episode : test) test_seeds.insert(episode.seed);
  EXPECT_EQ(*test_seeds.begin(), kReferenceSeed);
  EXPECT_EQ(*test_seeds.rbegin(), kFirstFailureSeed + kEpisodesPerRole - 1);
  ASSERT_EQ(validation.size(), test.size());
  for (size_t i = 0; i < validation.size(); ++i) {
    EXPECT_EQ(test_seeds.count(validation[i].seed), 0u) << "validation seed " << validation[i].seed;
    EXPECT_EQ(validation[i].seed, test[i].seed + kValidationSeedOffset);
    EXPECT_EQ(validation[i].policy, test[i].policy);  // the same plan, other seeds
  }
}

TEST(BenchmarkPlan, SplitNamesRoundTripAndUnknownNamesThrow) {
  for (BenchmarkSplit split : kSplits) EXPECT_EQ(parse_split(split_name(split)), split);
  EXPECT_THROW(parse_split("train"), std::invalid_argument);
}

TEST(BenchmarkPlan, EveryEpisodeEndsAsItsRoleSays) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  for (TaskId task : kAllTasks) {
    MujocoEnv env(assets, task, kBenchmarkSteps);
    for (BenchmarkSplit split : kSplits) {
      for (const PlannedEpisode& episode : benchmark_plan(split)) {
        if (episode.task != task) continue;
        auto policy = make_policy(task, episode.policy, episode.seed);
        const EpisodeResult result = run_episode(env, *policy, episode.seed);
        EXPECT_EQ(result.success, episode.role != EpisodeRole::kFailure)
            << split_name(split) << " " << task_name(task) << " " << role_name(episode.role) << " "
            << episode.policy << " seed " << episode.seed;
      }
    }
  }
}

}  // namespace
}  // namespace rarm::sim
