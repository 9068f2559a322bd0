// SPDX-License-Identifier: Apache-2.0
#include "evaluation.h"

#include <cmath>
#include <limits>
#include <map>

#include "metrics.h"
#include "rarm/progress_gate.h"
#include "rarm/video.h"

namespace rarm::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One rollout's steps under one reward mode.
struct Replay {
  std::vector<double> progress;  // at scored steps
  std::vector<float> cumulative;  // per frame
  double total_reward = 0;
  double final_progress = 0;
};

Replay replay(const std::vector<Step>& steps, const Reference& reference, RewardMode mode) {
  ProgressGate gate(reference.progress_labels(), reference.thresholds(), mode);
  Replay r;
  for (const Step& s : steps) {
    Step step;
    if (s.scored) {
      gate.score(s.scores.data(), step);
      r.progress.push_back(step.progress);
    } else {
      gate.skip(step);
    }
    r.total_reward += step.reward;
    r.cumulative.push_back(static_cast<float>(r.total_reward));
  }
  r.final_progress = gate.progress();
  return r;
}

// Scores a rollout once (all score rows kept); modes are replayed from the rows.
class Scorer {
 public:
  Scorer(std::shared_ptr<const Reference> reference, const EvalOptions& options)
      : reference_(std::move(reference)) {
    session_options_.keep_scores = true;
    session_options_.score_every = options.score_every;
    session_options_.n_threads = options.n_threads;
  }
  std::vector<Step> score(const std::vector<Image>& frames) const {
    RewardSession session(reference_, session_options_);
    return session.push_all(views_of(frames));
  }
  const Reference& reference() const { return *reference_; }

 private:
  std::shared_ptr<const Reference> reference_;
  SessionOptions session_options_;
};

// Score rows of the successes, their reversals and the failures under one condition.
struct ScoredSet {
  std::vector<std::vector<Step>> successes, reversed_successes, failures;
};

Metrics summarise(const ScoredSet& set, const Reference& reference, RewardMode mode) {
  std::vector<double> voc, reversed_voc, success_totals, failure_totals, success_final, failure_final;
  for (const auto& steps : set.successes) {
    const Replay r = replay(steps, reference, mode);
    voc.push_back(value_order_correlation(r.progress));
    success_totals.push_back(r.total_reward);
    success_final.push_back(r.final_progress);
  }
  for (const auto& steps : set.reversed_successes) {
    reversed_voc.push_back(value_order_correlation(replay(steps, reference, mode).progress));
  }
  for (const auto& steps : set.failures) {
    const Replay r = replay(steps, reference, mode);
    failure_totals.push_back(r.total_reward);
    failure_final.push_back(r.final_progress);
  }
  Metrics m;
  m.voc = mean_defined(voc);
  m.reversed_voc = mean_defined(reversed_voc);
  m.failure_success_ratio = failure_success_ratio(failure_totals, success_totals);
  m.auc = roc_auc(success_final, failure_final);
  m.success_reward = mean_defined(success_totals);
  m.failure_reward = mean_defined(failure_totals);
  m.success_final_progress = mean_defined(success_final);
  m.failure_final_progress = mean_defined(failure_final);
  return m;
}

double relative(double reward, double success_reward) {
  return success_reward > 0 ? reward / success_reward : kNaN;
}

}  // namespace

