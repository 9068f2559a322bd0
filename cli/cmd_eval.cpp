// SPDX-License-Identifier: Apache-2.0
// rarm eval: the reward-quality benchmark. For each task a reference and sets of successful and failed
// rollouts (videos only) are scored by the model and by baselines beside it, and VOC, reversed VOC, the
// failure/success reward ratio, success AUC, reward-hacking probes and robustness to perturbations are
// reported as markdown, JSON and plots.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>

#include "benchmark_manifest.h"
#include "commands.h"
#include "comparator_spec.h"
#include "evaluation.h"
#include "model_comparator.h"
#include "pipeline.h"
#include "plots.h"
#include "progress_bar.h"
#include "rarm/error.h"
#include "report.h"

namespace rarm::cli {
namespace {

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

// The run's gate (--track-pace), then one per --compare-gates entry `track-pace=P`, named by the entry.
std::vector<eval::NamedGate> parse_gates(const GateOptions& base, const std::string& list) {
  constexpr const char* kKey = "track-pace=";
  std::vector<eval::NamedGate> gates = {{"", base}};
  for (const std::string& entry : split_list(list)) {
    const std::string text = entry.rfind(kKey, 0) == 0 ? entry.substr(std::string(kKey).size()) : "";
    char* parse_end = nullptr;
    const double pace = std::strtod(text.c_str(), &parse_end);
    if (text.empty() || *parse_end != '\0' || !std::isfinite(pace) || pace < 0) {
      throw UsageError("--compare-gates: '" + entry + "' is not track-pace=P with a finite P >= 0");
    }
    eval::NamedGate gate{entry, base};
    gate.options.track_pace = pace;
    gates.push_back(std::move(gate));
  }
  return gates;
}

std::string file_stem(const std::string& path) { return std::filesystem::path(path).stem().string(); }

// The model, then each of --baselines: "pixels", a checkpoint or a mixture, each named as the reports show it,
// pixels and mixtures at their own slack where one is given.
std::vector<eval::NamedComparator> comparators(const std::shared_ptr<const Model>& model, const std::string& list,
                                          Precision precision, std::optional<double> pixel_slack,
                                          SlackUnit pixel_slack_unit, std::optional<double> mixture_slack) {
  std::vector<eval::NamedComparator> out = {eval::model_comparator(file_stem(model->path()), model)};
  const std::vector<std::string> baselines = split_list(list);
  if (baselines.empty()) throw UsageError("--baselines needs pixels, checkpoint paths, mixtures or none");
  if (baselines == std::vector<std::string>{"none"}) return out;
  for (const std::string& baseline : baselines) {
    if (baseline == "none") throw UsageError("--baselines none cannot be combined with other baselines");
    eval::NamedComparator comparator = comparator_from_spec(baseline, *model, precision);
    const bool pixels = baseline == "pixels";
    const std::optional<double> slack = pixels ? pixel_slack : is_mixture(baseline) ? mixture_slack : std::nullopt;
    const SlackUnit unit = pixels ? pixel_slack_unit : SlackUnit::kSpread;
    out.push_back(slack ? with_slack(std::move(comparator), *slack, unit) : std::move(comparator));
  }
  std::set<std::string> names;
  for (const eval::NamedComparator& c : out) {
    if (!names.insert(c.name).second) {
      throw UsageError("two comparators would both be reported as '" + c.name +
                       "' (--model and --baselines need distinct file names)");
    }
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
                   "reference, with the model and with each baseline, and reports VOC, reversed-video VOC, the\n"
                   "failure/success reward ratio, success AUC, reward-hacking probes and (with --perturb)\n"
                   "robustness.",
                   "--benchmark MANIFEST | --reference REF --successes A,B,... --failures C,D,... [options]");
  add_reference_options(parser);
  parser.add_option("benchmark", "MANIFEST", "a benchmark set's manifest.json (rarm-sim benchmark)");
  parser.add_option("successes", "LIST", "comma-separated successful rollouts (with --reference)");
  parser.add_option("failures", "LIST", "comma-separated failed rollouts (with --reference)");
  parser.add_option("task", "NAME", "task name for --reference runs (default: task)");
  parser.add_option("baselines", "LIST",
                    "comparators to evaluate beside --model, comma-separated: pixels (downsampled-pixel clips "
                    "through the same gate), a checkpoint path, or A+B+... (the mean of those comparators' "
                    "scores, each in units of its spread); none for the model alone (default pixels)");
  parser.add_option("pixel-slack", "K",
                    "the pixel baseline's own slack in units of its score spread (rarm choose-slack --pixels), or "
                    "in --pixel-slack-unit; default: the slack the model gets");
  parser.add_option("pixel-slack-unit", "UNIT",
                    "unit of --pixel-slack: spread (default), score or step (as --slack-unit)",
                    {"score", "spread", "step"});
  parser.add_option("mixture-slack", "K",
                    "the mixtures' own slack in units of their score spread (rarm choose-slack --mixture); "
                    "default: the slack the model gets");
  parser.add_option("modes", "LIST", "reward modes to compare, comma-separated (default binary)");
  parser.add_option("perturb", "LIST",
                    "also measure under perturbations: all, or a list of glare, colour-shift, occlusion, "
                    "warp, 2x-slower, 2x-faster, pauses");
  parser.add_option("compare-gates", "LIST",
                    "also replay every mode under these gate settings, comma-separated, each track-pace=P, "
                    "reported as MODE@track-pace=P: e.g. track-pace=1,track-pace=2");
  parser.add_flag("no-audit", "skip the reward-hacking probes");
  parser.add_flag("rotate-references",
                  "each successful episode of a task in turn as the reference, the others its successes; "
                  "a task's metrics are the means over its references (clean rollouts only: needs --no-audit, "
                  "no --perturb)");
  parser.add_option("score-every", "K", "score every K-th frame (default 1)");
  add_matching_options(parser);
  parser.add_option("out", "REPORT.md", "write the markdown tables here (they are printed either way)");
  parser.add_option("json", "REPORT.json", "write the results as JSON");
  parser.add_option("plots", "DIR",
                    "write a success-vs-failure cumulative reward plot per task, comparator and mode");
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
  options.rotate_references = args.has("rotate-references");
  options.scoring.reference = reference_options(args);
  options.scoring.score_every = args.get_int("score-every", 1, 1);
  options.gates = parse_gates(gate_options(args), args.get("compare-gates"));
  // The model's references crop to their focus themselves; the other transforms map rollouts, for every
  // comparator.
  options.transforms = rollout_transforms(args);
  options.scoring.reference.transforms.clear();
  options.scoring.focus = args.has("focus");
  options.scoring.n_threads = thread_count(args);
  const auto model = load_model(args.get("model"), precision(args));
  const std::optional<double> pixel_slack = args.get_double("pixel-slack");
  if (pixel_slack && *pixel_slack < 0) throw UsageError("--pixel-slack must be >= 0");
  const std::optional<double> mixture_slack = args.get_double("mixture-slack");
  if (mixture_slack && *mixture_slack < 0) throw UsageError("--mixture-slack must be >= 0");
  if (args.has("pixel-slack-unit") && !pixel_slack) throw UsageError("--pixel-slack-unit needs --pixel-slack");
  const SlackUnit pixel_slack_unit = parse_slack_unit(args.get("pixel-slack-unit", "spread"));
  const std::vector<eval::NamedComparator> compared =
      comparators(model, args.get("baselines", "pixels"), precision(args), pixel_slack, pixel_slack_unit, mixture_slack);

  ProgressBar bar("eval", "rollouts", !args.has("quiet"));
  options.progress = [&](int64_t done, int64_t total) { bar.update(done, total); };
  const std::vector<eval::TaskResult> results = eval::evaluate(compared, sets, options);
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
        const std::string name = task.task + "_" + task.comparator + "_" + mode.label();
        write_reward_curves(args.get("plots") + "/" + name + ".png", curves,
                            task.task + ", " + task.comparator + ": cumulative " + reward_mode_name(mode.mode) +
                                " reward");
      }
    }
  }
  return 0;
}

}  // namespace rarm::cli
