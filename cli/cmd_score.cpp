// SPDX-License-Identifier: Apache-2.0
// rarm score: rewards a rollout against a reference, printing or writing one row per frame.
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "pipeline.h"
#include "rarm/experimental/overlay_repair.h"
#include "plots.h"
#include "step_output.h"

namespace rarm::cli {
namespace {

enum class OutputFormat { kTable, kCsv, kJson };

OutputFormat output_format(const std::string& path) {
  if (path.empty()) return OutputFormat::kTable;
  const std::string extension = std::filesystem::path(path).extension().string();
  if (extension == ".csv") return OutputFormat::kCsv;
  if (extension == ".json") return OutputFormat::kJson;
  throw UsageError("--out must end in .csv or .json, not '" + path + "'");
}

void plot_progress(const std::string& path, const std::vector<Step>& steps, const std::string& rollout,
                   RewardMode mode) {
  std::vector<float> progress;
  std::vector<double> cumulative;
  double total = 0.0;
  for (const Step& step : steps) {
    total += step.reward;
    progress.push_back(step.progress);
    cumulative.push_back(total);
  }
  const std::string title = "RARM " + std::string(reward_mode_name(mode)) + " reward: " +
                            std::filesystem::path(rollout).filename().string();
  write_progress_plot(path, progress, cumulative, title);
}

// The rollout's steps through an OverlayRepairSession on the demonstration at `settings.path`; reports the share
// of the frame it repaired on stderr.
std::vector<Step> score_repairing_overlays(const ReferenceSettings& settings, const RolloutSettings& rollout,
                                           const std::vector<Image>& rollout_frames, ThreadPool& pool) {
  const std::vector<Image> demonstration = read_frames(settings.path, settings.read);
  ReferenceOptions reference = settings.options;
  reference.pool = &pool;
  reference.progress = reference_progress_bars(static_cast<int64_t>(demonstration.size()), !settings.quiet);
  SessionOptions session_options = rollout.options;
  session_options.pool = &pool;
  OverlayRepairSession session(load_model(settings.model_path, settings.precision), views_of(demonstration),
                               reference, session_options);
  std::vector<Step> steps = session.push_all(views_of(rollout_frames));
  if (!settings.quiet) {
    std::fprintf(stderr, "overlay repair: %.1f %% of the frame repaired\n", 100.0 * session.overlay_area());
  }
  return steps;
}

}  // namespace

int run_score(const std::vector<std::string>& argv) {
  ArgParser parser("score", "Rewards every frame of a rollout against a reference demonstration.",
                   "--reference REF --rollout ROLL [options]");
  add_reference_options(parser);
  add_rollout_options(parser);
  parser.add_option("out", "FILE", "write the steps to FILE (.csv or .json) instead of printing a table");
  parser.add_option("plot", "PNG", "draw progress and cumulative reward over the frames");
  parser.add_flag("repair-overlays",
                  "find a highlight or occluder that stays put in the camera's image on the rollout's first frame and "
                  "show the reference's first frame under it, in the rollout and in the reference, which is encoded "
                  "again (beyond the paper; default off; frames of the reference's size)");
  parser.set_epilog(
      "Prints one row per rollout frame (frame, scored, reward, progress, matched clip, score, threshold,\n"
      "confident), then a summary line. Progress bars go to stderr for work over a second.");
  const ParsedArgs args = parser.parse(argv);
  if (args.help_requested()) {
    std::fputs(parser.help().c_str(), stdout);
    return 0;
  }
  const ReferenceSettings settings = reference_settings(args);
  const RolloutSettings rollout = rollout_settings(args);
  const std::string out_path = args.get("out");
  const OutputFormat format = output_format(out_path);

  // The rollout is read first so that a bad rollout fails before the reference's slow calibration.
  const std::vector<Image> rollout_frames = read_frames(rollout.path, settings.read);
  ThreadPool pool(settings.threads);
  const std::vector<Step> steps =
      args.has("repair-overlays")
          ? score_repairing_overlays(settings, rollout, rollout_frames, pool)
          : score_rollout(load_reference(settings, pool), rollout_frames, rollout, pool, settings.quiet);

  switch (format) {
    case OutputFormat::kTable: print_step_table(stdout, steps); break;
    case OutputFormat::kCsv: write_steps_csv(out_path, steps); break;
    case OutputFormat::kJson: write_steps_json(out_path, steps, rollout.options.mode); break;
  }
  if (args.has("plot")) plot_progress(args.get("plot"), steps, rollout.path, rollout.options.mode);
  std::printf("%s\n", summary_line(summarize(steps)).c_str());
  return 0;
}

}  // namespace rarm::cli
