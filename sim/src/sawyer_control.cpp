// SPDX-License-Identifier: Apache-2.0
#include "sawyer_control.h"

#include <algorithm>

#include "rarm/sim/mujoco_env.h"
#include "rarm/sim/mujoco_support.h"

namespace rarm::sim::detail {
namespace {

// Meta-World v2's weld in the 11-value eq_data layout of MuJoCo 2.2.2: anchor 0, relative pose identity,
// torquescale 1. (v3's [.., −1,0,0,0, 5] was tuned for MuJoCo ≥ 3 and breaks on older versions.)
constexpr double kV2Weld[11] = {0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1};
// The hand points down: Meta-World's fixed mocap_quat [1, 0, 1, 0] (MuJoCo normalises it).
constexpr double kHandQuat[4] = {1, 0, 1, 0};

}  // namespace

void prepare_sawyer_scene(mjModel& model, const std::filesystem::path& xml) {
  if (model.nmocap != 1 || model.nu != 2)
    throw MujocoError("not a Meta-World Sawyer scene (want 1 mocap body and 2 actuators): " + xml.string());
  static_assert(mjNEQDATA == 11, "the weld layout below is MuJoCo 2.2.2's");
  for (int i = 0; i < model.neq; ++i)
    if (model.eq_type[i] == mjEQ_WELD) std::copy(kV2Weld, kV2Weld + 11, model.eq_data + i * mjNEQDATA);
}

void set_mocap_target(mjData& data, const Vec3& pos) {
  data.mocap_pos[0] = pos.x;
  data.mocap_pos[1] = pos.y;
  data.mocap_pos[2] = pos.z;
  std::copy(kHandQuat, kHandQuat + 4, data.mocap_quat);
}

void simulate_env_step(const mjModel& model, mjData& data, double gripper) {
  data.ctrl[0] = gripper;
  data.ctrl[1] = -gripper;
  for (int i = 0; i < kFrameSkip; ++i) mj_step(&model, &data);
  // mj_step leaves positions of the state before its last integration; bring them up to date.
  mj_forward(&model, &data);
}

bool saw_bad_numbers(const mjData& data) {
  return data.warning[mjWARN_BADQPOS].number > 0 || data.warning[mjWARN_BADQVEL].number > 0 ||
         data.warning[mjWARN_BADQACC].number > 0;
}

}  // namespace rarm::sim::detail
