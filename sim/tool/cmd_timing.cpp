// SPDX-License-Identifier: Apache-2.0
// rarm-sim timing: milliseconds per env step and per rendered frame (median over frames and runs), so
// the numbers in sim/README.md can be measured again on another machine.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "commands.h"
#include "options.h"
#include "rarm/sim/mujoco_env.h"
#include "rarm/sim/policy.h"
#include "rarm/sim/renderer.h"

namespace rarm::sim::tool {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

}  // namespace

int cmd_timing(int argc, char** argv) {
  const Options options(argc, argv, 2, {"assets", "camera", "width", "height", "msaa", "task", "frames", "runs"},
                        {"shadows", "reflections"});
  const TaskId task = parse_task(options.get("task", "drawer-open"));
  const int frames = std::max(1, options.get_int("frames", 100));
  const int runs = std::max(1, options.get_int("runs", 5));
  const RenderOptions render = render_options(options, RenderOptions{});

  std::vector<double> step_ms;
  std::vector<double> render_ms;
  std::vector<double> context_ms;
  MujocoEnv env(assets_dir(options), task, frames);
  for (int run = 0; run < runs; ++run) {
    const auto made = Clock::now();
    Renderer renderer(env.model(), render);
    context_ms.push_back(ms_since(made));
    env.reset(static_cast<std::uint64_t>(run));
    auto policy = make_policy(task, "success", static_cast<std::uint64_t>(run));
    std::vector<double> run_steps;
    std::vector<double> run_renders;
    for (int i = 0; i < frames; ++i) {
      const auto rendered = Clock::now();
      renderer.render(env.data());
      run_renders.push_back(ms_since(rendered));
      const Action action = policy->act(env);
      const auto stepped = Clock::now();
      env.step(action);
      run_steps.push_back(ms_since(stepped));
    }
    step_ms.push_back(median(run_steps));
    render_ms.push_back(median(run_renders));
  }
  std::printf("%s, %s %dx%d, shadows %s, reflections %s, msaa %d: median of %d runs x %d frames\n",
              std::string(task_name(task)).c_str(), render.camera.c_str(), render.width, render.height,
              render.shadows ? "on" : "off", render.reflections ? "on" : "off", render.msaa_samples, runs, frames);
  std::printf("  render + read pixels  %7.2f ms/frame (runs: %.2f..%.2f)\n", median(render_ms),
              *std::min_element(render_ms.begin(), render_ms.end()),
              *std::max_element(render_ms.begin(), render_ms.end()));
  std::printf("  env step (5 mj_step)  %7.3f ms\n", median(step_ms));
  std::printf("  renderer creation     %7.0f ms\n", median(context_ms));
  return 0;
}

}  // namespace rarm::sim::tool
