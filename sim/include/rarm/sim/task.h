// SPDX-License-Identifier: Apache-2.0
// The four Meta-World tasks: which scene they load, how a reset randomises them, where their object and
// target are, when they count as solved and how far along they are.
#pragma once

#include <array>
#include <memory>
#include <string_view>

#include <mujoco/mujoco.h>

#include "rarm/sim/rng.h"
#include "rarm/sim/vec3.h"

namespace rarm::sim {

enum class TaskId { kDrawerOpen, kButtonPressWall, kCoffeePull, kSoccer };

inline constexpr std::array<TaskId, 4> kAllTasks = {TaskId::kDrawerOpen, TaskId::kButtonPressWall, TaskId::kCoffeePull,
                                                    TaskId::kSoccer};

/// Meta-World's name without the version suffix: "drawer-open", "button-press-wall", "coffee-pull",
/// "soccer".
std::string_view task_name(TaskId task);
/// The inverse of task_name; throws std::invalid_argument listing the valid names.
TaskId parse_task(std::string_view name);
/// The scene file relative to the assets folder, e.g. "sawyer_xyz/sawyer_drawer.xml".
std::string_view scene_xml(TaskId task);
/// One sentence saying what the task's ground-truth progress measures (for sidecars and docs).
std::string_view progress_definition(TaskId task);

/// One task bound to a compiled scene. "Position of a body" means its frame origin (mjData::xpos), which
/// is what Meta-World's get_body_com returns despite the name.
class Task {
 public:
  virtual ~Task() = default;

  /// Where _reset_hand parks the hand before the task randomises itself.
  virtual Vec3 hand_init_pos() const = 0;
  /// Meta-World's reset_model after _reset_hand: draws the task's random vector from `rng`, moves model
  /// bodies and sites (mjModel body_pos / site_pos, as Meta-World edits model fields) and object joints,
  /// and leaves `data` forward-computed.
  virtual void reset(mjModel& model, mjData& data, Rng& rng) = 0;
  /// Meta-World's obs[4:7], the point its success test measures.
  virtual Vec3 object_pos(const mjData& data) const = 0;
  /// object_pos right after the last reset.
  virtual Vec3 initial_object_pos() const = 0;
  /// The goal of the current episode.
  virtual Vec3 target_pos() const = 0;
  /// Meta-World's info["success"] for the current state.
  virtual bool success(const mjData& data) const = 0;
  /// Ground-truth progress in [0, 1] (definition per task in sim/README.md).
  virtual double progress(const mjData& data) const = 0;
};

/// The task's logic bound to `model`, which must be the task's scene; throws MujocoError when a named
/// body, site or joint is missing.
std::unique_ptr<Task> make_task(TaskId task, const mjModel& model);

}  // namespace rarm::sim
