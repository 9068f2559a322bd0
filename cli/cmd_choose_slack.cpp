// SPDX-License-Identifier: Apache-2.0
// rarm choose-slack: picks a comparator's gate slack, in units of the reference's score spread, on
// held-out training-domain videos (eval/slack_choice.h has the rule), for the model, the pixel baseline or a
// mixture of comparators.
#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "benchmark_manifest.h"
#include "commands.h"
#include "comparator_spec.h"
#include "model_comparator.h"
#include "pipeline.h"
#include "progress_bar.h"
#include "rarm/error.h"
#include "slack_choice.h"

namespace rarm::cli {

int run_choose_slack(const std::vector<std::string>& argv) {
  ArgParser parser("choose-slack",
                   "Chooses the gate's slack κ (units of the reference's score spread) on held-out videos that\n"
                   "are not benchmark rollouts: each video is a reference, and the gate should accept a\n"
                   "cropped and colour-changed copy of it at the right moment while rejecting the video\n"
                   "played backwards and another video. Prints the accept rates over κ = 0.25 … 6 and the\n"
                   "κ that maximises accepted copies minus the mean of the two false accept rates.",
                   "--data DIR[,DIR...] [--model M] [--pixels | --mixture A+B] [options]");
  parser.add_option("data", "DIRS", "comma-separated folders of videos, each with a manifest.json of {\"id\"}");
  parser.add_option("model", "PATH", "the checkpoint (default: the shipped model)");
  parser.add_flag("pixels", "choose for the pixel baseline (clips shaped like --model's) instead of the model");
  parser.add_option("mixture", "A+B",
                    "choose for the mixture of comparators A, B, ... (each pixels or a checkpoint; as rarm eval "
                    "--baselines takes them) instead of the model");
  parser.add_option("stride", "S", "frames between a clip's frames (default: the model's)");
  parser.add_option("tolerance", "N", "reference clips a correct match may be off by (default 2)");
  parser.add_option("seed", "N", "seed of the changed copies (default 0)");
  parser.add_option("precision", "P", "f32 or bf16 (default f32)");
  parser.add_option("threads", "N", "threads (default: one per core)");
  parser.add_option("json", "OUT.json", "write the rates and the chosen κ as JSON");
  parser.add_flag("quiet", "no progress bar");
  const ParsedArgs args = parser.parse(argv);
  if (args.help_requested()) {
    std::fputs(parser.help().c_str(), stdout);
    return 0;
  }
  std::vector<std::string> paths;
  for (const std::string& folder : split_list(args.require("data"))) {
    for (const std::string& video : eval::read_video_collection(folder)) paths.push_back(video);
  }
  eval::SlackChoiceOptions options;
  options.scoring.reference.frame_stride = args.get_int("stride", 0, 0);
  options.scoring.n_threads = thread_count(args);
  options.tolerance = args.get_int("tolerance", 2, 0);
  options.seed = static_cast<uint32_t>(args.get_int("seed", 0, 0));

  if (args.has("pixels") && args.has("mixture")) throw UsageError("give --pixels or --mixture, not both");
  if (args.has("mixture") && !is_mixture(args.get("mixture"))) {
    throw UsageError("--mixture needs at least two comparators joined by '+', got '" + args.get("mixture") + "'");
  }
  const auto model = load_model(args.get("model"), precision(args));
  const std::string name = args.has("pixels")    ? "pixels"
                           : args.has("mixture") ? args.get("mixture")
                                                 : model->path();
  const eval::NamedComparator comparator = args.has("pixels") || args.has("mixture")
                                          ? comparator_from_spec(name, *model, precision(args))
                                          : eval::model_comparator("model", model);
  // Videos too short for one clip cannot be references; they are skipped, as the training sampler does.
  const int64_t span = static_cast<int64_t>(model->config().clip_length - 1) *
                       (options.scoring.reference.frame_stride > 0 ? options.scoring.reference.frame_stride
                                                                    : model->config().frame_stride);
  std::vector<std::vector<Image>> videos;
  for (const std::string& path : paths) {
    std::vector<Image> frames = read_frames(path);
    if (static_cast<int64_t>(frames.size()) > span + 1) videos.push_back(std::move(frames));
  }
  ProgressBar bar("choose-slack", "videos", !args.has("quiet"));
  options.progress = [&](int64_t done, int64_t total) { bar.update(done, total); };
  const eval::SlackChoice choice = eval::choose_slack(comparator, videos, options);
  bar.finish();

  std::printf("%s, %zu held-out videos; accept rates per slack κ (units of score spread):\n", name.c_str(),
              videos.size());
  std::printf("%6s %26s %9s %12s\n", "κ", "changed copy, right place", "reversed", "other video");
  for (size_t k = 0; k < choice.slacks.size(); ++k) {
    std::printf("%6.2f %26.3f %9.3f %12.3f%s\n", choice.slacks[k], choice.changed[k], choice.reversed[k],
                choice.other[k], static_cast<int>(k) == choice.chosen ? "  <- chosen" : "");
  }
  std::printf("chosen slack %g (spread units)\n", choice.chosen_slack());
  if (args.has("json")) {
    const nlohmann::ordered_json report = {{"comparator", name},
                                           {"videos", videos.size()},
                                           {"tolerance", options.tolerance},
                                           {"slacks", choice.slacks},
                                           {"changed", choice.changed},
                                           {"reversed", choice.reversed},
                                           {"other", choice.other},
                                           {"chosen_slack", choice.chosen_slack()}};
    std::ofstream out(args.get("json"));
    out << report.dump(1) << "\n";
    if (!out) throw Error(ErrorCode::kIo, "cannot write " + args.get("json"));
  }
  return 0;
}

}  // namespace rarm::cli
