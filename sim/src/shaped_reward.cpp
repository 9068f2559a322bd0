// SPDX-License-Identifier: Apache-2.0
// Written from the definitions of Meta-World's SawyerDrawerOpenEnvV2 and SawyerButtonPressWallEnvV2
// compute_reward (MIT); the constants are Meta-World's.
#include "rarm/sim/shaped_reward.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rarm::sim {

double long_tail_tolerance(double x, double lower, double upper, double margin) {
  if (x >= lower && x <= upper) return 1.0;
  if (margin <= 0.0) return 0.0;
  const double distance = (x < lower ? lower - x : x - upper) / margin;
  const double scale = std::sqrt(1.0 / 0.1 - 1.0);  // value 0.1 at one margin
  return 1.0 / (distance * distance * scale * scale + 1.0);
}

double hamacher_product(double a, double b) {
  const double denominator = a + b - a * b;
  return denominator > 0.0 ? a * b / denominator : 0.0;
}

ShapedReward::ShapedReward(const MujocoEnv& env) : task_(env.task_id()) {
  if (task_ == TaskId::kButtonPressWall) {
    button_start_site_ = require_id(env.model(), mjOBJ_SITE, "buttonStart");
  } else if (task_ != TaskId::kDrawerOpen) {
    throw std::invalid_argument("the shaped reward is ported for drawer-open and button-press-wall only, not " +
                                std::string(task_name(task_)));
  }
}

void ShapedReward::reset(const MujocoEnv& env) {
  initial_tcp_ = env.tcp_center();
  if (task_ == TaskId::kButtonPressWall) {
    const Vec3 start = vec3_at(env.data().site_xpos + 3 * button_start_site_);
    button_travel_to_target_ = std::abs(env.target_pos().y - start.y);
  }
}

double ShapedReward::operator()(const MujocoEnv& env) const {
  return task_ == TaskId::kDrawerOpen ? drawer_open(env) : button_press_wall(env);
}

double ShapedReward::drawer_open(const MujocoEnv& env) const {
  constexpr double kMaxDistance = 0.2;  // the handle's way from closed to the goal
  const Vec3 handle = env.object_pos();
  const Vec3 target = env.target_pos();
  const double opening = long_tail_tolerance(norm(handle - target), 0.0, 0.02, kMaxDistance);
  // The xy error weighs three times the z error, so that the hand may rise above the handle to hook it.
  auto scaled = [](const Vec3& v) { return Vec3{3.0 * v.x, 3.0 * v.y, v.z}; };
  const Vec3 handle_closed = target + Vec3{0.0, kMaxDistance, 0.0};
  const double caging = long_tail_tolerance(norm(scaled(handle - env.tcp_center())), 0.0, 0.01,
                                            norm(scaled(handle_closed - initial_tcp_)));
  return 5.0 * (caging + opening);
}

double ShapedReward::button_press_wall(const MujocoEnv& env) const {
  const Vec3 button = env.object_pos();
  const double tcp_to_button = norm(button - env.tcp_center());
  const double near_button = long_tail_tolerance(tcp_to_button, 0.0, 0.01, norm(button - initial_tcp_));
  const double pressed =
      long_tail_tolerance(std::abs(env.target_pos().y - button.y), 0.0, 0.005, button_travel_to_target_);
  if (tcp_to_button > 0.07) {
    const double gripper_closed = (1.0 - env.gripper_opening()) / 2.0;
    return 2.0 * hamacher_product(gripper_closed, near_button);
  }
  return 2.0 + 2.0 * (1.0 + env.gripper_opening()) + 4.0 * pressed * pressed;
}

}  // namespace rarm::sim
