// SPDX-License-Identifier: Apache-2.0
// coffee-pull scripts: come in low from the front (higher up, the hand hits the machine), grasp the mug
// (the fingers part along y, around the cup), lift it a little, carry it, set it down and let go.
#include <functional>

#include "policies/policy_defs.h"

namespace rarm::sim::detail {
namespace {

constexpr double kGraspZ = 0.03;  // TCP height that closes the fingers around the cup's middle
constexpr double kLift = 0.02;    // carried this much higher, the mug clears the table
constexpr double kHoverZ = 0.09;  // open fingertips just over the rim (0.068)
constexpr double kOpen = -1.0;
constexpr double kClosed = 1.0;

// In front of the mug, over it, down to `grasp_z`, close, lift.
std::vector<Phase> grasp(double grasp_z) {
  return {
      move(near_object({0.0, -0.08, kHoverZ}), kOpen).within(0.015),
      move(near_object({0.0, 0.0, kHoverZ}), kOpen),
      move(over_object(grasp_z), kOpen).within(0.008),
      hold(15, kClosed),
      move(from_start({0.0, 0.0, kLift}), kClosed).at_most(25),
  };
}

// Carry at the current height to (x, y) = where(env).
Phase carry_to(std::function<Vec3(const MujocoEnv&)> where) {
  auto there = [where](const MujocoEnv& env, const Vec3& start) {
    const Vec3 p = where(env);
    return Vec3{p.x, p.y, start.z};
  };
  return move(there, kClosed).at_speed(0.7);
}

// Lower the mug, let go, rise.
std::vector<Phase> set_down() {
  return {move(to_height(kGraspZ), kClosed).at_most(25), hold(10, kOpen), move(from_start({0.0, 0.0, 0.1}), kOpen)};
}

Vec3 goal(const MujocoEnv& env) { return env.target_pos(); }

}  // namespace

std::vector<PolicyDef> coffee_pull_policies() {
  return {
      {{"success", FailureMode::kNone, "grasp the mug, carry it to the goal spot, set it down and let go"},
       [](Rng& rng) { return then(grasp(kGraspZ + rng.uniform(-0.005, 0.005)), then({carry_to(goal)}, set_down())); }},
      {{"grasp_high", FailureMode::kMissedGrasp,
        "close the gripper 2 cm above the rim and make the carrying motion with nothing in hand"},
       [](Rng& rng) { return then(grasp(rng.uniform(0.085, 0.095)), then({carry_to(goal)}, set_down())); }},
      {{"stall_early", FailureMode::kStall,
        "grasp the mug, carry it 20-35 % of the way to the goal and freeze there, holding it"},
       [](Rng& rng) {
         const double fraction = rng.uniform(0.2, 0.35);
         auto part_way = [fraction](const MujocoEnv& env, const Vec3& start) {
           const Vec3 to_goal = goal(env) - start;
           return start + Vec3{fraction * to_goal.x, fraction * to_goal.y, 0.0};
         };
         return then(grasp(kGraspZ), {move(part_way, kClosed).within(0.005).at_most(200).at_speed(0.5)});
       }},
      {{"push_into_machine", FailureMode::kWrongWay,
        "grasp the mug and shove it back into the coffee machine instead of pulling it out"},
       [](Rng& rng) {
         const double shove = rng.uniform(0.12, 0.16);
         return then(grasp(kGraspZ),
                     {move(from_start({0.0, shove, 0.0}), kClosed).within(0.005).at_most(200).at_speed(0.5)});
       }},
      {{"drag_off_course", FailureMode::kOffCourse, "grasp the mug and set it down 14-18 cm to the side of the goal"},
       [](Rng& rng) {
         const double off = rng.uniform(0.14, 0.18);
         auto beside_goal = [off](const MujocoEnv& env) {
           const double side = goal(env).x > 0.0 ? -1.0 : 1.0;  // towards the table's middle
           return goal(env) + Vec3{side * off, 0.0, 0.0};
         };
         return then(grasp(kGraspZ), then({carry_to(beside_goal)}, set_down()));
       }},
      {{"pull_and_return", FailureMode::kUndo,
        "carry the mug to the goal, hold it there, then carry it back under the spout"},
       [](Rng& rng) {
         const int dwell = static_cast<int>(rng.uniform(5, 15));
         auto under_spout = [](const MujocoEnv& env) { return env.initial_object_pos(); };
         return then(grasp(kGraspZ), {carry_to(goal), hold(dwell, kClosed), carry_to(under_spout)});
       }},
  };
}

}  // namespace rarm::sim::detail
