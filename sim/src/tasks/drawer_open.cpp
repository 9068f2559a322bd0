// SPDX-License-Identifier: Apache-2.0
// drawer-open: pull the drawer (a 0.16 m slide joint) open by its handle.
#include "rarm/sim/mujoco_support.h"
#include "tasks/task_util.h"

namespace rarm::sim::detail {
namespace {

class DrawerOpen final : public Task {
 public:
  explicit DrawerOpen(const mjModel& model)
      : drawer_(require_id(model, mjOBJ_BODY, "drawer")),
        drawer_link_(require_id(model, mjOBJ_BODY, "drawer_link")),
        goal_site_(require_id(model, mjOBJ_SITE, "goal")),
        slide_qpos_(model.jnt_qposadr[require_id(model, mjOBJ_JOINT, "goal_slidey")]),
        slide_travel_(-model.jnt_range[2 * require_id(model, mjOBJ_JOINT, "goal_slidey")]) {}

  Vec3 hand_init_pos() const override { return {0.0, 0.6, 0.2}; }

  void reset(mjModel& model, mjData& data, Rng& rng) override {
    const Vec3 drawer_pos = draw_in_box(rng, {-0.1, 0.9, 0.0}, {0.1, 0.9, 0.0});
    set_body_pos(model, drawer_, drawer_pos);
    // The handle starts 0.16 m in front of the drawer body; the goal is 0.2 m further out, at its height.
    target_ = drawer_pos + Vec3{0.0, -0.16 - 0.2, 0.09};
    set_site_pos(model, goal_site_, target_);
    mj_forward(&model, &data);
    initial_object_ = object_pos(data);
  }

  Vec3 object_pos(const mjData& data) const override { return body_pos(data, drawer_link_) + Vec3{0.0, -0.16, 0.0}; }
  Vec3 initial_object_pos() const override { return initial_object_; }
  Vec3 target_pos() const override { return target_; }
  bool success(const mjData& data) const override { return norm(object_pos(data) - target_) <= 0.03; }

  // How far the drawer is open, as a fraction of the slide's travel (the slide moves towards −y).
  double progress(const mjData& data) const override { return clamp01(-data.qpos[slide_qpos_] / slide_travel_); }

 private:
  int drawer_;
  int drawer_link_;
  int goal_site_;
  int slide_qpos_;
  double slide_travel_;
  Vec3 target_;
  Vec3 initial_object_;
};

}  // namespace

std::unique_ptr<Task> make_drawer_open(const mjModel& model) { return std::make_unique<DrawerOpen>(model); }

}  // namespace rarm::sim::detail
