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
  /// Also render the clip's still twin: the same hand and gripper commands, step for step, with every
  /// movable object held where it rested when recording began. Where the objects moved in the clip, the
  /// twin shows an arm going through the same motions without effect (a missed grasp, a push that does
  /// not push): the hardest negatives for a comparator that should follow the objects, not only the arm.
  bool still_twin = false;
  /// Share of the script's waypoint plans that reach for an object (the rest is free motion).
  double object_share = 0.6;
  /// Start the hand above a random object instead of at a random point, so that a short clip already
  /// moves something (what still twins need).
  bool start_above_object = false;
};

/// One rendered clip and what it was made of (for the dataset's manifest).
struct PlayClip {
  std::string scene;       ///< entry of play_scenes()
  std::string camera;      ///< a named camera, or "orbit az=… el=… d=…"
  double speed = 0;        ///< the hand's speed cap, in units of kActionScale per env step
  int steps_per_frame = 1; ///< env steps between recorded frames
  int attempts = 1;        ///< clips redrawn because MuJoCo went unstable, plus one
  std::vector<RgbFrame> frames;
  std::vector<RgbFrame> twin_frames;  ///< with PlayOptions::still_twin, frame for frame; else empty
  /// With still_twin, per frame: the largest distance (metres) between a movable object's geom in the
  /// clip and the same geom in the twin; 0 until the arm first moves something.
  std::vector<double> object_offset;
};

/// Renders clip number `clip_seed` of a dataset: the same seed gives the same clip bit for bit. Throws
/// MujocoError when a scene does not load or no stable clip was drawn in a few attempts.
PlayClip render_play_clip(const std::filesystem::path& assets_dir, std::uint64_t clip_seed,
                          const PlayOptions& options = {});

}  // namespace rarm::sim
