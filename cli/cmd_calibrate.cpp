// SPDX-License-Identifier: Apache-2.0
// rarm calibrate: encodes a reference and shows what the confidence gate will use: per clip j its
// progress label π_j, self-comparison maximum m_j and threshold δ_j = m_j − Δ.
#include <cstdio>

#include "commands.h"
#include "pipeline.h"
#include "plots.h"

namespace rarm::cli {

int run_calibrate(const std::vector<std::string>& argv) {
  ArgParser parser("calibrate",
                   "Encodes and calibrates a reference demonstration and prints each clip's progress label,\n"
                   "self-comparison maximum and gate threshold.",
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
  std::printf("slack         %.6g (score units)\n", reference->slack());
  std::printf("score spread  %.6g\n\n", reference->score_spread());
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
