// SPDX-License-Identifier: Apache-2.0
// rarm eval: the reward-quality benchmark. For each task a reference and sets of successful and failed
// rollouts (videos only) are scored, and VOC, reversed VOC, the failure/success reward ratio, success AUC,
// reward-hacking probes and robustness to perturbations are reported as markdown, JSON and plots.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "benchmark_manifest.h"
#include "commands.h"
#include "evaluation.h"
#include "pipeline.h"
#include "plots.h"
#include "progress_bar.h"
#include "rarm/error.h"
#include "report.h"

namespace rarm::cli {
namespace {

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

std::vector<eval::Perturbation> parse_perturbations(const std::string& text) {
  if (text.empty()) return {};
  if (text == "all") return eval::all_perturbations();
  std::vector<eval::Perturbation> out;
  for (const std::string& name : split_list(text)) {
    bool found = false;
    for (eval::Perturbation p : eval::all_perturbations()) {
      if (name == eval::perturbation_name(p)) {
        out.push_back(p);
        found = true;
      }
    }
    if (!found) throw UsageError("unknown perturbation '" + name + "'");
  }
  return out;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw Error(ErrorCode::kIo, "cannot write " + path);
}

}  // namespace

int run_eval(const std::vector<std::string>& argv) {
  ArgParser parser("eval",
                   "Measures reward quality: scores success and failure rollouts against each task's\n"
                   "reference and reports VOC, reversed-video VOC, the failure/success reward ratio, success\n"
                   "AUC, reward-hacking probes and (with --perturb) robustness.",
                   "--benchmark MANIFEST | --reference REF --successes A,B,... --failures C,D,... [options]");
  add_reference_options(parser);
  parser.add_option("benchmark", "MANIFEST", "a benchmark set's manifest.json (rarm-sim benchmark)");
  parser.add_option("successes", "LIST", "comma-separated successful rollouts (with --reference)");
  parser.add_option("failures", "LIST", "comma-separated failed rollouts (with --reference)");
  parser.add_option("task", "NAME", "task name for --reference runs (default: task)");
  parser.add_option("modes", "LIST", "reward modes to compare, comma-separated (default binary)");
  parser.add_option("perturb", "LIST",
                    "also measure under perturbations: all, or a list of glare, colour-shift, occlusion, "
                    "warp, 2x-slower, 2x-faster, pauses");
  parser.add_flag("no-audit", "skip the reward-hacking probes");
  parser.add_option("score-every", "K", "score every K-th frame (default 1)");
  parser.add_option("out", "REPORT.md", "write the markdown tables here (they are printed either way)");
  parser.add_option("json", "REPORT.json", "write the results as JSON");
  parser.add_option("plots", "DIR", "write a success-vs-failure cumulative reward plot per task and mode");
  const ParsedArgs args = parser.parse(argv);
  if (args.help_requested()) {
    std::fputs(parser.help().c_str(), stdout);
    return 0;
  }

  std::vector<eval::RolloutSet> sets;
  if (args.has("benchmark")) {
    if (args.has("reference")) throw UsageError("give --benchmark or --reference, not both");
    sets = eval::read_benchmark_manifest(args.get("benchmark"));
  } else {
    sets.push_back({args.get("task", "task"), args.require("reference"), split_list(args.get("successes")),
                    split_list(args.get("failures"))});
    if (sets[0].successes.empty()) throw UsageError("--successes needs at least one rollout");
  }

  eval::EvalOptions options;
  options.modes.clear();
  for (const std::string& name : split_list(args.get("modes", "binary"))) {
    options.modes.push_back(parse_reward_mode(name));
  }
  options.perturbations = parse_perturbations(args.get("perturb"));
  options.audit = !args.has("no-audit");
  options.score_every = args.get_int("score-every", 1, 1);
  options.reference.frame_stride = args.get_int("stride", 0, 1);
  options.reference.slack = args.get_double("slack");
  if (args.has("slack-unit")) options.reference.slack_unit = parse_slack_unit(args.get("slack-unit"));
  options.n_threads = args.get_int("threads", 1, 1);
  ProgressBar bar("eval", "rollouts", !args.has("quiet"));
  options.progress = [&](int64_t done, int64_t total) { bar.update(done, total); };

  const auto model = load_model(args.get("model"));
  const std::vector<eval::TaskResult> results = eval::evaluate(model, sets, options);
  bar.finish();

  const std::string markdown = eval::markdown_report(results);
  std::fputs(markdown.c_str(), stdout);
  if (args.has("out")) write_text(args.get("out"), markdown);
  if (args.has("json")) write_text(args.get("json"), eval::json_report(results) + "\n");
  if (args.has("plots")) {
    std::filesystem::create_directories(args.get("plots"));
    for (const eval::TaskResult& task : results) {
      for (const eval::ModeResult& mode : task.modes) {
        std::vector<RewardCurve> curves;
        for (const eval::Curve& c : mode.curves) curves.push_back({c.cumulative_reward, c.success});
        const std::string name = task.task + "_" + reward_mode_name(mode.mode);
        write_reward_curves(args.get("plots") + "/" + name + ".png", curves,
                            task.task + ": cumulative " + reward_mode_name(mode.mode) + " reward");
      }
    }
  }
  return 0;
}

}  // namespace rarm::cli
