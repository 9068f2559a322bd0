// SPDX-License-Identifier: Apache-2.0
#include "matched_comparator.h"

#include <optional>

#include "rarm/experimental/colour_match.h"
#include "rarm/experimental/view_align.h"

namespace rarm::eval {
namespace {

constexpr const char* kRolloutFrame = "the rollout's first frame";
constexpr const char* kReferenceFrame = "the reference's first frame";

// What the maps need of one reference: its view template and its first frame's colours.
struct ReferenceLook {
  std::optional<ViewTemplate> view;
  ColourStats colour;
};

class MatchedScorer : public RolloutScorer {
 public:
  MatchedScorer(std::unique_ptr<RolloutScorer> inner, RolloutMatching matching, std::vector<ReferenceLook> looks)
      : inner_(std::move(inner)), matching_(matching), looks_(std::move(looks)) {}

  size_t reference_count() const override { return inner_->reference_count(); }
  const GateCalibration& calibration(size_t r) const override { return inner_->calibration(r); }
  const std::vector<float>& self_scores(size_t r) const override { return inner_->self_scores(r); }

  std::vector<std::vector<Step>> score_each(const std::vector<Image>& frames) const override {
    if (frames.empty()) return inner_->score_each(frames);  // the inner scorer names the problem
    std::optional<AlignmentImage> rollout_view;
    if (matching_.align_view) rollout_view.emplace(frames.front().view());
    std::vector<std::vector<Step>> out;
    for (size_t r = 0; r < looks_.size(); ++r) {
      std::vector<Image> matched = frames;
      std::vector<uint8_t> buffer;
      if (rollout_view) {
        const ViewAlignment alignment(*rollout_view, *looks_[r].view, kRolloutFrame);
        if (alignment.moves()) {
          for (Image& frame : matched) {
            alignment.apply(frame.view(), buffer);
            frame.rgb.swap(buffer);
          }
        }
      }
      if (matching_.match_colour) {
        const ColourMatch match(colour_stats(matched.front().view()), looks_[r].colour, kRolloutFrame,
                                kReferenceFrame);
        for (Image& frame : matched) {
          match.apply(frame.view(), buffer);
          frame.rgb.swap(buffer);
        }
      }
      out.push_back(std::move(inner_->score_each(matched)[r]));
    }
    return out;
  }

 private:
  std::unique_ptr<RolloutScorer> inner_;
  RolloutMatching matching_;
  std::vector<ReferenceLook> looks_;
};

}  // namespace

NamedComparator matched_to_reference(NamedComparator inner, RolloutMatching matching) {
  ScorerFactory calibrate = inner.calibrate;
  return {std::move(inner.name), [calibrate, matching](const std::vector<const std::vector<Image>*>& references,
                                                       const ScoringOptions& options) {
            std::unique_ptr<RolloutScorer> scorer = calibrate(references, options);  // names an empty reference
            std::vector<ReferenceLook> looks;
            for (const std::vector<Image>* frames : references) {
              ReferenceLook look;
              look.colour = colour_stats(frames->front().view());
              // A reference that cannot be matched to is refused here, at calibration, where the eval names its
              // video.
              if (matching.match_colour) check_colour_spread(look.colour, kReferenceFrame);
              if (matching.align_view) {
                std::vector<FrameView> views;
                for (const Image& frame : *frames) views.push_back(frame.view());
                look.view.emplace(views);
                look.view->check_alignable();
              }
              looks.push_back(std::move(look));
            }
            return std::unique_ptr<RolloutScorer>(
                std::make_unique<MatchedScorer>(std::move(scorer), matching, std::move(looks)));
          }};
}

}  // namespace rarm::eval
