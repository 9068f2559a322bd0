// SPDX-License-Identifier: Apache-2.0
// What the subcommands share: their common options, read and checked before any work starts; loading the
// model and the reference (with progress bars); scoring a rollout frame by frame.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "args.h"
#include "rarm/model.h"
#include "rarm/reference.h"
#include "rarm/session.h"
#include "rarm/thread_pool.h"
#include "rarm/video.h"

namespace rarm::cli {

/// --reference, --model, --stride, --window-step, --slack, --slack-unit, --precision, --threads, --quiet.
void add_reference_options(ArgParser& parser);
/// --rollout and add_scoring_options'.
void add_rollout_options(ArgParser& parser);
/// --mode, --score-every and add_matching_options'.
void add_scoring_options(ArgParser& parser);
/// --track-pace (the gate's option beyond the paper) and --match-colour, --align-view and --rebase-changes (the
/// frame transforms beyond the paper, which reference_options reads).
void add_matching_options(ArgParser& parser);
/// What --track-pace asks for (off by default). Throws UsageError for a malformed or negative value.
GateOptions gate_options(const ParsedArgs& args);

/// What add_reference_options' options ask for.
struct ReferenceSettings {
  std::string path;
  std::string model_path;  ///< empty: Model::default_path()
  Precision precision = Precision::kF32;
  ReferenceOptions options;  ///< without pool and progress callback
  ReadOptions read;          ///< also for the rollouts
  int threads = 1;
  bool quiet = false;
};
/// Throws UsageError for a malformed value, or for a missing --reference where `require_path` (else the path is
/// empty when --reference is not given).
ReferenceSettings reference_settings(const ParsedArgs& args, bool require_path = true);
/// What --threads asks for: at least 1, by default one per core. Throws UsageError for a malformed value.
int thread_count(const ParsedArgs& args);
/// What --stride, --window-step, --slack, --slack-unit and the frame transforms' flags ask for (no pool, no
/// progress callback).
/// Throws UsageError for a malformed value.
ReferenceOptions reference_options(const ParsedArgs& args);

/// The frame transforms --align-view, --match-colour, --rebase-changes and --focus ask for, in the order they
/// apply.
std::vector<std::shared_ptr<const FrameTransform>> frame_transforms(const ParsedArgs& args);
/// The same without focus: the transforms that map rollouts to the reference.
std::vector<std::shared_ptr<const FrameTransform>> rollout_transforms(const ParsedArgs& args);

/// What add_rollout_options' options ask for.
struct RolloutSettings {
  std::string path;
  SessionOptions options;  ///< without pool
};
/// Throws UsageError for a missing --rollout or a malformed value.
RolloutSettings rollout_settings(const ParsedArgs& args);
/// What add_scoring_options' options ask for (no pool). Throws UsageError for a malformed value.
SessionOptions session_options(const ParsedArgs& args);

/// The checkpoint at `path`, or at Model::default_path() when `path` is empty.
std::shared_ptr<const Model> load_model(const std::string& path, Precision precision = Precision::kF32);
/// What --precision asks for (default f32).
Precision precision(const ParsedArgs& args);

/// Loads the model, then encodes and calibrates the reference on `pool`.
std::shared_ptr<const Reference> load_reference(const ReferenceSettings& settings, ThreadPool& pool);
/// Encodes and calibrates `frames` as a reference on `pool` with `settings`' options (its path and model path
/// unused), showing progress bars unless `settings.quiet`.
std::shared_ptr<const Reference> encode_reference(const ReferenceSettings& settings,
                                                  std::shared_ptr<const Model> model,
                                                  const std::vector<Image>& frames, ThreadPool& pool);

/// ReferenceOptions::progress for encoding a reference of `frame_count` frames: a bar for the frames encoded, then
/// one for the clips calibrated; silent unless `show`. The bars end with the last copy of the callback.
ProgressCallback reference_progress_bars(int64_t frame_count, bool show);

/// Pushes the rollout's frames one at a time through a RewardSession on `pool`.
std::vector<Step> score_rollout(const std::shared_ptr<const Reference>& reference,
                                const std::vector<Image>& frames, const RolloutSettings& settings,
                                ThreadPool& pool, bool quiet);

}  // namespace rarm::cli
