// SPDX-License-Identifier: Apache-2.0
#include "colour_matched_comparator.h"

#include "rarm/colour_match.h"

namespace rarm::eval {
namespace {

class ColourMatchedScorer : public RolloutScorer {
 public:
  ColourMatchedScorer(std::unique_ptr<RolloutScorer> inner, std::vector<ColourStats> reference_colours)
      : inner_(std::move(inner)), reference_colours_(std::move(reference_colours)) {}

  size_t reference_count() const override { return inner_->reference_count(); }
  const GateCalibration& calibration(size_t r) const override { return inner_->calibration(r); }
  const std::vector<float>& self_scores(size_t r) const override { return inner_->self_scores(r); }

  std::vector<std::vector<Step>> score_each(const std::vector<Image>& frames) const override {
    if (frames.empty()) return inner_->score_each(frames);  // the inner scorer names the problem
    const ColourStats rollout = colour_stats(frames.front().view());
    std::vector<std::vector<Step>> out;
    std::vector<uint8_t> buffer;
    for (size_t r = 0; r < reference_colours_.size(); ++r) {
      const ColourMatch match(rollout, reference_colours_[r], "the rollout's first frame",
                              "the reference's first frame");
      std::vector<Image> matched;
      for (const Image& frame : frames) {
        match.apply(frame.view(), buffer);
        matched.push_back(Image{frame.width, frame.height, buffer});
      }
      out.push_back(std::move(inner_->score_each(matched)[r]));
    }
    return out;
  }

 private:
  std::unique_ptr<RolloutScorer> inner_;
  std::vector<ColourStats> reference_colours_;
};

}  // namespace

Comparator colour_matched(Comparator inner) {
  ScorerFactory calibrate = inner.calibrate;
  return {std::move(inner.name),
          [calibrate](const std::vector<const std::vector<Image>*>& references, const ScoringOptions& options) {
            std::unique_ptr<RolloutScorer> scorer = calibrate(references, options);  // names an empty reference
            std::vector<ColourStats> colours;
            for (const std::vector<Image>* frames : references) {
              // A flat reference is refused here, at calibration, where the eval names its video.
              colours.push_back(colour_stats(frames->front().view()));
              check_colour_spread(colours.back(), "the reference's first frame");
            }
            return std::unique_ptr<RolloutScorer>(std::make_unique<ColourMatchedScorer>(std::move(scorer),
                                                                                        std::move(colours)));
          }};
}

}  // namespace rarm::eval
