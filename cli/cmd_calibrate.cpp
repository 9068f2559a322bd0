// SPDX-License-Identifier: Apache-2.0
// rarm calibrate: encodes a reference and shows what the confidence gate will use: per clip j its
// progress label π_j, self-comparison maximum m_j and threshold δ_j = m_j − Δ, and how that gate treats a
// replay of the reference itself.
#include <cstdio>

#include "commands.h"
#include "pipeline.h"
#include "plots.h"
#include "self_replay.h"
#include "rarm/experimental/focus.h"

namespace rarm::cli {

int run_calibrate(const std::vector<std::string>& argv) {
  ArgParser parser("calibrate",
                   "Encodes and calibrates a reference demonstration and prints each clip's progress label,\n"
                   "self-comparison maximum and gate threshold, and how often the gate accepts the\n"
                   "reference's own clips replayed as a rollout (self pass) and matches them to themselves\n"
                   "(self match).",
                   "--reference REF [options]");
  add_reference_options(parser);
  parser.add_option("heatmap", "PNG", "draw the reference's self-comparison matrix g(r_j, r_k)");
  const ParsedArgs args = parser.parse(argv);
  if (args.help_requested()) {
    std::fputs(parser.help().c_str(), stdout);
    return 0;
  }
  const ReferenceSettings settings = reference_settings(args);

  ThreadPool pool(settings.threads);
  const auto reference = load_reference(settings, pool);
  const ModelConfig& config = reference->model().config();
  std::printf("reference     %s (%d frames)\n", settings.path.c_str(), reference->frame_count());
  std::printf("model         %s\n", reference->model().path().c_str());
  std::printf("clips         %d (clip length %d, stride %d)\n", reference->clip_count(), config.clip_length,
              reference->frame_stride());
  if (const FocusWindow w = reference_focus(*reference); !w.whole_frame()) {
    std::printf("focus         left %.4g, top %.4g, side %.4g (of the frame's width and height)\n", w.left, w.top,
                w.side);
  }
  const SlackUnit unit = settings.options.slack_unit.value_or(config.gate_slack_unit);
  std::printf("slack         %.6g (score units%s)", reference->slack(),
              unit == SlackUnit::kStep ? "; the mean of the clips' own slacks" : "");
  if (reference->score_spread() > 0) {
    std::printf(" = %.4g x score spread", reference->slack() / reference->score_spread());
  }
  std::printf("\nscore spread  %.6g\n", reference->score_spread());
  const SelfReplay replay =
      replay_reference(reference->self_scores(), reference->progress_labels(), reference->thresholds());
  std::printf("self pass     %.4f (%d of %d clips, replayed, clear the gate at their best match)\n",
              replay.pass_fraction(), replay.passed, replay.clips);
  std::printf("self match    %.4f (%d of %d clips best match themselves), mean |j* - j| %.4g clips\n\n",
              replay.match_fraction(), replay.self_matched, replay.clips, replay.mean_offset);
  std::printf("%6s %6s %10s %10s %10s\n", "clip", "start", "progress", "self max", "threshold");
  for (int j = 0; j < reference->clip_count(); ++j) {
    std::printf("%6d %6d %10.4f %10.4f %10.4f\n", j, reference->clip_start(j),
                reference->progress_labels()[j], reference->self_max()[j], reference->thresholds()[j]);
  }

  if (args.has("heatmap")) {
    Heatmap heatmap;
    heatmap.rows = heatmap.cols = reference->clip_count();
    heatmap.values = reference->self_scores();
    heatmap.title = "reference self-comparison g(r_j, r_k)";
    heatmap.row_label = "query clip j";
    heatmap.col_label = "reference clip k";
    write_heatmap(args.get("heatmap"), heatmap);
  }
  return 0;
}

}  // namespace rarm::cli
