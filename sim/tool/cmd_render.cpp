// SPDX-License-Identifier: Apache-2.0
// rarm-sim render: one episode of one policy, as video and/or frames plus a JSON sidecar.
#include <cstdio>
#include <stdexcept>
#include <string>

#include "commands.h"
#include "options.h"
#include "progress_bar.h"  // common/
#include "recorder.h"

namespace rarm::sim::tool {

using cli::ProgressBar;

int cmd_render(int argc, char** argv) {
  const Options options(
      argc, argv, 2,
      {"assets", "camera", "width", "height", "msaa", "format", "task", "policy", "seed", "steps", "out"},
      {"shadows", "reflections", "quiet"});

  const TaskId task = parse_task(options.require("task"));
  const PolicyInfo& policy = find_policy(task, options.get("policy", "success"));
  const std::filesystem::path out = options.require("out");
  const int steps = options.get_int("steps", kMaxPathLength);

  MujocoEnv env(assets_dir(options), task, steps);
  Renderer renderer(env.model(), render_options(options, RenderOptions{}));
  ProgressBar bar("episode", "frames", !options.flag("quiet"));
  long frames = 0;
  const RecordedEpisode recorded = record_episode(
      env, renderer, policy, options.get_seed("seed", 0), out.parent_path().empty() ? "." : out.parent_path(),
      out.filename().string(), output_format(options), [&] { bar.update(++frames, steps + 1); });
  bar.finish();
  std::printf("%s %s seed %llu: success %s (at any step: %s), final progress %.3f -> %s\n",
              std::string(task_name(task)).c_str(), policy.name.c_str(),
              static_cast<unsigned long long>(options.get_seed("seed", 0)), recorded.result.success ? "yes" : "no",
              recorded.result.success_any ? "yes" : "no", recorded.result.progress.back(),
              (out.parent_path() / recorded.sidecar_file).string().c_str());
  return 0;
}

}  // namespace rarm::sim::tool
