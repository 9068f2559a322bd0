// SPDX-License-Identifier: Apache-2.0
#include "rarm/sim/mujoco_env.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "sawyer_control.h"

namespace rarm::sim {
namespace {

int checked_steps(int max_steps) {
  if (max_steps < 1) throw std::invalid_argument("max_steps must be >= 1, got " + std::to_string(max_steps));
  return max_steps;
}

}  // namespace

MujocoEnv::MujocoEnv(const std::filesystem::path& assets_dir, TaskId task, int max_steps)
    : task_id_(task), max_steps_(checked_steps(max_steps)), model_(load_model(assets_dir / scene_xml(task))) {
  detail::prepare_sawyer_scene(*model_, assets_dir / scene_xml(task));
  data_ = make_data(*model_);
  task_ = make_task(task, *model_);
  hand_body_ = require_id(*model_, mjOBJ_BODY, "hand");
  right_finger_body_ = require_id(*model_, mjOBJ_BODY, "rightclaw");
  left_finger_body_ = require_id(*model_, mjOBJ_BODY, "leftclaw");
  right_tip_site_ = require_id(*model_, mjOBJ_SITE, "rightEndEffector");
  left_tip_site_ = require_id(*model_, mjOBJ_SITE, "leftEndEffector");
}

void MujocoEnv::reset(std::uint64_t seed) {
  mj_resetData(model_.get(), data_.get());
  for (int i = 0; i < kResetHandSteps; ++i) {
    set_mocap(task_->hand_init_pos());
    simulate(-1.0);
  }
  Rng rng(seed);
  task_->reset(*model_, *data_, rng);
  steps_ = 0;
  was_reset_ = true;
  unstable_ = saw_bad_numbers();
}

StepResult MujocoEnv::step(const Action& action) {
  if (!was_reset_) throw std::logic_error("MujocoEnv::step before reset");
  if (steps_ >= max_steps_)
    throw std::logic_error("MujocoEnv::step past the episode's " + std::to_string(max_steps_) + " steps; reset first");
  for (double a : action)
    if (!std::isfinite(a)) throw std::invalid_argument("MujocoEnv::step: non-finite action");

  const Vec3 delta = kActionScale * Vec3{std::clamp(action[0], -1.0, 1.0), std::clamp(action[1], -1.0, 1.0),
                                         std::clamp(action[2], -1.0, 1.0)};
  const Vec3 wanted = mocap_pos() + delta;
  set_mocap({std::clamp(wanted.x, kMocapLow.x, kMocapHigh.x), std::clamp(wanted.y, kMocapLow.y, kMocapHigh.y),
             std::clamp(wanted.z, kMocapLow.z, kMocapHigh.z)});
  simulate(std::clamp(action[3], -1.0, 1.0));
  ++steps_;
  unstable_ = unstable_ || saw_bad_numbers();
  return {success(), progress(), steps_ >= max_steps_, unstable_};
}

void MujocoEnv::set_mocap(const Vec3& pos) { detail::set_mocap_target(*data_, pos); }

void MujocoEnv::simulate(double gripper) { detail::simulate_env_step(*model_, *data_, gripper); }

bool MujocoEnv::saw_bad_numbers() const { return detail::saw_bad_numbers(*data_); }

Vec3 MujocoEnv::hand_pos() const { return vec3_at(data_->xpos + 3 * hand_body_); }

Vec3 MujocoEnv::tcp_center() const {
  return 0.5 * (vec3_at(data_->site_xpos + 3 * right_tip_site_) + vec3_at(data_->site_xpos + 3 * left_tip_site_));
}

Vec3 MujocoEnv::mocap_pos() const { return vec3_at(data_->mocap_pos); }

double MujocoEnv::gripper_opening() const {
  const Vec3 gap = vec3_at(data_->xpos + 3 * right_finger_body_) - vec3_at(data_->xpos + 3 * left_finger_body_);
  return std::clamp(norm(gap) / 0.1, 0.0, 1.0);
}

}  // namespace rarm::sim
