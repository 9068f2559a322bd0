// SPDX-License-Identifier: Apache-2.0
// button-press-wall scripts. The wall (x 0..0.2, y 0.59..0.61, 0.15 high) stands between the hand and
// the button, so the closed gripper climbs over it, drops into the gap in front of the button and pushes
// the button face (+y) with its front finger. Success needs the face 0.0635 m in, a little past the
// button's 0.06 m travel, so a successful press leans on the end stop.
#include <algorithm>

#include "policies/policy_defs.h"

namespace rarm::sim::detail {
namespace {

constexpr double kClearance = 0.22;     // TCP height that clears the wall
constexpr double kBehindWall = 0.635;   // the nearest TCP y that keeps the fingers off the wall
constexpr double kFingerFront = 0.015;  // the closed front finger's face is this far ahead of the TCP
constexpr double kClosed = 1.0;         // closed, the fingers make one flat pusher

// TCP y that puts the front finger `depth` metres past the unpressed button face.
double press_y(const MujocoEnv& env, double depth) { return env.initial_object_pos().y - kFingerFront + depth; }

// Close the fingers, climb, cross the wall, drop in front of the button at `height` above its centre and
// `side` beside it.
std::vector<Phase> approach(double height, double side = 0.0) {
  auto in_front = [side](const MujocoEnv& env, double z) {
    return Vec3{env.object_pos().x + side, std::max(kBehindWall, press_y(env, -0.025)), z};
  };
  auto over_the_wall = [in_front](const MujocoEnv& env, const Vec3&) { return in_front(env, kClearance); };
  auto facing_button = [in_front, height](const MujocoEnv& env, const Vec3&) {
    return in_front(env, env.object_pos().z + height);
  };
  return {
      hold(8, kClosed),
      move(to_height(kClearance), kClosed).within(0.015),
      move(over_the_wall, kClosed).within(0.015),
      move(facing_button, kClosed).within(0.008),
  };
}

// Push the front finger `depth` metres past the unpressed face, at the height the approach reached.
Phase press(double depth) {
  auto pressed = [depth](const MujocoEnv& env, const Vec3& start) {
    return Vec3{start.x, press_y(env, depth), start.z};
  };
  return move(pressed, kClosed).within(0.003).at_most(120).at_speed(0.5);
}

}  // namespace

std::vector<PolicyDef> button_press_wall_policies() {
  return {
      {{"success", FailureMode::kNone, "climb over the wall, drop in front of the button and press it in fully"},
       [](Rng& rng) { return then(approach(rng.uniform(-0.03, -0.015)), {press(0.08)}); }},
      {{"press_above", FailureMode::kMissedGrasp,
        "drop 5-6 cm too high and push the box above the button, which stays out"},
       [](Rng& rng) { return then(approach(rng.uniform(0.05, 0.06)), {press(0.08)}); }},
      {{"press_half", FailureMode::kStall, "press the button 25-50 % of its travel and hold it there"},
       [](Rng& rng) { return then(approach(-0.02), {press(rng.uniform(0.25, 0.5) * 0.06)}); }},
      {{"press_release", FailureMode::kUndo, "press the button fully, then back off and let it spring out"},
       [](Rng& rng) {
         const int dwell = static_cast<int>(rng.uniform(5, 15));
         const Phase back_off = move(from_start({0.0, -0.05, 0.0}), kClosed).within(0.005).at_speed(0.5);
         return then(approach(-0.02), {press(0.08), hold(dwell, kClosed), back_off});
       }},
      {{"press_beside", FailureMode::kOffCourse,
        "drop 6-7 cm beside the button and push the box next to it, missing the button"},
       [](Rng& rng) {
         const double side = rng.uniform(0.06, 0.07) * (rng.uniform() < 0.5 ? -1.0 : 1.0);
         return then(approach(-0.02, side), {press(0.08)});
       }},
  };
}

}  // namespace rarm::sim::detail
