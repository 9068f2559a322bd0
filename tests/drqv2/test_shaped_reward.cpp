// SPDX-License-Identifier: Apache-2.0
// Meta-World's dense reward as ported: the tolerance it is built from, and its order on scripted episodes
// whose outcome is known (a success earns more than each failure mode).
#include <gtest/gtest.h>

#include <rarm/sim/episode.h>
#include <rarm/sim/shaped_reward.h>
#include <rarm/sim/state_observation.h>

#include "sim_test_support.h"

namespace rarm::sim {
namespace {

TEST(ShapedReward, LongTailToleranceIsOneInsideAndATenthAtOneMargin) {
  EXPECT_DOUBLE_EQ(long_tail_tolerance(0.01, 0.0, 0.02, 0.2), 1.0);
  EXPECT_NEAR(long_tail_tolerance(0.22, 0.0, 0.02, 0.2), 0.1, 1e-12);
  EXPECT_NEAR(long_tail_tolerance(0.12, 0.0, 0.02, 0.2), 1.0 / (0.25 * 9.0 + 1.0), 1e-12);
  EXPECT_DOUBLE_EQ(long_tail_tolerance(0.5, 0.0, 0.02, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(hamacher_product(0.0, 0.0), 0.0);
  EXPECT_NEAR(hamacher_product(0.5, 0.5), 0.25 / 0.75, 1e-12);
}

double shaped_return(MujocoEnv& env, const char* policy_name, uint64_t seed, double* final_reward) {
  ShapedReward shaped(env);
  auto policy = make_policy(env.task_id(), policy_name, seed);
  double total = 0.0;
  run_episode(env, *policy, seed, [&](const MujocoEnv& e, int step) {
    if (step == 0) shaped.reset(e);
    else total += shaped(e);
  });
  *final_reward = shaped(env);
  return total;
}

TEST(ShapedReward, SuccessEarnsMoreThanEveryFailure) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  struct Case {
    TaskId task;
    std::vector<const char*> failures;
  };
  for (const Case& c : {Case{TaskId::kDrawerOpen, {"miss_high", "stall_half", "push_closed"}},
                        Case{TaskId::kButtonPressWall, {"press_above", "press_half", "press_beside"}}}) {
    MujocoEnv env(assets, c.task, 250);
    double success_final = 0.0;
    const double success = shaped_return(env, "success", 11, &success_final);
    EXPECT_GT(success_final, 5.0) << task_name(c.task);  // past the reaching terms, which give at most 5 and 2
    for (const char* failure : c.failures) {
      double failure_final = 0.0;
      EXPECT_LT(shaped_return(env, failure, 11, &failure_final), success) << task_name(c.task) << " " << failure;
      EXPECT_LT(failure_final, success_final) << task_name(c.task) << " " << failure;
    }
  }
}

TEST(ShapedReward, RefusesTasksNotPorted) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  MujocoEnv env(assets, TaskId::kSoccer, 10);
  EXPECT_THROW(ShapedReward{env}, std::invalid_argument);
}

TEST(StateObservation, CarriesThePreviousStepAndTheGoal) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  MujocoEnv env(assets, TaskId::kDrawerOpen, 10);
  env.reset(5);
  StateObservation observation;
  const StateVector first = observation.reset(env);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(first[size_t(i)], first[size_t(i + 7)]);
  EXPECT_FLOAT_EQ(first[16], float(env.target_pos().z));
  env.step({1.0, 0.0, 0.0, 0.0});
  const StateVector second = observation.observe(env);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(second[size_t(i + 7)], first[size_t(i)]);
  EXPECT_GT(second[0], first[0]);  // the hand moved along +x
}

}  // namespace
}  // namespace rarm::sim
