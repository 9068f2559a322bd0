// SPDX-License-Identifier: Apache-2.0
// rarm demo: rewards the bundled demonstration's success and failure rollouts (or those of any benchmark-style
// manifest) against its reference, prints one summary row per rollout and plots their cumulative rewards.
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "benchmark_manifest.h"
#include "commands.h"
#include "pipeline.h"
#include "plots.h"
#include "rarm/error.h"
#include "step_output.h"

namespace rarm::cli {
namespace {

namespace fs = std::filesystem;

// $RARM_DEMO_DIR, else the source tree's data/demo.
std::string default_demo_folder() {
  const char* env = std::getenv("RARM_DEMO_DIR");
  return env && *env ? env : RARM_SOURCE_DEMO_DIR;
}

struct ScoredRollout {
  std::string path;
  bool success = false;
  RunSummary summary;
  RewardCurve curve;
};

ScoredRollout score_one(const std::shared_ptr<const Reference>& reference, const std::string& path, bool success,
                        const ReferenceSettings& settings, RolloutSettings rollout, ThreadPool& pool) {
  rollout.path = path;
  const std::vector<Step> steps =
      score_rollout(reference, read_frames(path, settings.read), rollout, pool, settings.quiet);
  ScoredRollout out{path, success, summarize(steps), {{}, success}};
  double total = 0.0;
  for (const Step& step : steps) out.curve.cumulative_reward.push_back(static_cast<float>(total += step.reward));
  return out;
}

}  // namespace

int run_demo(const std::vector<std::string>& argv) {
  ArgParser parser("demo",
                   "Rewards a demonstration's successful and failed rollouts against its reference and shows what "
                   "each earns: the bundled drawer-open episodes, rendered in the simulator, by default.",
                   "[--data DIR] [--plot PNG] [options]");
  parser.add_option("data", "DIR",
                    "a folder with a manifest.json in the benchmark's format (one task: a reference, successes, "
                    "failures); default $RARM_DEMO_DIR, else the source tree's data/demo");
  parser.add_option("plot", "PNG", "where to draw the rollouts' cumulative rewards (default demo.png)");
  parser.add_option("model", "PATH", "model checkpoint (default: the shipped model)");
  parser.add_option("mode", "MODE", "reward mode (default binary, the paper's)",
                    {"binary", "delta", "ungated", "similarity"});
  add_matching_options(parser);
  parser.add_option("threads", "N", "threads to compute on (default: one per core)");
  parser.add_flag("quiet", "no progress bars on stderr");
  const ParsedArgs args = parser.parse(argv);
  if (args.help_requested()) {
    std::fputs(parser.help().c_str(), stdout);
    return 0;
  }
  const std::string folder = args.get("data", default_demo_folder());
  const std::vector<eval::RolloutSet> sets =
      eval::read_benchmark_manifest((fs::path(folder) / "manifest.json").string());
  if (sets.size() != 1) {
    throw UsageError(folder + "/manifest.json holds " + std::to_string(sets.size()) + " tasks, not 1");
  }
  const eval::RolloutSet& set = sets.front();

  ReferenceSettings settings;
  settings.path = set.reference;
  settings.model_path = args.get("model");
  settings.threads = thread_count(args);
  settings.quiet = args.has("quiet");
  settings.options.transforms = frame_transforms(args);
  RolloutSettings rollout;
  rollout.options.mode = parse_reward_mode(args.get("mode", "binary"));
  rollout.options.gate = gate_options(args);

  ThreadPool pool(settings.threads);
  const auto reference = load_reference(settings, pool);
  std::vector<ScoredRollout> scored;
  for (const std::string& path : set.successes) {
    scored.push_back(score_one(reference, path, true, settings, rollout, pool));
  }
  for (const std::string& path : set.failures) {
    scored.push_back(score_one(reference, path, false, settings, rollout, pool));
  }

  const char* mode = reward_mode_name(rollout.options.mode);
  std::printf("%s: %s reward against %s\n", set.task.c_str(), mode, fs::path(set.reference).filename().c_str());
  std::printf("%-20s %8s %8s %15s %18s\n", "rollout", "outcome", "reward", "final progress", "confident steps");
  double success_total = 0, failure_total = 0;
  int successes = 0, failures = 0;
  for (const ScoredRollout& r : scored) {
    std::printf("%-20s %8s %8.4g %15.3f %10lld of %lld\n", fs::path(r.path).filename().c_str(),
                r.success ? "success" : "failure", r.summary.total_reward, r.summary.final_progress,
                static_cast<long long>(r.summary.confident), static_cast<long long>(r.summary.scored));
    (r.success ? success_total : failure_total) += r.summary.total_reward;
    ++(r.success ? successes : failures);
  }
  if (successes > 0 && failures > 0) {
    const double success_mean = success_total / successes, failure_mean = failure_total / failures;
    if (failure_mean > 0) {
      std::printf("the successes earn %.2f times what the failures earn\n", success_mean / failure_mean);
    } else {
      std::printf("the failures earn nothing; the successes %.4g on average\n", success_mean);
    }
  }
  std::vector<RewardCurve> curves;
  for (const ScoredRollout& r : scored) curves.push_back(r.curve);
  const std::string plot = args.get("plot", "demo.png");
  write_reward_curves(plot, curves, set.task + ": cumulative " + mode + " reward");
  std::printf("plot: %s\n", plot.c_str());
  return 0;
}

}  // namespace rarm::cli
