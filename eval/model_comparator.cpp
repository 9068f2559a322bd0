// SPDX-License-Identifier: Apache-2.0
#include "model_comparator.h"

namespace rarm::eval {
namespace {

class ModelScorer : public RolloutScorer {
 public:
  ModelScorer(std::shared_ptr<const Reference> reference, const ScoringOptions& options)
      : reference_(std::move(reference)),
        calibration_{reference_->progress_labels(), reference_->self_max(), reference_->thresholds(),
                     reference_->slack(), reference_->score_spread()} {
    session_options_.keep_scores = true;
    session_options_.score_every = options.score_every;
    session_options_.n_threads = options.n_threads;
  }

  const GateCalibration& calibration() const override { return calibration_; }

  std::vector<Step> score(const std::vector<Image>& frames) const override {
    RewardSession session(reference_, session_options_);
    return session.push_all(views_of(frames));
  }

 private:
  std::shared_ptr<const Reference> reference_;
  GateCalibration calibration_;
  SessionOptions session_options_;
};

}  // namespace

Comparator model_comparator(std::string name, std::shared_ptr<const Model> model) {
  return {std::move(name), [model](const std::vector<Image>& reference, const ScoringOptions& options) {
            ReferenceOptions reference_options = options.reference;
            reference_options.n_threads = options.n_threads;
            return std::unique_ptr<RolloutScorer>(std::make_unique<ModelScorer>(
                Reference::from_frames(model, views_of(reference), reference_options), options));
          }};
}

}  // namespace rarm::eval
