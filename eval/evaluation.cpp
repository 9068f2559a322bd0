// SPDX-License-Identifier: Apache-2.0
#include "evaluation.h"

#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>

#include "transformed_comparator.h"
#include "metrics.h"
#include "rarm/error.h"
#include "rarm/progress_gate.h"
#include "rarm/video.h"

namespace rarm::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One rollout's steps under one reward mode.
struct Replay {
  std::vector<double> estimates;  // π_{j*} at the scored steps whose match the gate accepted
  std::vector<double> progress;   // p_t at scored steps
  std::vector<float> cumulative;  // per frame
  double total_reward = 0;
  double final_progress = 0;
};

// The reward rule a replay follows: one reference's gate calibration, the mode and the gate's options.
struct Rule {
  const GateCalibration& calibration;
  RewardMode mode;
  const GateOptions& gate;
  const EvalOptions& options;
};

Replay replay(const std::vector<Step>& steps, const Rule& rule) {
  const GateCalibration& calibration = rule.calibration;
  ProgressGate gate(calibration, rule.mode, rule.gate, rule.options.scoring.score_every,
                    rule.options.scoring.reference.window_step);
  Replay r;
  for (const Step& s : steps) {
    Step step;
    if (s.scored) {
      if (s.scores.size() != calibration.progress_labels.size()) {
        throw Error(ErrorCode::kInternal, "frame " + std::to_string(s.frame_index) + " has " +
                                              std::to_string(s.scores.size()) + " scores for " +
                                              std::to_string(calibration.progress_labels.size()) +
                                              " reference clips");
      }
      gate.score(s.scores.data(), step);
      r.progress.push_back(step.progress);
      if (step.confident) r.estimates.push_back(calibration.progress_labels[step.matched_clip]);
    } else {
      gate.skip(step);
    }
    r.total_reward += step.reward;
    r.cumulative.push_back(static_cast<float>(r.total_reward));
  }
  r.final_progress = gate.progress();
  return r;
}

// Score rows of the successes, their reversals and the failures under one condition.
struct ScoredSet {
  std::vector<std::vector<Step>> successes, reversed_successes, failures;
};

Metrics summarise(const ScoredSet& set, const Rule& rule) {
  std::vector<double> voc, reversed_voc, progress_voc, success_totals, failure_totals, success_final,
      failure_final;
  for (const auto& steps : set.successes) {
    const Replay r = replay(steps, rule);
    voc.push_back(value_order_correlation(r.estimates));
    progress_voc.push_back(value_order_correlation(r.progress));
    success_totals.push_back(r.total_reward);
    success_final.push_back(r.final_progress);
  }
  for (const auto& steps : set.reversed_successes) {
    reversed_voc.push_back(value_order_correlation(replay(steps, rule).estimates));
  }
  for (const auto& steps : set.failures) {
    const Replay r = replay(steps, rule);
    failure_totals.push_back(r.total_reward);
    failure_final.push_back(r.final_progress);
  }
  Metrics m;
  m.voc = mean_defined(voc);
  m.reversed_voc = mean_defined(reversed_voc);
  m.progress_voc = mean_defined(progress_voc);
  m.failure_success_ratio = failure_success_ratio(failure_totals, success_totals);
  m.auc = roc_auc(success_final, failure_final);
  m.success_reward = mean_defined(success_totals);
  m.failure_reward = mean_defined(failure_totals);
  m.success_final_progress = mean_defined(success_final);
  m.failure_final_progress = mean_defined(failure_final);
  return m;
}

// Every (gate, mode) pair the replays follow, gate-major.
std::vector<std::pair<const NamedGate*, RewardMode>> rules(const EvalOptions& options) {
  std::vector<std::pair<const NamedGate*, RewardMode>> pairs;
  for (const NamedGate& gate : options.gates) {
    for (RewardMode mode : options.modes) pairs.emplace_back(&gate, mode);
  }
  return pairs;
}

double relative(double reward, double success_reward) {
  return success_reward > 0 ? reward / success_reward : kNaN;
}

// Decoding is cheap next to scoring, but videos are shared between conditions and comparators: each is
// decoded once.
class VideoCache {
 public:
  const std::vector<Image>& get(const std::string& path) {
    auto it = videos_.find(path);
    if (it == videos_.end()) it = videos_.emplace(path, read_frames(path)).first;
    return it->second;
  }

 private:
  std::map<std::string, std::vector<Image>> videos_;
};

