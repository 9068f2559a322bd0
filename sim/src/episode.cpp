// SPDX-License-Identifier: Apache-2.0
#include "rarm/sim/episode.h"

namespace rarm::sim {

EpisodeResult run_episode(MujocoEnv& env, Policy& policy, std::uint64_t seed, const StateCallback& on_state) {
  EpisodeResult result;
  env.reset(seed);
  result.progress.reserve(static_cast<size_t>(env.max_steps()) + 1);
  result.progress.push_back(env.progress());
  if (on_state) on_state(env, 0);
  StepResult step;
  do {
    step = env.step(policy.act(env));
    ++result.steps;
    result.progress.push_back(step.progress);
    if (step.success && !result.success_any) {
      result.success_any = true;
      result.first_success_step = result.steps;
    }
    if (on_state) on_state(env, result.steps);
  } while (!step.truncated);
  result.success = step.success;
  result.unstable = step.unstable;
  return result;
}

}  // namespace rarm::sim
