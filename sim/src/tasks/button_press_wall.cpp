// SPDX-License-Identifier: Apache-2.0
// button-press-wall: press the button of a box that stands behind a low wall.
#include <cmath>

#include "rarm/sim/mujoco_support.h"
#include "tasks/task_util.h"

namespace rarm::sim::detail {
namespace {

class ButtonPressWall final : public Task {
 public:
  explicit ButtonPressWall(const mjModel& model)
      : box_(require_id(model, mjOBJ_BODY, "box")),
        button_(require_id(model, mjOBJ_BODY, "button")),
        hole_site_(require_id(model, mjOBJ_SITE, "hole")),
        button_joint_(require_id(model, mjOBJ_JOINT, "btnbox_joint")),
        button_qpos_(model.jnt_qposadr[button_joint_]),
        button_dof_(model.jnt_dofadr[button_joint_]),
        button_travel_(-model.jnt_range[2 * button_joint_]) {}

  Vec3 hand_init_pos() const override { return {0.0, 0.4, 0.2}; }

  void reset(mjModel& model, mjData& data, Rng& rng) override {
    set_body_pos(model, box_, draw_in_box(rng, {-0.05, 0.85, 0.1149}, {0.05, 0.9, 0.1151}));
    data.qpos[button_qpos_] = 0.0;
    data.qvel[button_dof_] = 0.0;
    mj_forward(&model, &data);
    target_ = vec3_at(data.site_xpos + 3 * hole_site_);
    initial_object_ = object_pos(data);
  }

  // The button's front face: 0.193 m in front of the button body.
  Vec3 object_pos(const mjData& data) const override { return body_pos(data, button_) + Vec3{0.0, -0.193, 0.0}; }
  Vec3 initial_object_pos() const override { return initial_object_; }
  Vec3 target_pos() const override { return target_; }
  bool success(const mjData& data) const override { return std::abs(target_.y - object_pos(data).y) <= 0.03; }

  // Press depth as a fraction of the button's travel (its joint coordinate runs from 0 to −travel).
  double progress(const mjData& data) const override { return clamp01(-data.qpos[button_qpos_] / button_travel_); }

 private:
  int box_;
  int button_;
  int hole_site_;
  int button_joint_;
  int button_qpos_;
  int button_dof_;
  double button_travel_;
  Vec3 target_;
  Vec3 initial_object_;
};

}  // namespace

std::unique_ptr<Task> make_button_press_wall(const mjModel& model) { return std::make_unique<ButtonPressWall>(model); }

}  // namespace rarm::sim::detail
