// SPDX-License-Identifier: Apache-2.0
// What `rarm eval` compares rollouts with, the learned model or a baseline, behind one interface: each gives
// score rows on RewardSession's schedule and a gate calibration per reference, so that replaying them under
// each reward mode and the metrics are the same code for every comparator.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "rarm/progress_gate.h"
#include "rarm/reference.h"
#include "rarm/session.h"
#include "rarm/video.h"

namespace rarm::eval {

/// How rollouts are scored, the same for every comparator.
struct ScoringOptions {
  ReferenceOptions reference;  ///< stride, window step and slack; unset fields: the model's defaults; no transforms
  /// The model comparator crops every frame, each reference's and the rollouts', to that reference's
  /// focus_window (rarm/experimental/focus.h), as a Reference made with focus() does; baselines see whole frames.
  bool focus = false;
  int score_every = 1;
  int n_threads = 1;
};

/// One or more references of a task, each calibrated: scores rollouts against all of them at once, so that
/// what a rollout needs for every reference (the model's frame encodings) is computed once.
class RolloutScorer {
 public:
  virtual ~RolloutScorer() = default;
  virtual size_t reference_count() const = 0;
  /// Reference r's gate calibration from its self-scores; one progress label per reference clip.
  virtual const GateCalibration& calibration(size_t r = 0) const = 0;
  /// Reference r's row-major self-score matrix g(r_j, r_k) (row = query clip j), which calibrated it.
  virtual const std::vector<float>& self_scores(size_t r) const = 0;
  /// Per reference, one Step per frame, as a binary-mode RewardSession with `keep_scores` gives them: a
  /// frame is scored where `is_scored_frame` says, and its Step holds the whole score row. Throws
  /// rarm::Error naming a bad frame.
  virtual std::vector<std::vector<Step>> score_each(const std::vector<Image>& frames) const = 0;
  /// The Steps against the first reference.
  std::vector<Step> score(const std::vector<Image>& frames) const { return score_each(frames).front(); }
};

/// Calibrates a RolloutScorer on one task's references (each a video's frames; at least one). Throws
/// rarm::Error for a reference too short for one clip or a bad option.
using ScorerFactory = std::function<std::unique_ptr<RolloutScorer>(
    const std::vector<const std::vector<Image>*>& references, const ScoringOptions&)>;

/// A comparator and the name reports show it under.
struct NamedComparator {
  std::string name;
  ScorerFactory calibrate;
};

}  // namespace rarm::eval
