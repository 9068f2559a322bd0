// SPDX-License-Identifier: Apache-2.0
// drawer-open scripts. The open fingers straddle the handle bar (they part along y), so the rear finger
// hooks behind the bar and pulls the drawer towards the robot (−y); the front finger pushes it shut.
#include "policies/policy_defs.h"

namespace rarm::sim::detail {
namespace {

constexpr double kOpen = -1.0;
constexpr double kBar = 0.01;          // the U-handle's bar is this far behind the handle point (+y)
constexpr double kFrontFinger = 0.05;  // the open front finger is this far in front of the TCP (−y)

// Hover `hover` above the bar, then lower the fingertips to `depth` below its axis.
std::vector<Phase> reach_handle(double hover, double depth) {
  return {
      move(near_object({0.0, kBar, hover}), kOpen).within(0.015),
      move(near_object({0.0, kBar, -depth}), kOpen),
  };
}

// Pull until the handle point would be 2 cm past the goal (in y): the drawer stops a little short of
// that, held against its end stop.
Phase pull_open() {
  auto past_goal = [](const MujocoEnv& env, const Vec3& start) {
    return Vec3{start.x, env.target_pos().y + kBar - 0.02, start.z};
  };
  return move(past_goal, kOpen).within(0.005).at_most(60).at_speed(0.8);
}

// Push with the front finger until the bar would be 2 cm past where it started: the drawer shuts on its
// stop.
Phase push_shut() {
  auto shut = [](const MujocoEnv& env, const Vec3& start) {
    return Vec3{start.x, env.initial_object_pos().y + kBar + kFrontFinger + 0.02, start.z};
  };
  return move(shut, kOpen).within(0.005).at_most(100).at_speed(0.8);
}

}  // namespace

std::vector<PolicyDef> drawer_open_policies() {
  return {
      {{"success", FailureMode::kNone, "hook the handle bar with the open fingers and pull the drawer fully open"},
       [](Rng& rng) { return then(reach_handle(rng.uniform(0.08, 0.12), rng.uniform(0.015, 0.025)), {pull_open()}); }},
      {{"miss_high", FailureMode::kMissedGrasp,
        "stop the descent 6-8 cm above the handle and pull: the fingers sweep over the bar"},
       [](Rng& rng) { return then(reach_handle(0.1, -rng.uniform(0.06, 0.08)), {pull_open()}); }},
      {{"stall_half", FailureMode::kStall, "hook the handle, pull the drawer 35-60 % open and freeze there"},
       [](Rng& rng) {
         const double opened = rng.uniform(0.35, 0.6) * 0.16;
         return then(reach_handle(0.1, 0.02),
                     {move(from_start({0.0, -opened, 0.0}), kOpen).within(0.003).at_most(200).at_speed(0.5)});
       }},
      {{"push_closed", FailureMode::kWrongWay,
        "hook the handle and push towards the cabinet: the drawer is already shut and does not move"},
       [](Rng& rng) {
         const double push = rng.uniform(0.05, 0.08);
         return then(reach_handle(0.1, 0.02),
                     {move(from_start({0.0, push, 0.0}), kOpen).within(0.005).at_most(60).at_speed(0.6)});
       }},
      {{"open_then_close", FailureMode::kUndo, "open the drawer fully, then push it shut again"},
       [](Rng& rng) {
         const int dwell = static_cast<int>(rng.uniform(5, 15));
         return then(reach_handle(0.1, 0.02), {pull_open(), hold(dwell, kOpen), push_shut()});
       }},
  };
}

}  // namespace rarm::sim::detail
