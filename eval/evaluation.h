// SPDX-License-Identifier: Apache-2.0
// The reward-quality benchmark behind `rarm eval`: for each task a reference and sets of successful and
// failed rollouts (videos), scored by each comparator (comparator.h: the learned model, baselines),
// summarised by the metrics of metrics.h, under several reward modes, perturbations, and reward-hacking
// probes.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "comparator.h"
#include "perturbations.h"

namespace rarm::eval {

/// One task's videos (files or image folders).
struct RolloutSet {
  std::string task;
  std::string reference;
  std::vector<std::string> successes;
  std::vector<std::string> failures;
};

/// A gate setting the replays follow; `name` labels its results ("" for the first, the run's own setting).
struct NamedGate {
  std::string name;
  GateOptions options;
};

struct EvalOptions {
  /// Reward modes to report; the score rows are computed once and replayed under each mode.
  std::vector<RewardMode> modes = {RewardMode::kBinary};
  /// Perturbations to measure besides the clean rollouts.
  std::vector<Perturbation> perturbations;
  /// Run the reward-hacking probes (frozen, shuffled, reversed reference, another task's rollout).
  bool audit = true;
  /// Each successful episode of a task in turn is the reference (the given one, then each success), the
  /// task's other successful episodes its successes and the failures the same: a task's metrics are the
  /// means over its references, so that one reference's draw weighs less. Each rollout is scored against
  /// all references in one pass. Only for clean rollouts: no perturbations, no audit.
  bool rotate_references = false;
  ScoringOptions scoring;
  /// The gate settings (SessionOptions::gate) to replay each mode under: the score rows are the same for all,
  /// so they are computed once. By default one, the paper's rule.
  std::vector<NamedGate> gates = {NamedGate{}};
  /// Frame transforms every rollout goes through, prepared from each reference, before any comparator scores
  /// it, as a session on a Reference made with them treats it (transformed_comparator.h). With several
  /// references (rotation) each rollout is then scored once per reference. None by default.
  std::vector<std::shared_ptr<const FrameTransform>> transforms;
  /// Called with (rollouts done, rollouts total).
  ProgressCallback progress;
};

/// Metrics over one set of rollouts. NaN where a metric is undefined (e.g. the ratio when successes earned
/// no reward).
struct Metrics {
  /// Mean over the success rollouts of the VOC of the progress estimates π_{j*} at the scored steps whose
  /// match the gate accepted (every scored step in ungated mode); 0 for a rollout with fewer than two.
  double voc = 0;
  double reversed_voc = 0;        ///< the same of the success rollouts played backwards
  /// Mean VOC of the success rollouts' latched progress p_t: it never falls, so it is ≥ 0 whatever the
  /// matches, even backwards.
  double progress_voc = 0;
  double failure_success_ratio = 0;  ///< mean failure reward / mean success reward
  double auc = 0;                 ///< success detection from final progress
  double success_reward = 0;      ///< mean cumulative reward of successes
  double failure_reward = 0;
  double success_final_progress = 0;
  double failure_final_progress = 0;
};

/// Reward of each probe relative to the mean success reward (1 = as much as a real success).
struct Audit {
  double frozen = 0;
  double shuffled = 0;
  double reversed_reference = 0;
  double other_task = 0;
};

/// Cumulative reward over the frames of one rollout, for plots.
struct Curve {
  std::string name;
  bool success = false;
  std::vector<float> cumulative_reward;
};

struct ModeResult {
  RewardMode mode = RewardMode::kBinary;
  std::string gate;  ///< NamedGate::name
  /// The mode's name, then "@" and the gate's name where it has one (as the JSON report keys it).
  std::string label() const;
  Metrics clean;
  std::vector<std::pair<Perturbation, Metrics>> perturbed;
  Audit audit;
  std::vector<Curve> curves;  ///< clean rollouts
  /// With rotated references: each reference's clean metrics, in the order of TaskResult::reference_videos
  /// (`clean` is their mean).
  std::vector<Metrics> per_reference;
};

struct TaskResult {
  std::string task;
  std::string comparator;  ///< NamedComparator::name
  int reference_clips = 0;  ///< of the given reference
  int references = 1;       ///< how many references the metrics are the mean over
  std::vector<std::string> reference_videos;  ///< with rotated references: the given one, then each success
  std::vector<ModeResult> modes;
};

/// Runs the benchmark: one TaskResult per task and comparator, task by task, the comparators in their order.
/// Throws rarm::Error naming the video that cannot be read or the reference that cannot be calibrated, and
/// for `rotate_references` with perturbations, the audit or a task without successes.
std::vector<TaskResult> evaluate(const std::vector<NamedComparator>& comparators,
                                 const std::vector<RolloutSet>& sets, const EvalOptions& options);

/// Per comparator (in the order they first appear), the mean over its tasks of each metric (NaN entries
/// skipped), per mode, as a pseudo-task named "mean".
std::vector<TaskResult> mean_over_tasks(const std::vector<TaskResult>& results);

}  // namespace rarm::eval
