// SPDX-License-Identifier: Apache-2.0
// Small helpers shared by the task implementations (internal).
#pragma once

#include <algorithm>
#include <memory>

#include <mujoco/mujoco.h>

#include "rarm/sim/rng.h"
#include "rarm/sim/task.h"
#include "rarm/sim/vec3.h"

namespace rarm::sim::detail {

/// One draw of Meta-World's _get_state_rand_vec over the box [lo, hi], coordinate by coordinate.
inline Vec3 draw_in_box(Rng& rng, const Vec3& lo, const Vec3& hi) {
  const double x = rng.uniform(lo.x, hi.x);
  const double y = rng.uniform(lo.y, hi.y);
  const double z = rng.uniform(lo.z, hi.z);
  return {x, y, z};
}

inline Vec3 body_pos(const mjData& data, int body) { return vec3_at(data.xpos + 3 * body); }

inline void set_body_pos(mjModel& model, int body, const Vec3& p) {
  double* dst = model.body_pos + 3 * body;
  dst[0] = p.x;
  dst[1] = p.y;
  dst[2] = p.z;
}

/// For sites on the world body, site_pos is the world position.
inline void set_site_pos(mjModel& model, int site, const Vec3& p) {
  double* dst = model.site_pos + 3 * site;
  dst[0] = p.x;
  dst[1] = p.y;
  dst[2] = p.z;
}

/// The free joint that makes `body` a loose object; throws MujocoError if it has none.
int free_joint_of(const mjModel& model, int body);

/// Teleports the free body of `joint` to `pos`, upright and at rest (Meta-World's _set_obj_xyz).
void place_free_body(const mjModel& model, mjData& data, int joint, const Vec3& pos);

inline double clamp01(double v) { return std::clamp(v, 0.0, 1.0); }

/// A task whose success is a loose object ending within `radius` of a goal point (coffee-pull, soccer).
/// Progress is 1 − (object-to-goal distance) / (that distance at reset).
class ObjectToGoalTask : public Task {
 public:
  ObjectToGoalTask(int object_body, double radius) : object_(object_body), radius_(radius) {}

  Vec3 object_pos(const mjData& data) const override { return body_pos(data, object_); }
  Vec3 initial_object_pos() const override { return initial_object_; }
  Vec3 target_pos() const override { return target_; }
  bool success(const mjData& data) const override { return norm(object_pos(data) - target_) <= radius_; }
  double progress(const mjData& data) const override {
    return clamp01(1.0 - norm(object_pos(data) - target_) / initial_distance_);
  }

 protected:
  /// Called by reset() once the object and `target_` are placed and the state is forwarded.
  int object_body() const { return object_; }
  void record_start(const mjData& data) {
    initial_distance_ = norm(object_pos(data) - target_);
    initial_object_ = object_pos(data);
  }

  Vec3 target_;

 private:
  int object_;
  double radius_;
  Vec3 initial_object_;
  double initial_distance_ = 1.0;
};

std::unique_ptr<Task> make_drawer_open(const mjModel& model);
std::unique_ptr<Task> make_button_press_wall(const mjModel& model);
std::unique_ptr<Task> make_coffee_pull(const mjModel& model);
std::unique_ptr<Task> make_soccer(const mjModel& model);

}  // namespace rarm::sim::detail
