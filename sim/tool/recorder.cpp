// SPDX-License-Identifier: Apache-2.0
#include "recorder.h"

#include <cmath>
#include <fstream>
#include <stdexcept>

#include "frame_writer.h"

namespace rarm::sim::tool {

double rounded_progress(double value) { return std::round(value * 1e4) / 1e4; }

void write_json_file(const std::filesystem::path& path, const nlohmann::ordered_json& json, int indent) {
  std::ofstream out(path);
  out << json.dump(indent) << '\n';
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

nlohmann::ordered_json render_json(const Renderer& renderer) {
  const RenderOptions& options = renderer.options();
  return {
      {"camera", options.camera},
      {"width", options.width},
      {"height", options.height},
      {"shadows", options.shadows},
      {"reflections", options.reflections},
      {"msaa_samples", options.msaa_samples},
      {"renderer", std::string("MuJoCo ") + mj_versionString() + " on OSMesa"},
      {"orientation", renderer.turned()
                          ? "rows top-down, upright: the camera is mounted upside down, so its image is turned 180°"
                          : "rows top-down, as the camera sees it (upright)"},
  };
}

RecordedEpisode record_episode(MujocoEnv& env, Renderer& renderer, const PolicyInfo& policy, std::uint64_t seed,
                               const std::filesystem::path& dir, const std::string& name, OutputFormat format,
                               const std::function<void()>& on_frame) {
  const RenderOptions& options = renderer.options();
  FrameWriter writer(dir, name, format, options.width, options.height, kVideoFps);
  std::unique_ptr<Policy> actor = make_policy(env.task_id(), policy.name, seed);
  RecordedEpisode recorded;
  recorded.result = run_episode(env, *actor, seed, [&](const MujocoEnv& state, int) {
    writer.add(renderer.render(state.data()));
    if (on_frame) on_frame();
  });
  writer.close();
  recorded.video_file = writer.video_file();
  recorded.frames_dir = writer.frames_dir();
  recorded.sidecar_file = name + ".json";

  const EpisodeResult& result = recorded.result;
  nlohmann::ordered_json progress = nlohmann::ordered_json::array();
  for (double p : result.progress) progress.push_back(rounded_progress(p));
  nlohmann::ordered_json sidecar = {
      {"task", task_name(env.task_id())},
      {"seed", seed},
      {"policy", policy.name},
      {"failure_mode", failure_mode_name(policy.failure_mode)},
      {"policy_description", policy.description},
      {"success", result.success},
      {"success_any", result.success_any},
      {"first_success_step", result.first_success_step},
      {"success_definition", "the task's Meta-World success test at the final step"},
      {"unstable", result.unstable},
      {"steps", result.steps},
      {"frames", result.steps + 1},
      {"frame_skip", kFrameSkip},
      {"fps", kVideoFps},
      {"render", render_json(renderer)},
      {"progress_definition", progress_definition(env.task_id())},
      {"progress_index", "frame: [0] is the state after reset, [t] the state after step t"},
      {"progress", progress},
  };
  if (!recorded.video_file.empty()) sidecar["video"] = recorded.video_file;
  if (!recorded.frames_dir.empty()) sidecar["frames_dir"] = recorded.frames_dir;
  write_json_file(dir / recorded.sidecar_file, sidecar, -1);  // one line: the progress array is long
  return recorded;
}

}  // namespace rarm::sim::tool