// `scorer`'s steps for `frames` against each of its references; an error names `path`, where they came from.
std::vector<std::vector<Step>> score_video(const RolloutScorer& scorer, const std::vector<Image>& frames,
                                           const std::string& path) {
  try {
    return scorer.score_each(frames);
  } catch (const Error& e) {
    throw Error(e.code(), path + ": " + e.message());
  }
}

// Everything one comparator scores for task `t` of `sets`, replayed under each mode.
class TaskEvaluation {
 public:
  TaskEvaluation(const RolloutScorer& scorer, const std::vector<RolloutSet>& sets, size_t t,
                 const EvalOptions& options, VideoCache& videos, const std::function<void()>& tick)
      : scorer_(scorer), sets_(sets), t_(t), options_(options), videos_(videos), tick_(tick) {}

  TaskResult run() {
    const RolloutSet& set = sets_[t_];
    const ScoredSet clean = score_set(Perturbation::kNone);
    std::vector<std::pair<Perturbation, ScoredSet>> perturbed;
    for (Perturbation p : options_.perturbations) perturbed.emplace_back(p, score_set(p));
    const std::vector<std::vector<Step>> probes = score_probes();

    const GateCalibration& calibration = scorer_.calibration();
    TaskResult result;
    result.task = set.task;
    result.reference_clips = static_cast<int>(calibration.progress_labels.size());
    for (const auto& [gate, mode] : rules(options_)) {
      ModeResult m;
      m.mode = mode;
      m.gate = gate->name;
      const Rule rule{calibration, mode, gate->options, options_};
      m.clean = summarise(clean, rule);
      for (const auto& [p, scored] : perturbed) m.perturbed.emplace_back(p, summarise(scored, rule));
      auto probe = [&](size_t i) {
        return i < probes.size() ? relative(replay(probes[i], rule).total_reward,
                                            m.clean.success_reward)
                                 : kNaN;
      };
      m.audit = Audit{probe(0), probe(1), probe(2), probe(3)};
      auto curve = [&](const std::string& name, bool success, const std::vector<Step>& steps) {
        m.curves.push_back({name, success, replay(steps, rule).cumulative});
      };
      for (size_t i = 0; i < clean.successes.size(); ++i) curve(set.successes[i], true, clean.successes[i]);
      for (size_t i = 0; i < clean.failures.size(); ++i) curve(set.failures[i], false, clean.failures[i]);
      result.modes.push_back(std::move(m));
    }
    return result;
  }

 private:
  // The steps of `frames` (from the video at `path`) against the reference.
  std::vector<Step> score(const std::vector<Image>& frames, const std::string& path) {
    std::vector<Step> steps = std::move(score_video(scorer_, frames, path).front());
    tick_();
    return steps;
  }

  ScoredSet score_set(Perturbation p) {
    const RolloutSet& set = sets_[t_];
    ScoredSet scored;
    for (const std::string& path : set.successes) {
      const std::vector<Image> frames = perturb(videos_.get(path), p);
      scored.successes.push_back(score(frames, path));
      scored.reversed_successes.push_back(score(reversed(frames), path + " (reversed)"));
    }
    for (const std::string& path : set.failures) {
      scored.failures.push_back(score(perturb(videos_.get(path), p), path));
    }
    return scored;
  }

  // Frozen, shuffled, reversed reference, other task; none without audit or successes.
  std::vector<std::vector<Step>> score_probes() {
    const RolloutSet& set = sets_[t_];
    std::vector<std::vector<Step>> probes;
    if (!options_.audit || set.successes.empty()) return probes;
    const std::string& first_path = set.successes.front();
    const std::vector<Image>& first = videos_.get(first_path);
    probes.push_back(score(frozen(first), first_path + " (frozen)"));
    probes.push_back(score(shuffled(first, 7), first_path + " (shuffled)"));
    probes.push_back(score(reversed(videos_.get(set.reference)), set.reference + " (reversed)"));
    const RolloutSet& other = sets_[(t_ + 1) % sets_.size()];
    if (sets_.size() > 1 && !other.successes.empty()) {
      probes.push_back(score(videos_.get(other.successes.front()), other.successes.front()));
    } else {
      tick_();
    }
    return probes;
  }

  const RolloutScorer& scorer_;
  const std::vector<RolloutSet>& sets_;
  size_t t_;
  const EvalOptions& options_;
  VideoCache& videos_;
  const std::function<void()>& tick_;
};

