// SPDX-License-Identifier: Apache-2.0
// One Meta-World task simulated with MuJoCo: Sawyer arm driven through a mocap weld, 4-D actions,
// frame_skip 5, fixed-length episodes, seeded resets.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>

#include <mujoco/mujoco.h>

#include "rarm/sim/mujoco_support.h"
#include "rarm/sim/task.h"
#include "rarm/sim/vec3.h"

namespace rarm::sim {

/// [dx, dy, dz, gripper], each in [−1, 1] (larger values are clipped). dx..dz move the mocap target by
/// up to kActionScale metres per step; gripper +1 closes the fingers, −1 opens them.
using Action = std::array<double, 4>;

inline constexpr int kFrameSkip = 5;                ///< mj_step calls per env step (0.0025 s each)
inline constexpr int kMaxPathLength = 500;          ///< Meta-World's episode length
inline constexpr double kActionScale = 0.01;        ///< metres of mocap motion per unit action
inline constexpr Vec3 kMocapLow{-0.5, 0.40, 0.05};  ///< bounds of the mocap target (= hand_low/high)
inline constexpr Vec3 kMocapHigh{0.5, 1.0, 0.5};
inline constexpr int kResetHandSteps = 50;  ///< _reset_hand: env steps that settle the hand

struct StepResult {
  bool success = false;    ///< the task's success test on the new state (false once unstable)
  double progress = 0.0;   ///< ground-truth progress in [0, 1]
  bool truncated = false;  ///< the episode reached max_steps; reset before stepping again
  bool unstable = false;   ///< MuJoCo reported bad qpos/qvel/qacc in this episode
};

class MujocoEnv {
 public:
  /// Loads `assets_dir`/scene_xml(task), installs the MuJoCo handlers and the v2 mocap weld. Throws
  /// MujocoError if the scene does not compile. Call reset before the first step.
  MujocoEnv(const std::filesystem::path& assets_dir, TaskId task, int max_steps = kMaxPathLength);

  MujocoEnv(const MujocoEnv&) = delete;
  MujocoEnv& operator=(const MujocoEnv&) = delete;

  /// Meta-World's reset: mj_resetData, _reset_hand (kResetHandSteps steps towards the task's
  /// hand_init_pos with the gripper open), then the task's randomisation drawn from `seed`. The same seed
  /// gives the same episode start, bit for bit.
  void reset(std::uint64_t seed);
  /// One env step: move the mocap, set ctrl = [g, −g], run kFrameSkip mj_steps. Throws
  /// std::invalid_argument for a non-finite action and std::logic_error before reset or past max_steps.
  StepResult step(const Action& action);

  TaskId task_id() const { return task_id_; }
  const Task& task() const { return *task_; }
  const mjModel& model() const { return *model_; }
  const mjData& data() const { return *data_; }
  int max_steps() const { return max_steps_; }
  int steps_taken() const { return steps_; }

  Vec3 hand_pos() const;           ///< origin of the "hand" body
  Vec3 tcp_center() const;         ///< mean of the two fingertip sites (Meta-World's tcp_center)
  Vec3 mocap_pos() const;          ///< where the weld pulls the hand
  double gripper_opening() const;  ///< finger distance / 0.1 m, clipped to [0, 1] (obs[3])
  Vec3 object_pos() const { return task_->object_pos(*data_); }
  Vec3 initial_object_pos() const { return task_->initial_object_pos(); }
  Vec3 target_pos() const { return task_->target_pos(); }
  bool success() const { return !unstable_ && task_->success(*data_); }
  double progress() const { return task_->progress(*data_); }

 private:
  void set_mocap(const Vec3& pos);
  void simulate(double gripper);
  bool saw_bad_numbers() const;

  TaskId task_id_;
  int max_steps_;
  ModelPtr model_;
  DataPtr data_;
  std::unique_ptr<Task> task_;
  int hand_body_;
  int right_finger_body_;
  int left_finger_body_;
  int right_tip_site_;
  int left_tip_site_;
  int steps_ = 0;
  bool was_reset_ = false;
  bool unstable_ = false;
};

}  // namespace rarm::sim
