// SPDX-License-Identifier: Apache-2.0
// The default reference demonstration: the task's scripted success policy, filmed the way the rollouts are.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <rarm/sim/renderer.h>
#include <rarm/sim/task.h>

namespace rarm::drqv2 {

/// Seed of the default demonstration; training and evaluation episodes never use it.
inline constexpr uint64_t kDemonstrationSeed = 900;

/// One frame after the reset and one after every `action_repeat` env steps, so that the demonstration runs at
/// the agent's frame rate, rendered with `render`. Throws std::runtime_error if the scripted episode fails.
std::vector<sim::RgbFrame> render_demonstration(const std::filesystem::path& assets, sim::TaskId task,
                                                int episode_env_steps, int action_repeat,
                                                const sim::RenderOptions& render, uint64_t seed);

/// Writes frames as an mp4 (OpenCV's mp4v) at `fps`; throws std::runtime_error naming the path.
void write_video(const std::string& path, const std::vector<sim::RgbFrame>& frames, double fps);

}  // namespace rarm::drqv2
