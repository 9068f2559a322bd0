// SPDX-License-Identifier: Apache-2.0
// Task-agnostic "play" videos for pretraining a reward model in the benchmark's visual domain without
// its tasks: the Sawyer arm reaches, pushes, grasps and carries among the objects of Meta-World scenes
// that the benchmark does not use, under randomised object placement, colours, lights and camera poses.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "rarm/sim/mujoco_support.h"
#include "rarm/sim/renderer.h"

namespace rarm::sim {

/// The scenes play clips are drawn from (relative to the assets folder). None of them is the scene of a
/// benchmark task (task.h).
const std::vector<std::string_view>& play_scenes();

struct PlayOptions {
  int frames = 64;  ///< frames per clip
  int width = 128;
  int height = 128;
};

/// One rendered clip and what it was made of (for the dataset's manifest).
struct PlayClip {
  std::string scene;       ///< entry of play_scenes()
  std::string camera;      ///< a named camera, or "orbit az=… el=… d=…"
  double speed = 0;        ///< the hand's speed cap, in units of kActionScale per env step
  int steps_per_frame = 1; ///< env steps between recorded frames
  int attempts = 1;        ///< clips redrawn because MuJoCo went unstable, plus one
  std::vector<RgbFrame> frames;
};

/// Renders clip number `clip_seed` of a dataset: the same seed gives the same clip bit for bit. Throws
/// MujocoError when a scene does not load or no stable clip was drawn in a few attempts.
PlayClip render_play_clip(const std::filesystem::path& assets_dir, std::uint64_t clip_seed,
                          const PlayOptions& options = {});

}  // namespace rarm::sim
