// SPDX-License-Identifier: Apache-2.0
// rarm compare: the rollout × reference score matrix g(c_t, r_j), one row per scored rollout step, with
// the matched path j* drawn on it and the matches the gate rejects marked apart (the paper's Fig. 2d).
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "pipeline.h"
#include "plots.h"
#include "rarm/error.h"

namespace rarm::cli {

int run_compare(const std::vector<std::string>& argv) {
  ArgParser parser("compare",
                   "Draws the score matrix of every scored rollout clip against every reference clip, with\n"
                   "the best match of each row: confident matches as dots, gated ones as crosses.",
                   "--reference REF --rollout ROLL --heatmap PNG [options]");
  add_reference_options(parser);
  add_rollout_options(parser);
  parser.add_option("heatmap", "PNG", "the image to write (required)");
  const ParsedArgs args = parser.parse(argv);
  if (args.help_requested()) {
    std::fputs(parser.help().c_str(), stdout);
    return 0;
  }
  const ReferenceSettings settings = reference_settings(args);
  RolloutSettings rollout = rollout_settings(args);
  rollout.options.keep_scores = true;
  const std::string heatmap_path = args.require("heatmap");

  // The rollout is read first so that a bad rollout fails before the reference's slow calibration.
  const std::vector<Image> rollout_frames = read_frames(rollout.path, settings.read);
  ThreadPool pool(settings.threads);
  const auto reference = load_reference(settings, pool);
  const std::vector<Step> steps = score_rollout(reference, rollout_frames, rollout, pool, settings.quiet);

  Heatmap heatmap;
  heatmap.cols = reference->clip_count();
  std::vector<PathPoint> matched_path;
  int confident = 0;
  for (const Step& step : steps) {
    if (!step.scored) continue;
    heatmap.values.insert(heatmap.values.end(), step.scores.begin(), step.scores.end());
    heatmap.row_names.push_back(step.frame_index);
    matched_path.push_back({heatmap.rows, step.matched_clip, step.confident});
    confident += step.confident;
    ++heatmap.rows;
  }
  if (heatmap.rows == 0) {
    const int clip_span = (reference->model().config().clip_length - 1) * reference->frame_stride() + 1;
    throw Error(ErrorCode::kArgument, "rollout " + rollout.path + " has " + std::to_string(steps.size()) +
                                          " frames: no step was scored (a clip spans " +
                                          std::to_string(clip_span) + " frames)");
  }
  heatmap.title = "rollout x reference scores: " + std::filesystem::path(rollout.path).filename().string();
  heatmap.row_label = "rollout frame t (scored steps)";
  heatmap.col_label = "reference clip j";
  write_heatmap(heatmap_path, heatmap, matched_path);
  std::printf("%d scored steps x %d reference clips, %d confident matches; wrote %s\n", heatmap.rows,
              heatmap.cols, confident, heatmap_path.c_str());
  return 0;
}

}  // namespace rarm::cli
