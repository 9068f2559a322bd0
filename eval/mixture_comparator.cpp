// SPDX-License-Identifier: Apache-2.0
#include "mixture_comparator.h"

#include <string>

#include "rarm/error.h"

namespace rarm::eval {
namespace {

// A member's scores count in units of its spread; a reference of one clip has none, and counts as 1.
float unit_of(const GateCalibration& calibration) {
  return calibration.score_spread > 0.0f ? calibration.score_spread : 1.0f;
}

class MixtureScorer : public RolloutScorer {
 public:
  MixtureScorer(std::vector<std::unique_ptr<RolloutScorer>> members, const ScoringOptions& options,
                const ModelConfig& like)
      : members_(std::move(members)) {
    const RolloutScorer& first = *members_.front();
    for (size_t r = 0; r < first.reference_count(); ++r) {
      const size_t clips = first.calibration(r).progress_labels.size();
      std::vector<float> mixed(clips * clips, 0.0f);
      std::vector<float>& units = units_.emplace_back();
      for (const auto& member : members_) {
        if (member->calibration(r).progress_labels.size() != clips) {
          throw Error(ErrorCode::kArgument, "mixture members cut " + std::to_string(clips) + " and " +
                                                std::to_string(member->calibration(r).progress_labels.size()) +
                                                " clips of reference " + std::to_string(r));
        }
        units.push_back(unit_of(member->calibration(r)));
        add_scaled(member->self_scores(r), units.back(), mixed);
      }
      calibrations_.push_back(calibrate_gate(mixed, static_cast<int>(clips),
                                             options.reference.slack.value_or(like.gate_slack),
                                             options.reference.slack_unit.value_or(like.gate_slack_unit)));
      self_scores_.push_back(std::move(mixed));
    }
  }

  size_t reference_count() const override { return calibrations_.size(); }
  const GateCalibration& calibration(size_t r) const override { return calibrations_.at(r); }
  const std::vector<float>& self_scores(size_t r) const override { return self_scores_.at(r); }

  std::vector<std::vector<Step>> score_each(const std::vector<Image>& frames) const override {
    std::vector<std::vector<std::vector<Step>>> scored;  // member, reference, frame
    for (const auto& member : members_) scored.push_back(member->score_each(frames));
    std::vector<std::vector<Step>> out;
    for (size_t r = 0; r < calibrations_.size(); ++r) {
      ProgressGate gate(calibrations_[r].progress_labels, calibrations_[r].thresholds, RewardMode::kBinary);
      std::vector<Step>& steps = out.emplace_back(scored.front()[r].size());
      for (size_t t = 0; t < steps.size(); ++t) {
        Step& step = steps[t];
        step.frame_index = static_cast<int64_t>(t);
        const bool due = scored.front()[r][t].scored;
        step.scores.assign(due ? calibrations_[r].progress_labels.size() : 0, 0.0f);
        for (size_t k = 0; k < members_.size(); ++k) {
          const Step& member_step = scored[k][r][t];
          if (member_step.scored != due || member_step.scores.size() != step.scores.size()) {
            throw Error(ErrorCode::kArgument, "mixture members score frame " + std::to_string(t) +
                                                  " differently (do their clip lengths or strides differ?)");
          }
          add_scaled(member_step.scores, units_[r][k], step.scores);
        }
        if (due) {
          gate.score(step.scores.data(), step);
        } else {
          gate.skip(step);
        }
      }
    }
    return out;
  }

 private:
  // sum += scores / unit / members: the mean of the members' scores, each in its own units.
  void add_scaled(const std::vector<float>& scores, float unit, std::vector<float>& sum) const {
    const float scale = 1.0f / (unit * static_cast<float>(members_.size()));
    for (size_t i = 0; i < sum.size(); ++i) sum[i] += scores[i] * scale;
  }

  std::vector<std::unique_ptr<RolloutScorer>> members_;
  std::vector<std::vector<float>> units_;  // reference, member
  std::vector<GateCalibration> calibrations_;
  std::vector<std::vector<float>> self_scores_;
};

}  // namespace

NamedComparator mixture_comparator(std::string name, std::vector<NamedComparator> members, const ModelConfig& like) {
  if (members.size() < 2) {
    throw Error(ErrorCode::kArgument,
                "a mixture needs at least two comparators, got " + std::to_string(members.size()));
  }
  auto calibrate = [members = std::move(members), like](const std::vector<const std::vector<Image>*>& references,
                                                         const ScoringOptions& options) {
    std::vector<std::unique_ptr<RolloutScorer>> scorers;
    for (const NamedComparator& member : members) scorers.push_back(member.calibrate(references, options));
    return std::unique_ptr<RolloutScorer>(std::make_unique<MixtureScorer>(std::move(scorers), options, like));
  };
  return {std::move(name), std::move(calibrate)};
}

}  // namespace rarm::eval
