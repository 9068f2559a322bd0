// SPDX-License-Identifier: Apache-2.0
#include "transformed_comparator.h"

namespace rarm::eval {
namespace {

class TransformedScorer : public RolloutScorer {
 public:
  TransformedScorer(std::unique_ptr<RolloutScorer> inner, std::vector<std::vector<PreparedTransform>> prepared)
      : inner_(std::move(inner)), prepared_(std::move(prepared)) {}

  size_t reference_count() const override { return inner_->reference_count(); }
  const GateCalibration& calibration(size_t r) const override { return inner_->calibration(r); }
  const std::vector<float>& self_scores(size_t r) const override { return inner_->self_scores(r); }

  std::vector<std::vector<Step>> score_each(const std::vector<Image>& frames) const override {
    if (frames.empty()) return inner_->score_each(frames);  // the inner scorer names the problem
    std::vector<std::vector<Step>> out;
    for (size_t r = 0; r < prepared_.size(); ++r) {
      EpisodeTransforms episode(prepared_[r]);
      std::vector<Image> transformed;
      std::vector<uint8_t> buffer;
      for (size_t f = 0; f < frames.size(); ++f) {
        transformed.push_back(image_of(episode.apply(frames[f].view(), f == 0, buffer)));
      }
      out.push_back(std::move(inner_->score_each(transformed)[r]));
    }
    return out;
  }

 private:
  std::unique_ptr<RolloutScorer> inner_;
  std::vector<std::vector<PreparedTransform>> prepared_;  // per reference
};

}  // namespace

NamedComparator transformed_for_reference(NamedComparator inner,
                                          std::vector<std::shared_ptr<const FrameTransform>> transforms) {
  ScorerFactory calibrate = inner.calibrate;
  return {std::move(inner.name), [calibrate, transforms](const std::vector<const std::vector<Image>*>& references,
                                                         const ScoringOptions& options) {
            std::unique_ptr<RolloutScorer> scorer = calibrate(references, options);  // names an empty reference
            // A reference a transform cannot work with is refused here, at calibration, where the eval names its
            // video.
            std::vector<std::vector<PreparedTransform>> prepared;
            for (const std::vector<Image>* frames : references) {
              std::vector<FrameView> views;
              for (const Image& frame : *frames) views.push_back(frame.view());
              prepared.push_back(prepare_transforms(transforms, views));
            }
            return std::unique_ptr<RolloutScorer>(
                std::make_unique<TransformedScorer>(std::move(scorer), std::move(prepared)));
          }};
}

}  // namespace rarm::eval
