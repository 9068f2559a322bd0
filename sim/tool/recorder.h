// SPDX-License-Identifier: Apache-2.0
// Runs one rendered episode, writes its frames and its JSON sidecar.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "options.h"
#include "rarm/sim/episode.h"
#include "rarm/sim/mujoco_env.h"
#include "rarm/sim/policy.h"
#include "rarm/sim/renderer.h"

namespace rarm::sim::tool {

/// Frames per second of the written videos: one frame per env step of 12.5 ms, i.e. real time.
inline constexpr double kVideoFps = 1.0 / (kFrameSkip * 0.0025);

struct RecordedEpisode {
  EpisodeResult result;
  std::string video_file;  ///< relative to the output folder; empty if not written
  std::string frames_dir;  ///< relative to the output folder; empty if not written
  std::string sidecar_file;
};

/// Runs `policy` on `env` from `seed`, renders every state (the reset state and each step), and writes
/// `dir`/`name`.mp4 and/or `dir`/`name`/ plus `dir`/`name`.json. `on_frame` is told after each frame.
RecordedEpisode record_episode(MujocoEnv& env, Renderer& renderer, const PolicyInfo& policy, std::uint64_t seed,
                               const std::filesystem::path& dir, const std::string& name, OutputFormat format,
                               const std::function<void()>& on_frame);

/// A progress value as the sidecars and the manifest write it: 4 decimals.
double rounded_progress(double value);

/// The render settings as the sidecars and the manifest describe them.
nlohmann::ordered_json render_json(const Renderer& renderer);

/// Writes `json` to `path`, indented by `indent` spaces (−1: on one line); throws std::runtime_error on
/// failure.
void write_json_file(const std::filesystem::path& path, const nlohmann::ordered_json& json, int indent);

}  // namespace rarm::sim::tool
