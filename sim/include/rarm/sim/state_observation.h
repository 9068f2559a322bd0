// SPDX-License-Identifier: Apache-2.0
// The low-dimensional observation a state-based agent sees: Meta-World's observation vector without the parts
// that carry nothing for the ported tasks.
#pragma once

#include <array>

#include "rarm/sim/mujoco_env.h"

namespace rarm::sim {

/// Meta-World's 39-D vector is [hand (tcp centre) xyz, gripper opening, object xyz + quaternion, a padded second object] at
/// this step and the previous one, then the goal. The quaternions of the ported tasks' objects never change
/// (slide joints or an object at rest) and the second object is zero padding, so this keeps the 17 numbers
/// that move: [hand xyz, gripper opening, object point xyz] now and at the previous env step, then the goal.
inline constexpr int kStateDim = 17;
using StateVector = std::array<float, kStateDim>;

class StateObservation {
 public:
  /// After env.reset: the previous step is the reset state itself, as in Meta-World.
  StateVector reset(const MujocoEnv& env);
  /// After each env.step: the current state, with the one before it.
  StateVector observe(const MujocoEnv& env);

 private:
  std::array<float, 7> previous_{};
};

}  // namespace rarm::sim
