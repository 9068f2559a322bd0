// SPDX-License-Identifier: Apache-2.0
#include "pipeline.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <thread>
#include <utility>

#include "progress_bar.h"
#include "rarm/experimental/colour_match.h"
#include "rarm/experimental/focus.h"
#include "rarm/experimental/rebase.h"
#include "rarm/experimental/view_align.h"

namespace rarm::cli {

void add_reference_options(ArgParser& parser) {
  parser.add_option("reference", "REF", "the successful demonstration: a video file or a folder of images");
  parser.add_option("model", "PATH",
                    "model checkpoint (default: $RARM_MODEL, else the installed or source-tree default "
                    "model)");
  parser.add_option("stride", "S", "frames between consecutive frames of a clip (default: the model's)");
  parser.add_option("window-step", "N", "reference clips start every N frames (default 1)");
  parser.add_option("slack", "X", "slack of the confidence gate (default: the model's)");
  parser.add_option("slack-unit", "UNIT",
                    "unit of --slack: score, spread (multiples of the spread of the reference's self-scores) "
                    "or step (per clip, multiples of its self-score's drop to its adjacent clips; beyond the "
                    "paper); default: the model's",
                    {"score", "spread", "step"});
  parser.add_flag("focus",
                  "crop every frame, the reference's and the rollouts', to the square in which the demonstration "
                  "moves, no tighter than 3/4 of the frame's side, before the model sees it (beyond the paper; "
                  "default off)");
  parser.add_option("precision", "P",
                    "arithmetic of the linear layers: f32, or bf16 (CPUs with AVX512-BF16: about twice the GEMM "
                    "speed, scores within about 1e-2 of f32); default f32",
                    {"f32", "bf16"});
  parser.add_option("threads", "N", "threads to compute on (default: one per core)");
  parser.add_flag("accept-damaged-video",
                  "keep the frames of a video that decodes fewer frames than its container declares (truncated "
                  "or damaged) instead of refusing it (default off)");
  parser.add_flag("quiet", "no progress bars on stderr");
}

void add_rollout_options(ArgParser& parser) {
  parser.add_option("rollout", "ROLL", "the rollout to reward: a video file or a folder of images");
  add_scoring_options(parser);
}

void add_scoring_options(ArgParser& parser) {
  parser.add_option("mode", "MODE",
                    "reward mode: binary (the paper), delta, ungated or similarity (default binary)",
                    {"binary", "delta", "ungated", "similarity"});
  parser.add_option("score-every", "K", "score every K-th frame once a full clip exists (default 1)");
  add_matching_options(parser);
}

void add_matching_options(ArgParser& parser) {
  parser.add_option("track-pace", "P",
                    "follow the best match along the reference, for rollouts up to P times the reference's pace "
                    "(beyond the paper; default 0: off, each scored step's best match on its own)");
  parser.add_flag("match-colour",
                  "colour-match each rollout to the reference: the per-channel gain and offset that take its first "
                  "frame's colours to the reference's first frame's, fitted over what the demonstration keeps still; "
                  "none where that changes no level by 1 (beyond the paper; default off)");
  parser.add_flag("align-view",
                  "align each rollout to the reference's view: the perspective map that best lays its first frame "
                  "over the reference's where the demonstration keeps still, if that clearly improves their "
                  "correlation there; before --match-colour (beyond the paper; default off)");
  parser.add_flag("rebase-changes",
                  "show the model each rollout frame as the reference's first frame plus what changed since the "
                  "rollout's first frame, which cancels a change of appearance that stays for the whole episode; "
                  "after --align-view and --match-colour (beyond the paper; default off)");
}

GateOptions gate_options(const ParsedArgs& args) {
  GateOptions gate;
  gate.track_pace = args.get_double("track-pace").value_or(0.0);
  if (!(gate.track_pace >= 0) || !std::isfinite(gate.track_pace)) {
    throw UsageError("--track-pace must be a finite number >= 0");
  }
  return gate;
}

ReferenceSettings reference_settings(const ParsedArgs& args, bool require_path) {
  ReferenceSettings settings;
  settings.path = require_path ? args.require("reference") : args.get("reference");
  settings.model_path = args.get("model");
  settings.precision = precision(args);
  settings.options = reference_options(args);
  settings.read.accept_damaged = args.has("accept-damaged-video");
  settings.threads = thread_count(args);
  settings.quiet = args.has("quiet");
  return settings;
}

int thread_count(const ParsedArgs& args) {
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return args.get_int("threads", cores, 1);
}

ReferenceOptions reference_options(const ParsedArgs& args) {
  ReferenceOptions options;
  options.frame_stride = args.get_int("stride", 0, 1);
  options.window_step = args.get_int("window-step", 1, 1);
  options.slack = args.get_double("slack");
  if (args.has("slack-unit")) options.slack_unit = parse_slack_unit(args.get("slack-unit"));
  options.transforms = frame_transforms(args);
  return options;
}

std::vector<std::shared_ptr<const FrameTransform>> frame_transforms(const ParsedArgs& args) {
  std::vector<std::shared_ptr<const FrameTransform>> transforms = rollout_transforms(args);
  if (args.has("focus")) transforms.push_back(focus());  // last: it crops what the others left
  return transforms;
}

std::vector<std::shared_ptr<const FrameTransform>> rollout_transforms(const ParsedArgs& args) {
  std::vector<std::shared_ptr<const FrameTransform>> transforms;
  if (args.has("align-view")) transforms.push_back(view_alignment());  // before colour matching
  if (args.has("match-colour")) transforms.push_back(colour_matching());
  if (args.has("rebase-changes")) transforms.push_back(change_rebasing());
  return transforms;
}

RolloutSettings rollout_settings(const ParsedArgs& args) {
  RolloutSettings settings;
  settings.path = args.require("rollout");
  settings.options = session_options(args);
  return settings;
}

SessionOptions session_options(const ParsedArgs& args) {
  SessionOptions options;
  options.mode = parse_reward_mode(args.get("mode", "binary"));
  options.score_every = args.get_int("score-every", 1, 1);
  options.gate = gate_options(args);
  return options;
}

Precision precision(const ParsedArgs& args) {
  return args.get("precision", "f32") == "bf16" ? Precision::kBF16 : Precision::kF32;
}

std::shared_ptr<const Model> load_model(const std::string& path, Precision precision) {
  LoadOptions options;
  options.precision = precision;
  return Model::load(path.empty() ? Model::default_path() : path, options);
}

std::shared_ptr<const Reference> load_reference(const ReferenceSettings& settings, ThreadPool& pool) {
  auto model = load_model(settings.model_path, settings.precision);
  return encode_reference(settings, std::move(model), read_frames(settings.path, settings.read), pool);
}

std::shared_ptr<const Reference> encode_reference(const ReferenceSettings& settings,
                                                  std::shared_ptr<const Model> model,
                                                  const std::vector<Image>& frames, ThreadPool& pool) {
  ReferenceOptions options = settings.options;
  options.pool = &pool;
  options.progress = reference_progress_bars(static_cast<int64_t>(frames.size()), !settings.quiet);
  return Reference::from_frames(std::move(model), views_of(frames), options);
}

ProgressCallback reference_progress_bars(int64_t frame_count, bool show) {
  // The library counts frames encoded (1..N), then clips calibrated (N+1..N+M), against one total N+M.
  // The two phases differ in cost per item, so each gets its own bar, rate and ETA.
  struct Bars {
    explicit Bars(bool enabled) : show(enabled), encoding("reference", "frames", enabled) {}
    bool show;
    ProgressBar encoding;
    std::unique_ptr<ProgressBar> calibration;
  };
  auto bars = std::make_shared<Bars>(show);
  return [bars, frame_count](int64_t done, int64_t total) {
    if (!bars->calibration) {
      bars->encoding.update(std::min(done, frame_count), frame_count);
      if (done < frame_count) return;
      bars->encoding.finish();
      bars->calibration = std::make_unique<ProgressBar>("calibration", "clips", bars->show);
    }
    bars->calibration->update(done - frame_count, total - frame_count);
  };
}

std::vector<Step> score_rollout(const std::shared_ptr<const Reference>& reference,
                                const std::vector<Image>& frames, const RolloutSettings& settings,
                                ThreadPool& pool, bool quiet) {
  SessionOptions options = settings.options;
  options.pool = &pool;
  RewardSession session(reference, options);

  ProgressBar bar("rollout", "frames", !quiet);
  std::vector<Step> steps;
  steps.reserve(frames.size());
  for (const Image& frame : frames) {
    steps.push_back(session.push(frame.view()));
    bar.update(static_cast<int64_t>(steps.size()), static_cast<int64_t>(frames.size()));
  }
  return steps;
}

}  // namespace rarm::cli
