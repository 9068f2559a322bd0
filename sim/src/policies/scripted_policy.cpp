// SPDX-License-Identifier: Apache-2.0
#include "policies/scripted_policy.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace rarm::sim::detail {

ScriptedPolicy::ScriptedPolicy(std::vector<Phase> phases, Rng rng, double noise_std)
    : phases_(std::move(phases)), rng_(rng), noise_std_(noise_std) {
  if (phases_.empty()) throw std::invalid_argument("ScriptedPolicy needs at least one phase");
}

Action ScriptedPolicy::act(const MujocoEnv& env) {
  const Vec3 tcp = env.tcp_center();
  if (steps_in_phase_ == 0) phase_start_ = tcp;
  Vec3 target = phases_[current_].target(env, phase_start_);
  while (current_ + 1 < phases_.size()) {
    const Phase& phase = phases_[current_];
    const bool arrived = norm(target - tcp) <= phase.tolerance && steps_in_phase_ >= phase.min_steps;
    const bool told = phase.until && phase.until(env);
    if (!arrived && !told && steps_in_phase_ < phase.max_steps) break;
    ++current_;
    steps_in_phase_ = 0;
    phase_start_ = tcp;
    target = phases_[current_].target(env, phase_start_);
  }
  ++steps_in_phase_;

  // Steer the mocap to where it must be for the TCP to sit on the target (the weld holds the hand on the
  // mocap), not the TCP itself: the hand lags the mocap, and closing the loop on the TCP overshoots.
  const Phase& phase = phases_[current_];
  const Vec3 mocap_goal = target - (tcp - env.hand_pos());
  const Vec3 error = mocap_goal - env.mocap_pos();
  auto axis = [&](double e) {
    const double a = std::clamp(e / kActionScale, -phase.speed, phase.speed) + noise_std_ * rng_.normal();
    return std::clamp(a, -1.0, 1.0);
  };
  return {axis(error.x), axis(error.y), axis(error.z), phase.grip};
}

}  // namespace rarm::sim::detail
