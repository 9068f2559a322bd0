// SPDX-License-Identifier: Apache-2.0
// soccer: push the ball into the goal.
#include "rarm/sim/mujoco_support.h"
#include "tasks/task_util.h"

namespace rarm::sim::detail {
namespace {

class Soccer final : public ObjectToGoalTask {
 public:
  explicit Soccer(const mjModel& model)
      : ObjectToGoalTask(require_id(model, mjOBJ_BODY, "soccer_ball"), /*radius=*/0.07),
        ball_joint_(free_joint_of(model, object_body())),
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
    record_start(data);
  }

 private:
  int ball_joint_;
  int goal_;
  int goal_site_;
};

}  // namespace

std::unique_ptr<Task> make_soccer(const mjModel& model) { return std::make_unique<Soccer>(model); }

}  // namespace rarm::sim::detail