std::vector<TaskResult> evaluate(std::shared_ptr<const Model> model, const std::vector<RolloutSet>& sets,
                                 const EvalOptions& options) {
  // Decoding is cheap next to scoring, but videos are shared between conditions: keep them decoded.
  std::map<std::string, std::vector<Image>> videos;
  auto video = [&](const std::string& path) -> const std::vector<Image>& {
    auto it = videos.find(path);
    if (it == videos.end()) it = videos.emplace(path, read_frames(path)).first;
    return it->second;
  };
  int64_t total = 0, done = 0;
  const int64_t conditions = 1 + static_cast<int64_t>(options.perturbations.size());
  for (const RolloutSet& s : sets) {
    total += conditions * (2 * static_cast<int64_t>(s.successes.size()) + s.failures.size()) +
             (options.audit ? 4 : 0);
  }
  auto tick = [&] {
    if (options.progress) options.progress(++done, total);
  };

  std::vector<TaskResult> results;
  for (size_t t = 0; t < sets.size(); ++t) {
    const RolloutSet& set = sets[t];
    ReferenceOptions ref_options = options.reference;
    ref_options.n_threads = options.n_threads;
    auto reference = Reference::from_file(model, set.reference, ref_options);
    const Scorer scorer(reference, options);

    auto score_set = [&](Perturbation p) {
      ScoredSet scored;
      for (const std::string& path : set.successes) {
        const std::vector<Image> frames = perturb(video(path), p);
        scored.successes.push_back(scorer.score(frames));
        tick();
        scored.reversed_successes.push_back(scorer.score(reversed(frames)));
        tick();
      }
      for (const std::string& path : set.failures) {
        scored.failures.push_back(scorer.score(perturb(video(path), p)));
        tick();
      }
      return scored;
    };
    const ScoredSet clean = score_set(Perturbation::kNone);
    std::vector<std::pair<Perturbation, ScoredSet>> perturbed;
    for (Perturbation p : options.perturbations) perturbed.emplace_back(p, score_set(p));

    std::vector<std::vector<Step>> probes;  // frozen, shuffled, reversed reference, other task
    if (options.audit && !set.successes.empty()) {
      const std::vector<Image>& first = video(set.successes.front());
      probes.push_back(scorer.score(frozen(first)));
      tick();
      probes.push_back(scorer.score(shuffled(first, 7)));
      tick();
      probes.push_back(scorer.score(reversed(video(set.reference))));
      tick();
      const RolloutSet& other = sets[(t + 1) % sets.size()];
      if (sets.size() > 1 && !other.successes.empty()) {
        probes.push_back(scorer.score(video(other.successes.front())));
      }
      tick();
    }

    TaskResult result;
    result.task = set.task;
    result.reference_clips = reference->clip_count();
    for (RewardMode mode : options.modes) {
      ModeResult m;
      m.mode = mode;
      m.clean = summarise(clean, *reference, mode);
      for (const auto& [p, scored] : perturbed) m.perturbed.emplace_back(p, summarise(scored, *reference, mode));
      auto probe = [&](size_t i) {
        return i < probes.size() ? relative(replay(probes[i], *reference, mode).total_reward,
                                            m.clean.success_reward)
                                 : kNaN;
      };
      m.audit = Audit{probe(0), probe(1), probe(2), probe(3)};
      for (size_t i = 0; i < clean.successes.size(); ++i) {
        m.curves.push_back({set.successes[i], true, replay(clean.successes[i], *reference, mode).cumulative});
      }
      for (size_t i = 0; i < clean.failures.size(); ++i) {
        m.curves.push_back({set.failures[i], false, replay(clean.failures[i], *reference, mode).cumulative});
      }
      result.modes.push_back(std::move(m));
    }
    results.push_back(std::move(result));
  }
  return results;
}

TaskResult mean_over_tasks(const std::vector<TaskResult>& results) {
  TaskResult mean;
  mean.task = "mean";
  if (results.empty()) return mean;
  for (size_t k = 0; k < results.front().modes.size(); ++k) {
    auto average = [&](auto field) {
      std::vector<double> values;
      for (const TaskResult& r : results) values.push_back(field(r.modes[k]));
      return mean_defined(values);
    };
    auto metrics = [&](auto pick) {
      Metrics m;
      m.voc = average([&](const ModeResult& r) { return pick(r).voc; });
      m.reversed_voc = average([&](const ModeResult& r) { return pick(r).reversed_voc; });
      m.failure_success_ratio = average([&](const ModeResult& r) { return pick(r).failure_success_ratio; });
      m.auc = average([&](const ModeResult& r) { return pick(r).auc; });
      m.success_reward = average([&](const ModeResult& r) { return pick(r).success_reward; });
      m.failure_reward = average([&](const ModeResult& r) { return pick(r).failure_reward; });
      m.success_final_progress = average([&](const ModeResult& r) { return pick(r).success_final_progress; });
      m.failure_final_progress = average([&](const ModeResult& r) { return pick(r).failure_final_progress; });
      return m;
    };
    ModeResult m;
    m.mode = results.front().modes[k].mode;
    m.clean = metrics([](const ModeResult& r) -> const Metrics& { return r.clean; });
    for (size_t p = 0; p < results.front().modes[k].perturbed.size(); ++p) {
      m.perturbed.emplace_back(results.front().modes[k].perturbed[p].first,
                               metrics([p](const ModeResult& r) -> const Metrics& { return r.perturbed[p].second; }));
    }
    m.audit.frozen = average([](const ModeResult& r) { return r.audit.frozen; });
    m.audit.shuffled = average([](const ModeResult& r) { return r.audit.shuffled; });
    m.audit.reversed_reference = average([](const ModeResult& r) { return r.audit.reversed_reference; });
    m.audit.other_task = average([](const ModeResult& r) { return r.audit.other_task; });
    mean.modes.push_back(std::move(m));
  }
  return mean;
}

}  // namespace rarm::eval
