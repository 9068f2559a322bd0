// SPDX-License-Identifier: Apache-2.0
// soccer scripts. The gripper's pushing faces are flat and normal to y (the hand's orientation is fixed),
// so a push sends the ball along ±y whatever the hand's direction, and the ball rolls on until it hits
// something. So the success script picks the ball up, sets it down on the goal's centre line, then
// kicks it straight in (+y), stopping short of the goal frame, which the hand does not fit into.
#include "policies/policy_defs.h"

namespace rarm::sim::detail {
namespace {

constexpr double kBallZ = 0.012;  // TCP height whose fingers close across the ball's equator
constexpr double kLift = 0.03;    // carried this much higher, the ball clears the table
constexpr double kHoverZ = 0.07;  // the fingertips pass over the ball (0.052 high)
constexpr double kKickZ = 0.01;   // the closed fingertips meet the ball below its equator
constexpr double kBallRadius = 0.026;
constexpr double kFingerFront = 0.015;  // the closed front finger's face is this far ahead of the TCP
constexpr double kSetUp = 0.2;          // the ball is set down this far in front of the goal (y)
constexpr double kKickStop = 0.1;       // the kick ends once the ball is this close to the goal (y)
constexpr double kOpen = -1.0;
constexpr double kClosed = 1.0;

// The set-down point in front of the goal, `side` metres off its centre line.
Vec3 set_down_point(const MujocoEnv& env, double side) {
  const Vec3 goal = env.target_pos();
  return {goal.x + side, goal.y - kSetUp, 0.0};
}

// Over the ball, down to `grasp_z`, close, lift.
std::vector<Phase> pick_up(double grasp_z) {
  return {
      move(near_object({0.0, 0.0, kHoverZ}), kOpen),
      move(over_object(grasp_z), kOpen).within(0.006),
      hold(10, kClosed),
      move(from_start({0.0, 0.0, kLift}), kClosed).at_most(25),
  };
}

// Carry at the current height to the set-down point.
Phase carry_to_set_down(double side) {
  auto there = [side](const MujocoEnv& env, const Vec3& start) {
    const Vec3 p = set_down_point(env, side);
    return Vec3{p.x, p.y, start.z};
  };
  return move(there, kClosed).within(0.006);
}

// Let go and rise.
std::vector<Phase> release() { return {hold(8, kOpen), move(to_height(kHoverZ), kOpen)}; }

// Carry the ball to the set-down point `side` metres off the goal's centre line, lower it, let go.
std::vector<Phase> set_down(double side) {
  return then({carry_to_set_down(side), move(to_height(kBallZ), kClosed).at_most(25)}, release());
}

// Behind the ball (−y), `gap` metres clear of the closed front finger, at height z.
Vec3 behind_ball(const MujocoEnv& env, double gap, double z) {
  const Vec3 ball = env.object_pos();
  return {ball.x, ball.y - kBallRadius - kFingerFront - gap, z};
}

// Over the ball's back, drop behind it and push it along +y at `speed` until it is kKickStop from the
// goal, then stop.
std::vector<Phase> kick(double speed) {
  auto over_back = [](const MujocoEnv& env, const Vec3&) { return behind_ball(env, 0.03, kHoverZ); };
  auto behind = [](const MujocoEnv& env, const Vec3&) { return behind_ball(env, 0.03, kKickZ); };
  auto through = [](const MujocoEnv& env, const Vec3&) { return behind_ball(env, -0.03, kKickZ); };
  auto near_goal = [](const MujocoEnv& env) { return env.target_pos().y - env.object_pos().y < kKickStop; };
  return {
      move(over_back, kClosed).within(0.01),
      move(behind, kClosed).within(0.008),
      move(through, kClosed).within(0.0).at_most(100).at_speed(speed).ending_when(near_goal),
      move(from_start({0.0, -0.02, 0.0}), kClosed),
  };
}

}  // namespace

std::vector<PolicyDef> soccer_policies() {
  return {
      {{"success", FailureMode::kNone,
        "pick the ball up, set it down in front of the goal on its centre line and kick it straight in"},
       [](Rng& rng) {
         // A gentle kick: the pads' friction spins a ball kicked harder, and at the goal's back net the
         // spin turns into a roll along the net that ends outside the success radius.
         return then(then(pick_up(kBallZ), set_down(rng.uniform(-0.01, 0.01))), kick(rng.uniform(0.3, 0.4)));
       }},
      {{"grasp_high", FailureMode::kMissedGrasp,
        "close the gripper 5-6 cm too high, carry nothing to the goal and let go over the empty spot"},
       [](Rng& rng) {
         return then(then(pick_up(kBallZ + rng.uniform(0.05, 0.06)), {carry_to_set_down(0.0)}), release());
       }},
      {{"carry_stall", FailureMode::kStall,
        "pick the ball up, carry it 30-50 % of the way to the goal and freeze there, holding it"},
       [](Rng& rng) {
         const double fraction = rng.uniform(0.3, 0.5);
         auto part_way = [fraction](const MujocoEnv& env, const Vec3& start) {
           const Vec3 to = set_down_point(env, 0.0) - start;
           return start + Vec3{fraction * to.x, fraction * to.y, 0.0};
         };
         return then(pick_up(kBallZ), {move(part_way, kClosed).within(0.004).at_most(200).at_speed(0.6)});
       }},
      {{"kick_away", FailureMode::kWrongWay, "get between the ball and the goal and kick the ball towards the robot"},
       [](Rng& rng) {
         const double speed = rng.uniform(0.5, 0.7);
         auto in_front = [](const MujocoEnv& env, double gap, double z) {
           const Vec3 ball = env.object_pos();
           return Vec3{ball.x, ball.y + kBallRadius + kFingerFront + gap, z};
         };
         auto over_front = [in_front](const MujocoEnv& env, const Vec3&) { return in_front(env, 0.03, kHoverZ); };
         auto front = [in_front](const MujocoEnv& env, const Vec3&) { return in_front(env, 0.03, kKickZ); };
         auto through = [in_front](const MujocoEnv& env, const Vec3&) { return in_front(env, -0.03, kKickZ); };
         auto rolled_away = [](const MujocoEnv& env) { return env.initial_object_pos().y - env.object_pos().y > 0.08; };
         return std::vector<Phase>{
             hold(8, kClosed),
             move(over_front, kClosed),
             move(front, kClosed).within(0.008),
             move(through, kClosed).within(0.0).at_most(100).at_speed(speed).ending_when(rolled_away),
             move(from_start({0.0, 0.02, 0.0}), kClosed),
         };
       }},
      {{"kick_wide", FailureMode::kOffCourse,
        "set the ball down 11-14 cm beside the goal's centre line and kick it past the post"},
       [](Rng& rng) {
         const double side = rng.uniform(0.11, 0.14) * (rng.uniform() < 0.5 ? -1.0 : 1.0);
         return then(then(pick_up(kBallZ), set_down(side)), kick(rng.uniform(0.3, 0.4)));
       }},
  };
}

}  // namespace rarm::sim::detail
