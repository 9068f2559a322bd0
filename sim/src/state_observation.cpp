// SPDX-License-Identifier: Apache-2.0
#include "rarm/sim/state_observation.h"

#include <algorithm>

namespace rarm::sim {
namespace {

std::array<float, 7> current_part(const MujocoEnv& env) {
  const Vec3 hand = env.tcp_center();  // Meta-World's obs[:3] is the tcp centre
  const Vec3 object = env.object_pos();
  return {float(hand.x), float(hand.y), float(hand.z), float(env.gripper_opening()),
          float(object.x), float(object.y), float(object.z)};
}

StateVector assemble(const std::array<float, 7>& current, const std::array<float, 7>& previous, const Vec3& goal) {
  StateVector state{};
  std::copy(current.begin(), current.end(), state.begin());
  std::copy(previous.begin(), previous.end(), state.begin() + 7);
  state[14] = float(goal.x);
  state[15] = float(goal.y);
  state[16] = float(goal.z);
  return state;
}

}  // namespace

StateVector StateObservation::reset(const MujocoEnv& env) {
  previous_ = current_part(env);
  return assemble(previous_, previous_, env.target_pos());
}

StateVector StateObservation::observe(const MujocoEnv& env) {
  const std::array<float, 7> current = current_part(env);
  const StateVector state = assemble(current, previous_, env.target_pos());
  previous_ = current;
  return state;
}

}  // namespace rarm::sim
