// SPDX-License-Identifier: Apache-2.0
// coffee-pull: pull the mug from under the coffee machine's spout to a goal spot on the table.
#include "rarm/sim/mujoco_support.h"
#include "tasks/task_util.h"

namespace rarm::sim::detail {
namespace {

class CoffeePull final : public Task {
 public:
  explicit CoffeePull(const mjModel& model)
      : mug_(require_id(model, mjOBJ_BODY, "obj")),
        mug_joint_(free_joint_of(model, mug_)),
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
    initial_distance_ = norm(object_pos(data) - target_);
    initial_object_ = object_pos(data);
  }

  Vec3 object_pos(const mjData& data) const override { return body_pos(data, mug_); }
  Vec3 initial_object_pos() const override { return initial_object_; }
  Vec3 target_pos() const override { return target_; }
  bool success(const mjData& data) const override { return norm(object_pos(data) - target_) <= 0.07; }

  // 1 − (mug-to-goal distance) / (that distance at reset).
  double progress(const mjData& data) const override {
    return clamp01(1.0 - norm(object_pos(data) - target_) / initial_distance_);
  }

 private:
  int mug_;
  int mug_joint_;
  int machine_;
  int goal_site_;
  Vec3 target_;
  Vec3 initial_object_;
  double initial_distance_ = 1.0;
};

}  // namespace

std::unique_ptr<Task> make_coffee_pull(const mjModel& model) { return std::make_unique<CoffeePull>(model); }

}  // namespace rarm::sim::detail
