// SPDX-License-Identifier: Apache-2.0
// rarm-sim benchmark: renders a split of the fixed benchmark set (benchmark_plan.h) and its manifest.json.
#include <chrono>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <string>

#include "commands.h"
#include "options.h"
#include "progress_bar.h"  // common/
#include "rarm/sim/benchmark_plan.h"
#include "recorder.h"

namespace rarm::sim::tool {

using cli::ProgressBar;
namespace {

std::string episode_name(const PlannedEpisode& episode) {
  std::string name = std::string(role_name(episode.role)) + "_" + std::to_string(episode.seed);
  if (episode.role == EpisodeRole::kFailure) name += "_" + episode.policy;
  return name;
}

std::uintmax_t folder_bytes(const std::filesystem::path& dir) {
  std::uintmax_t bytes = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir))
    if (entry.is_regular_file()) bytes += entry.file_size();
  return bytes;
}

BenchmarkSplit split_option(const Options& options) {
  try {
    return parse_split(options.get("split", "test"));
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--split: ") + e.what());
  }
}

}  // namespace

int cmd_benchmark(int argc, char** argv) {
  const Options options(argc, argv, 2, {"assets", "out", "format", "split"}, {"quiet"});
  const std::filesystem::path assets = assets_dir(options);
  const std::filesystem::path out = options.require("out");
  const OutputFormat format = output_format(options);
  const BenchmarkSplit split = split_option(options);
  const std::vector<PlannedEpisode> plan = benchmark_plan(split);
  const auto start = std::chrono::steady_clock::now();

  const int64_t total_frames = static_cast<int64_t>(plan.size()) * (kBenchmarkSteps + 1);
  ProgressBar bar("benchmark", "frames", !options.flag("quiet"));
  long frames = 0;
  nlohmann::ordered_json episodes = nlohmann::ordered_json::array();
  nlohmann::ordered_json seeds = nlohmann::ordered_json::object();
  nlohmann::ordered_json render;
  int unexpected = 0;
  for (TaskId task : kAllTasks) {
    const std::string task_dir(task_name(task));
    MujocoEnv env(assets, task, kBenchmarkSteps);
    Renderer renderer(env.model(), benchmark_render_options());
    render = render_json(renderer);
    nlohmann::ordered_json task_seeds = {{"reference", nullptr},
                                         {"success", nlohmann::ordered_json::array()},
                                         {"failure", nlohmann::ordered_json::array()}};
    for (const PlannedEpisode& planned : plan) {
      if (planned.task != task) continue;
      const std::string name = episode_name(planned);
      const PolicyInfo& policy = find_policy(task, planned.policy);
      const RecordedEpisode recorded = record_episode(env, renderer, policy, planned.seed, out / task_dir, name, format,
                                                      [&] { bar.update(++frames, total_frames); });
      const bool meant_to_succeed = planned.role != EpisodeRole::kFailure;
      if (recorded.result.success != meant_to_succeed) {
        ++unexpected;
        std::fprintf(stderr, "\nrarm-sim: %s/%s ended %s, unlike its role\n", task_dir.c_str(), name.c_str(),
                     recorded.result.success ? "in success" : "in failure");
      }
      if (planned.role == EpisodeRole::kReference)
        task_seeds["reference"] = planned.seed;
      else
        task_seeds[std::string(role_name(planned.role))].push_back(planned.seed);

      nlohmann::ordered_json entry = {
          {"task", task_dir},
          {"role", role_name(planned.role)},
          {"seed", planned.seed},
          {"policy", policy.name},
          {"failure_mode", failure_mode_name(policy.failure_mode)},
          {"success", recorded.result.success},
          {"success_any", recorded.result.success_any},
          {"final_progress", rounded_progress(recorded.result.progress.back())},
          {"sidecar", task_dir + "/" + recorded.sidecar_file},
      };
      if (!recorded.video_file.empty()) entry["video"] = task_dir + "/" + recorded.video_file;
      if (!recorded.frames_dir.empty()) entry["frames_dir"] = task_dir + "/" + recorded.frames_dir;
      episodes.push_back(entry);
    }
    seeds[task_dir] = task_seeds;
  }
  bar.finish();

  const nlohmann::ordered_json manifest = {
      {"generator", "rarm-sim benchmark"},
      {"split", split_name(split)},
      {"steps", kBenchmarkSteps},
      {"frame_skip", kFrameSkip},
      {"fps", kVideoFps},
      {"render", render},
      {"success_definition", "the task's Meta-World success test at the final step; success_any: at some step"},
      {"seeds_note", "training data must leave out these (task, seed) pairs"},
      {"seeds", seeds},
      {"episodes", episodes},
  };
  write_json_file(out / "manifest.json", manifest, 1);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("wrote %zu episodes (%.1f MB) and %s in %.0f s\n", plan.size(), folder_bytes(out) / 1e6,
              (out / "manifest.json").string().c_str(), seconds);
  if (unexpected > 0) {
    std::fprintf(stderr, "rarm-sim: %d episodes did not end as their role says\n", unexpected);
    return 1;
  }
  return 0;
}

}  // namespace rarm::sim::tool
