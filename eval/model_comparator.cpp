// SPDX-License-Identifier: Apache-2.0
#include "model_comparator.h"

#include <algorithm>
#include <iterator>
#include <utility>

#include "rarm/experimental/focus.h"

namespace rarm::eval {
namespace {

// The pooled tokens of every frame cropped to `focus` (Model::encode_frames batches them).
std::vector<std::vector<float>> encode(const Model& model, const FocusWindow& focus,
                                       const std::vector<FrameView>& frames, ThreadPool& pool) {
  std::vector<FrameView> cropped;
  for (const FrameView& frame : frames) cropped.push_back(focus.crop(frame));
  return model.encode_frames(cropped, pool);
}

// A reference of frames cropped to the window they share (the whole frame without focus). Its frames are
// cropped here rather than by a focus() transform, so that sessions on it take the tokens the scorer encodes.
struct CroppedReference {
  std::shared_ptr<const Reference> reference;
  FocusWindow window;
};

class ModelScorer : public RolloutScorer {
 public:
  ModelScorer(std::vector<CroppedReference> references, const ScoringOptions& options)
      : references_(std::move(references)), pool_(options.n_threads) {
    for (const CroppedReference& r : references_) calibrations_.push_back(r.reference->calibration());
    session_options_.keep_scores = true;
    session_options_.score_every = options.score_every;
    session_options_.pool = &pool_;
  }

  size_t reference_count() const override { return references_.size(); }
  const GateCalibration& calibration(size_t r) const override { return calibrations_.at(r); }
  const std::vector<float>& self_scores(size_t r) const override {
    return references_.at(r).reference->self_scores();
  }

  // Each frame goes through the encoder once per focus window of the references (once when none focuses),
  // in batches as RewardSession::push_all encodes them.
  std::vector<std::vector<Step>> score_each(const std::vector<Image>& frames) const override {
    const std::vector<FrameView> views = views_of(frames);
    std::vector<std::pair<FocusWindow, std::vector<std::vector<float>>>> encodings;
    std::vector<std::vector<Step>> out;
    for (const CroppedReference& r : references_) {
      auto same_window = [&](const auto& e) { return e.first == r.window; };
      auto found = std::find_if(encodings.begin(), encodings.end(), same_window);
      if (found == encodings.end()) {
        encodings.emplace_back(r.window, encode(r.reference->model(), r.window, views, pool_));
        found = std::prev(encodings.end());
      }
      RewardSession session(r.reference, session_options_);
      std::vector<Step>& steps = out.emplace_back();
      for (const std::vector<float>& frame : found->second) steps.push_back(session.push_encoded(frame));
    }
    return out;
  }

 private:
  std::vector<CroppedReference> references_;
  std::vector<GateCalibration> calibrations_;
  mutable ThreadPool pool_;  // score_each is const but computes: one caller at a time, as eval runs it
  SessionOptions session_options_;
};

}  // namespace

NamedComparator model_comparator(std::string name, std::shared_ptr<const Model> model) {
  return {std::move(name),
          [model](const std::vector<const std::vector<Image>*>& references, const ScoringOptions& options) {
            ReferenceOptions reference_options = options.reference;
            reference_options.n_threads = options.n_threads;
            std::vector<CroppedReference> calibrated;
            for (const std::vector<Image>* frames : references) {
              std::vector<FrameView> views = views_of(*frames);
              const FocusWindow window = options.focus ? focus_window(ViewTemplate(views)) : FocusWindow{};
              for (FrameView& view : views) view = window.crop(view);
              calibrated.push_back({Reference::from_frames(model, views, reference_options), window});
            }
            return std::unique_ptr<RolloutScorer>(std::make_unique<ModelScorer>(std::move(calibrated), options));
          }};
}

}  // namespace rarm::eval
