// SPDX-License-Identifier: Apache-2.0
// soccer: push the ball into the goal.
#include "rarm/sim/mujoco_support.h"
#include "tasks/task_util.h"

namespace rarm::sim::detail {
namespace {

class Soccer final : public Task {
 public:
  explicit Soccer(const mjModel& model)
      : ball_(require_id(model, mjOBJ_BODY, "soccer_ball")),
        ball_joint_(free_joint_of(model, ball_)),
        goal_(require_id(model, mjOBJ_BODY, "goal_whole")),
        goal_site_(require_id(model, mjOBJ_SITE, "goal")) {}

  Vec3 hand_init_pos() const override { return {0.0, 0.6, 0.2}; }

  void reset(mjModel& model, mjData& data, Rng& rng) override {
    Vec3 ball;
    do {  // Meta-World redraws until the ball starts at least 0.15 m (in x, y) from the goal.
      ball = draw_in_box(rng, {-0.1, 0.6, 0.03}, {0.1, 0.7, 0.03});
      target_ = draw_in_box(rng, {-0.1, 0.8, 0.0}, {0.1, 0.9, 0.0});
    } while (norm_xy(ball - target_) < 0.15);
    set_body_pos(model, goal_, target_);
    set_site_pos(model, goal_site_, target_);
    place_free_body(model, data, ball_joint_, ball);
    mj_forward(&model, &data);
    initial_distance_ = norm(object_pos(data) - target_);
    initial_object_ = object_pos(data);
  }

  Vec3 object_pos(const mjData& data) const override { return body_pos(data, ball_); }
  Vec3 initial_object_pos() const override { return initial_object_; }
  Vec3 target_pos() const override { return target_; }
  bool success(const mjData& data) const override { return norm(object_pos(data) - target_) <= 0.07; }

  // 1 − (ball-to-goal distance) / (that distance at reset).
  double progress(const mjData& data) const override {
    return clamp01(1.0 - norm(object_pos(data) - target_) / initial_distance_);
  }

 private:
  int ball_;
  int ball_joint_;
  int goal_;
  int goal_site_;
  Vec3 target_;
  Vec3 initial_object_;
  double initial_distance_ = 1.0;
};

}  // namespace

std::unique_ptr<Task> make_soccer(const mjModel& model) { return std::make_unique<Soccer>(model); }

}  // namespace rarm::sim::detail