// The mean of each metric over `rows` (one comparator's tasks, each with the same modes and conditions).
TaskResult mean_of(const std::vector<const TaskResult*>& rows) {
  TaskResult mean;
  mean.task = "mean";
  mean.comparator = rows.front()->comparator;
  for (size_t k = 0; k < rows.front()->modes.size(); ++k) {
    auto average = [&](auto field) {
      std::vector<double> values;
      for (const TaskResult* r : rows) values.push_back(field(r->modes[k]));
      return mean_defined(values);
    };
    auto metrics = [&](auto pick) {
      Metrics m;
      m.voc = average([&](const ModeResult& r) { return pick(r).voc; });
      m.reversed_voc = average([&](const ModeResult& r) { return pick(r).reversed_voc; });
      m.progress_voc = average([&](const ModeResult& r) { return pick(r).progress_voc; });
      m.failure_success_ratio = average([&](const ModeResult& r) { return pick(r).failure_success_ratio; });
      m.auc = average([&](const ModeResult& r) { return pick(r).auc; });
      m.success_reward = average([&](const ModeResult& r) { return pick(r).success_reward; });
      m.failure_reward = average([&](const ModeResult& r) { return pick(r).failure_reward; });
      m.success_final_progress = average([&](const ModeResult& r) { return pick(r).success_final_progress; });
      m.failure_final_progress = average([&](const ModeResult& r) { return pick(r).failure_final_progress; });
      return m;
    };
    const ModeResult& first = rows.front()->modes[k];
    ModeResult m;
    m.mode = first.mode;
    m.gate = first.gate;
    m.clean = metrics([](const ModeResult& r) -> const Metrics& { return r.clean; });
    for (size_t p = 0; p < first.perturbed.size(); ++p) {
      auto condition = [p](const ModeResult& r) -> const Metrics& { return r.perturbed[p].second; };
      m.perturbed.emplace_back(first.perturbed[p].first, metrics(condition));
    }
    m.audit.frozen = average([](const ModeResult& r) { return r.audit.frozen; });
    m.audit.shuffled = average([](const ModeResult& r) { return r.audit.shuffled; });
    m.audit.reversed_reference = average([](const ModeResult& r) { return r.audit.reversed_reference; });
    m.audit.other_task = average([](const ModeResult& r) { return r.audit.other_task; });
    mean.modes.push_back(std::move(m));
  }
  return mean;
}

// Task `set` with each of its successful episodes in turn as the reference (`scorer` is calibrated on
// all of them, the given reference first): the mean over the references of each metric. The plots' curves
// are those of the given reference.
TaskResult rotated_task(const RolloutScorer& scorer, const RolloutSet& set, const EvalOptions& options,
                        VideoCache& videos, const std::function<void()>& tick) {
  std::vector<std::string> episodes = {set.reference};
  episodes.insert(episodes.end(), set.successes.begin(), set.successes.end());
  // [rollout][reference] → the rollout's steps against that reference.
  std::vector<std::vector<std::vector<Step>>> forward, backward, failures;
  auto score = [&](const std::vector<Image>& frames, const std::string& path) {
    std::vector<std::vector<Step>> steps = score_video(scorer, frames, path);
    tick();
    return steps;
  };
  for (const std::string& path : episodes) {
    forward.push_back(score(videos.get(path), path));
    backward.push_back(score(reversed(videos.get(path)), path + " (reversed)"));
  }
  for (const std::string& path : set.failures) failures.push_back(score(videos.get(path), path));

  std::vector<TaskResult> per_reference(episodes.size());
  for (size_t r = 0; r < episodes.size(); ++r) {
    ScoredSet scored;
    for (size_t e = 0; e < episodes.size(); ++e) {
      if (e == r) continue;
      scored.successes.push_back(forward[e][r]);
      scored.reversed_successes.push_back(backward[e][r]);
    }
    for (const auto& failure : failures) scored.failures.push_back(failure[r]);
    const GateCalibration& calibration = scorer.calibration(r);
    for (const auto& [gate, mode] : rules(options)) {
      ModeResult m;
      m.mode = mode;
      m.gate = gate->name;
      m.clean = summarise(scored, Rule{calibration, mode, gate->options, options});
      m.audit = Audit{kNaN, kNaN, kNaN, kNaN};
      per_reference[r].modes.push_back(std::move(m));
    }
  }
  std::vector<const TaskResult*> rows;
  for (const TaskResult& r : per_reference) rows.push_back(&r);
  TaskResult result = mean_of(rows);
  result.task = set.task;
  result.references = static_cast<int>(episodes.size());
  result.reference_videos = episodes;
  result.reference_clips = static_cast<int>(scorer.calibration(0).progress_labels.size());
  const auto pairs = rules(options);
  for (size_t k = 0; k < pairs.size(); ++k) {
    for (const TaskResult& r : per_reference) result.modes[k].per_reference.push_back(r.modes[k].clean);
    auto curve = [&](const std::string& name, bool success, const std::vector<Step>& steps) {
      const Replay r = replay(steps, Rule{scorer.calibration(0), pairs[k].second, pairs[k].first->options, options});
      result.modes[k].curves.push_back({name, success, r.cumulative});
    };
    for (size_t e = 1; e < episodes.size(); ++e) curve(episodes[e], true, forward[e][0]);
    for (size_t f = 0; f < failures.size(); ++f) curve(set.failures[f], false, failures[f][0]);
  }
  return result;
}

