// SPDX-License-Identifier: Apache-2.0
// How every Meta-World Sawyer scene is driven, shared by the task environment and the play-data
// generator (internal): the hand follows a mocap body through a weld, the two finger actuators get
// [g, −g], and one env step is kFrameSkip physics steps.
#pragma once

#include <filesystem>

#include <mujoco/mujoco.h>

#include "rarm/sim/vec3.h"

namespace rarm::sim::detail {

/// Checks that `model` is a Sawyer scene (one mocap body, two actuators) and sets Meta-World v2's weld
/// parameters. Throws MujocoError naming `xml` otherwise.
void prepare_sawyer_scene(mjModel& model, const std::filesystem::path& xml);

/// Moves the mocap target to `pos` with the hand pointing down.
void set_mocap_target(mjData& data, const Vec3& pos);

/// One env step: finger controls [gripper, −gripper], kFrameSkip mj_steps, then positions brought up to
/// date with mj_forward.
void simulate_env_step(const mjModel& model, mjData& data, double gripper);

/// Whether MuJoCo flagged bad qpos/qvel/qacc since the last mj_resetData.
bool saw_bad_numbers(const mjData& data);

}  // namespace rarm::sim::detail
