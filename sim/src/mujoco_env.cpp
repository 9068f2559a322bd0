// SPDX-License-Identifier: Apache-2.0
#include "rarm/sim/mujoco_env.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rarm::sim {
namespace {

// Meta-World v2's weld in the 11-value eq_data layout of MuJoCo 2.2.2: anchor 0, relative pose identity,
// torquescale 1. (v3's [.., −1,0,0,0, 5] was tuned for MuJoCo ≥ 3 and breaks on older versions.)
constexpr double kV2Weld[11] = {0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1};
// The hand points down: Meta-World's fixed mocap_quat [1, 0, 1, 0] (MuJoCo normalises it).
constexpr double kHandQuat[4] = {1, 0, 1, 0};

int checked_steps(int max_steps) {
  if (max_steps < 1) throw std::invalid_argument("max_steps must be >= 1, got " + std::to_string(max_steps));
  return max_steps;
}

void set_v2_welds(mjModel& model) {
  static_assert(mjNEQDATA == 11, "the weld layout below is MuJoCo 2.2.2's");
  for (int i = 0; i < model.neq; ++i)
    if (model.eq_type[i] == mjEQ_WELD) std::copy(kV2Weld, kV2Weld + 11, model.eq_data + i * mjNEQDATA);
}

}  // namespace

MujocoEnv::MujocoEnv(const std::filesystem::path& assets_dir, TaskId task, int max_steps)
    : task_id_(task), max_steps_(checked_steps(max_steps)), model_(load_model(assets_dir / scene_xml(task))) {
  if (model_->nmocap != 1 || model_->nu != 2)
    throw MujocoError("not a Meta-World Sawyer scene (want 1 mocap body and 2 actuators): " +
                      (assets_dir / scene_xml(task)).string());
  set_v2_welds(*model_);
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

void MujocoEnv::set_mocap(const Vec3& pos) {
  data_->mocap_pos[0] = pos.x;
  data_->mocap_pos[1] = pos.y;
  data_->mocap_pos[2] = pos.z;
  std::copy(kHandQuat, kHandQuat + 4, data_->mocap_quat);
}

void MujocoEnv::simulate(double gripper) {
  data_->ctrl[0] = gripper;
  data_->ctrl[1] = -gripper;
  for (int i = 0; i < kFrameSkip; ++i) mj_step(model_.get(), data_.get());
  // mj_step leaves positions of the state before its last integration; bring them up to date.
  mj_forward(model_.get(), data_.get());
}

bool MujocoEnv::saw_bad_numbers() const {
  return data_->warning[mjWARN_BADQPOS].number > 0 || data_->warning[mjWARN_BADQVEL].number > 0 ||
         data_->warning[mjWARN_BADQACC].number > 0;
}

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
