// SPDX-License-Identifier: Apache-2.0
// Task names, scene files and the factory; the shared helpers of task_util.h.
#include <stdexcept>
#include <string>

#include "rarm/sim/mujoco_support.h"
#include "tasks/task_util.h"

namespace rarm::sim {

std::string_view task_name(TaskId task) {
  switch (task) {
    case TaskId::kDrawerOpen: return "drawer-open";
    case TaskId::kButtonPressWall: return "button-press-wall";
    case TaskId::kCoffeePull: return "coffee-pull";
    case TaskId::kSoccer: return "soccer";
  }
  throw std::invalid_argument("unknown TaskId");
}

TaskId parse_task(std::string_view name) {
  std::string valid;
  for (TaskId task : kAllTasks) {
    if (task_name(task) == name) return task;
    valid += (valid.empty() ? "" : ", ") + std::string(task_name(task));
  }
  throw std::invalid_argument("unknown task '" + std::string(name) + "' (tasks: " + valid + ")");
}

std::string_view scene_xml(TaskId task) {
  switch (task) {
    case TaskId::kDrawerOpen: return "sawyer_xyz/sawyer_drawer.xml";
    case TaskId::kButtonPressWall: return "sawyer_xyz/sawyer_button_press_wall.xml";
    case TaskId::kCoffeePull: return "sawyer_xyz/sawyer_coffee.xml";
    case TaskId::kSoccer: return "sawyer_xyz/sawyer_soccer.xml";
  }
  throw std::invalid_argument("unknown TaskId");
}

std::string_view progress_definition(TaskId task) {
  switch (task) {
    case TaskId::kDrawerOpen: return "drawer opening (slide joint) divided by its 0.16 m travel, clipped to [0, 1]";
    case TaskId::kButtonPressWall: return "button press depth divided by its 0.06 m travel, clipped to [0, 1]";
    case TaskId::kCoffeePull: return "1 - (mug-to-goal distance) / (that distance at reset), clipped to [0, 1]";
    case TaskId::kSoccer: return "1 - (ball-to-goal distance) / (that distance at reset), clipped to [0, 1]";
  }
  throw std::invalid_argument("unknown TaskId");
}

std::unique_ptr<Task> make_task(TaskId task, const mjModel& model) {
  switch (task) {
    case TaskId::kDrawerOpen: return detail::make_drawer_open(model);
    case TaskId::kButtonPressWall: return detail::make_button_press_wall(model);
    case TaskId::kCoffeePull: return detail::make_coffee_pull(model);
    case TaskId::kSoccer: return detail::make_soccer(model);
  }
  throw std::invalid_argument("unknown TaskId");
}

namespace detail {

int free_joint_of(const mjModel& model, int body) {
  for (int j = model.body_jntadr[body]; j < model.body_jntadr[body] + model.body_jntnum[body]; ++j)
    if (model.jnt_type[j] == mjJNT_FREE) return j;
  throw MujocoError("MuJoCo body '" + std::string(mj_id2name(&model, mjOBJ_BODY, body)) + "' has no free joint");
}

void place_free_body(const mjModel& model, mjData& data, int joint, const Vec3& pos) {
  double* qpos = data.qpos + model.jnt_qposadr[joint];
  const double pose[7] = {pos.x, pos.y, pos.z, 1.0, 0.0, 0.0, 0.0};
  std::copy(pose, pose + 7, qpos);
  double* qvel = data.qvel + model.jnt_dofadr[joint];
  std::fill(qvel, qvel + 6, 0.0);
}

}  // namespace detail
}  // namespace rarm::sim
