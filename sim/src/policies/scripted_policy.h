// SPDX-License-Identifier: Apache-2.0
// The building block of every scripted policy: a list of phases, each steering the TCP towards a target
// that is recomputed from the simulator state every step (internal).
#pragma once

#include <functional>
#include <utility>
#include <vector>

#include "rarm/sim/mujoco_env.h"
#include "rarm/sim/policy.h"
#include "rarm/sim/rng.h"

namespace rarm::sim::detail {

/// Where the TCP should go, from the current state and the TCP position when the phase began.
using Target = std::function<Vec3(const MujocoEnv& env, const Vec3& start)>;
/// A condition on the state that ends a phase early.
using Until = std::function<bool(const MujocoEnv& env)>;

struct Phase {
  Target target;
  double grip = -1.0;       ///< gripper command for the whole phase (+1 closed, −1 open)
  double tolerance = 0.01;  ///< the phase ends once the TCP is this close to its target...
  int min_steps = 0;        ///< ...and it has lasted this long
  int max_steps = 150;      ///< it ends after this many steps in any case
  double speed = 1.0;       ///< largest |action| per axis: 1 is 1 cm per step
  Until until;              ///< ends the phase early when it returns true

  Phase& within(double metres) {
    tolerance = metres;
    return *this;
  }
  Phase& at_most(int steps) {
    max_steps = steps;
    return *this;
  }
  Phase& at_speed(double s) {
    speed = s;
    return *this;
  }
  Phase& ending_when(Until condition) {
    until = std::move(condition);
    return *this;
  }
};

/// Go to `target` with the gripper at `grip`.
inline Phase move(Target target, double grip) {
  Phase phase;
  phase.target = std::move(target);
  phase.grip = grip;
  return phase;
}

/// Stay where the phase began for `steps` steps, e.g. while the fingers close.
inline Phase hold(int steps, double grip) {
  Phase phase = move([](const MujocoEnv&, const Vec3& start) { return start; }, grip);
  phase.tolerance = 0.0;
  phase.min_steps = steps;
  phase.max_steps = steps;
  return phase;
}

/// Target helpers: the phase's start moved by `offset`; straight up or down to height `z`; the task's
/// object point moved by `offset`; the object's (x, y) at height `z`.
inline Target from_start(const Vec3& offset) {
  return [offset](const MujocoEnv&, const Vec3& start) { return start + offset; };
}
inline Target to_height(double z) {
  return [z](const MujocoEnv&, const Vec3& start) { return Vec3{start.x, start.y, z}; };
}
inline Target near_object(const Vec3& offset) {
  return [offset](const MujocoEnv& env, const Vec3&) { return env.object_pos() + offset; };
}
inline Target over_object(double z) {
  return [z](const MujocoEnv& env, const Vec3&) { return Vec3{env.object_pos().x, env.object_pos().y, z}; };
}

/// `a` followed by `b`.
inline std::vector<Phase> then(std::vector<Phase> a, const std::vector<Phase>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

/// Runs its phases in order; the last one is held until the episode ends.
class ScriptedPolicy final : public Policy {
 public:
  /// `noise_std` is the σ of Gaussian noise added to each xyz action component.
  ScriptedPolicy(std::vector<Phase> phases, Rng rng, double noise_std);
  Action act(const MujocoEnv& env) override;

 private:
  std::vector<Phase> phases_;
  Rng rng_;
  double noise_std_;
  size_t current_ = 0;
  int steps_in_phase_ = 0;
  Vec3 phase_start_;
};

}  // namespace rarm::sim::detail