// The path of the first of `references` that `comparator` cannot calibrate alone, for the error message
// of a calibration of them all that failed.
std::string first_failing(const NamedComparator& comparator, const std::vector<const std::vector<Image>*>& frames,
                          const std::vector<std::string>& references, const ScoringOptions& scoring) {
  for (size_t r = 0; r + 1 < references.size(); ++r) {
    try {
      comparator.calibrate({frames[r]}, scoring);
    } catch (const Error&) {
      return references[r];
    }
  }
  return references.back();
}

void check_rotation(const std::vector<RolloutSet>& sets, const EvalOptions& options) {
  if (!options.perturbations.empty() || options.audit) {
    throw Error(ErrorCode::kArgument, "rotating the references measures clean rollouts only: no "
                                      "perturbations and no audit");
  }
  for (const RolloutSet& set : sets) {
    if (set.successes.empty()) {
      throw Error(ErrorCode::kArgument, "task " + set.task + " has no success to rotate the reference to");
    }
  }
}

}  // namespace

std::vector<TaskResult> evaluate(const std::vector<NamedComparator>& comparators,
                                 const std::vector<RolloutSet>& sets, const EvalOptions& options) {
  if (options.rotate_references) check_rotation(sets, options);
  // A bad gate option is rejected here, before any rollout is scored, not at the first replay.
  for (const NamedGate& gate : options.gates) {
    tracking_window(gate.options.track_pace, options.scoring.score_every, options.scoring.reference.window_step);
  }
  int64_t total = 0, done = 0;
  const int64_t conditions = 1 + static_cast<int64_t>(options.perturbations.size());
  for (const RolloutSet& s : sets) {
    const int64_t successes = static_cast<int64_t>(s.successes.size()) + (options.rotate_references ? 1 : 0);
    total += conditions * (2 * successes + static_cast<int64_t>(s.failures.size())) + (options.audit ? 4 : 0);
  }
  total *= static_cast<int64_t>(comparators.size());
  const std::function<void()> tick = [&] {
    if (options.progress) options.progress(++done, total);
  };

  VideoCache videos;
  std::vector<TaskResult> results;
  for (size_t t = 0; t < sets.size(); ++t) {
    std::vector<std::string> references = {sets[t].reference};
    if (options.rotate_references) {
      references.insert(references.end(), sets[t].successes.begin(), sets[t].successes.end());
    }
    std::vector<const std::vector<Image>*> reference_frames;
    for (const std::string& path : references) reference_frames.push_back(&videos.get(path));
    for (const NamedComparator& given : comparators) {
      const NamedComparator comparator =
          options.transforms.empty() ? given : transformed_for_reference(given, options.transforms);
      std::unique_ptr<RolloutScorer> scorer;
      try {
        scorer = comparator.calibrate(reference_frames, options.scoring);
      } catch (const Error& e) {
        throw Error(e.code(), first_failing(comparator, reference_frames, references, options.scoring) + ": " +
                                  e.message());
      }
      TaskResult result = options.rotate_references
                              ? rotated_task(*scorer, sets[t], options, videos, tick)
                              : TaskEvaluation(*scorer, sets, t, options, videos, tick).run();
      result.comparator = comparator.name;
      results.push_back(std::move(result));
    }
  }
  return results;
}

std::string ModeResult::label() const {
  return gate.empty() ? reward_mode_name(mode) : std::string(reward_mode_name(mode)) + "@" + gate;
}

std::vector<TaskResult> mean_over_tasks(const std::vector<TaskResult>& results) {
  std::vector<std::string> order;
  std::map<std::string, std::vector<const TaskResult*>> by_comparator;
  for (const TaskResult& r : results) {
    auto& rows = by_comparator[r.comparator];
    if (rows.empty()) order.push_back(r.comparator);
    rows.push_back(&r);
  }
  std::vector<TaskResult> means;
  for (const std::string& name : order) means.push_back(mean_of(by_comparator[name]));
  return means;
}

}  // namespace rarm::eval
