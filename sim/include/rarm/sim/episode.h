// SPDX-License-Identifier: Apache-2.0
// Runs one episode of a policy in an env and records what the benchmark needs to know about it.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "rarm/sim/mujoco_env.h"
#include "rarm/sim/policy.h"

namespace rarm::sim {

struct EpisodeResult {
  int steps = 0;                ///< env steps taken (= env.max_steps())
  bool success = false;         ///< success of the episode: the task's success test at the final step
  bool success_any = false;     ///< the test held at some step (a policy that undoes its work has this)
  int first_success_step = -1;  ///< the first step (1-based) where it held, or −1
  bool unstable = false;        ///< MuJoCo reported bad numbers during the episode
  /// Ground-truth progress per state: [0] after reset, [t] after step t (steps + 1 values, one per frame).
  std::vector<double> progress;
};

/// Called after the reset and after every step, e.g. to render a frame; `step` is 0 after the reset.
using StateCallback = std::function<void(const MujocoEnv& env, int step)>;

/// Resets `env` with `seed`, then steps `policy` until the episode is truncated.
EpisodeResult run_episode(MujocoEnv& env, Policy& policy, std::uint64_t seed, const StateCallback& on_state = {});

}  // namespace rarm::sim
