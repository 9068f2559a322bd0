// SPDX-License-Identifier: Apache-2.0
// coffee-pull: pull the mug from under the coffee machine's spout to a goal spot on the table.
#include "rarm/sim/mujoco_support.h"
#include "tasks/task_util.h"

namespace rarm::sim::detail {
namespace {

class CoffeePull final : public ObjectToGoalTask {
 public:
  explicit CoffeePull(const mjModel& model)
      : ObjectToGoalTask(require_id(model, mjOBJ_BODY, "obj"), /*radius=*/0.07),
        mug_joint_(free_joint_of(model, object_body())),
        machine_(require_id(model, mjOBJ_BODY, "coffee_machine")),
        goal_site_(require_id(model, mjOBJ_SITE, "mug_goal")) {}

  Vec3 hand_init_pos() const override { return {0.0, 0.4, 0.2}; }

  void reset(mjModel& model, mjData& data, Rng& rng) override {
    Vec3 mug;
    do {  // Meta-World redraws until the mug starts at least 0.15 m (in x, y) from its goal.
      mug = draw_in_box(rng, {-0.05, 0.7, -0.001}, {0.05, 0.75, 0.001});
      target_ = draw_in_box(rng, {-0.1, 0.55, -0.001}, {0.1, 0.65, 0.001});
    } while (norm_xy(mug - target_) < 0.15);
    place_free_body(model, data, mug_joint_, mug);
    set_body_pos(model, machine_, mug + Vec3{0.0, 0.22, 0.0});  // the mug starts under the spout
    set_site_pos(model, goal_site_, target_);
    mj_forward(&model, &data);
    record_start(data);
  }

 private:
  int mug_joint_;
  int machine_;
  int goal_site_;
};

}  // namespace

std::unique_ptr<Task> make_coffee_pull(const mjModel& model) { return std::make_unique<CoffeePull>(model); }

}  // namespace rarm::sim::detail
