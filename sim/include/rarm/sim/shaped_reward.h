// SPDX-License-Identifier: Apache-2.0
// Meta-World's own dense reward (its "v2" reward functions), the reward that state-based agents are known to
// learn the tasks with: a reaching term, then the task's object-to-target term.
#pragma once

#include "rarm/sim/mujoco_env.h"

namespace rarm::sim {

/// dm_control's `tolerance` with the long-tail sigmoid, as Meta-World's reward_utils uses it: 1 inside
/// [lower, upper], falling as 1 / (1 + (d·s)²) with the distance d outside in units of `margin`, where
/// s = 3 makes the value 0.1 at one margin.
double long_tail_tolerance(double x, double lower, double upper, double margin);

/// Meta-World's Hamacher t-norm of two values in [0, 1]: ab / (a + b − ab), 0 when both are 0.
double hamacher_product(double a, double b);

/// The dense reward of drawer-open (0–10) and button-press-wall (0–10), per env step. coffee-pull and soccer
/// are not ported: constructing one for them throws std::invalid_argument.
class ShapedReward {
 public:
  explicit ShapedReward(const MujocoEnv& env);
  /// After every env.reset: records the start positions the reward's margins are measured from.
  void reset(const MujocoEnv& env);
  /// The reward of the env's current state.
  double operator()(const MujocoEnv& env) const;

 private:
  double drawer_open(const MujocoEnv& env) const;
  double button_press_wall(const MujocoEnv& env) const;

  TaskId task_;
  int button_start_site_ = -1;
  Vec3 initial_tcp_;
  double button_travel_to_target_ = 0.0;
};

}  // namespace rarm::sim
