// SPDX-License-Identifier: Apache-2.0
#include "pixel_comparator.h"

#include <string>

#include "pixel_features.h"
#include "rarm/error.h"

namespace rarm::eval {
namespace {

void require(bool condition, const std::string& message) {
  if (!condition) throw Error(ErrorCode::kArgument, message);
}

std::vector<PixelFeature> features_of(const std::vector<Image>& frames, const std::string& what) {
  std::vector<PixelFeature> features;
  for (size_t f = 0; f < frames.size(); ++f) {
    try {
      features.push_back(pixel_feature(frames[f]));
    } catch (const Error& e) {
      throw Error(e.code(), what + " frame " + std::to_string(f) + ": " + e.message());
    }
  }
  return features;
}

// One reference's pixel clips and gate calibration.
class PixelReference {
 public:
  PixelReference(const std::vector<Image>& reference, const ModelConfig& like, const ScoringOptions& options)
      : stride_(options.reference.frame_stride > 0 ? options.reference.frame_stride : like.frame_stride),
        span_(static_cast<int64_t>(like.clip_length - 1) * stride_),
        score_every_(options.score_every) {
    const ReferenceOptions& ref = options.reference;
    require(ref.frame_stride >= 0, "frame_stride must be >= 0 (0 = the model's default), got " +
                                       std::to_string(ref.frame_stride));
    require(ref.window_step >= 1, "window_step must be >= 1, got " + std::to_string(ref.window_step));
    require(score_every_ >= 1, "score_every must be >= 1, got " + std::to_string(score_every_));
    const auto frame_count = static_cast<int64_t>(reference.size());
    require(frame_count > span_, "the reference has " + std::to_string(frame_count) + " frames; a clip of " +
                                     std::to_string(like.clip_length) + " frames at stride " +
                                     std::to_string(stride_) + " needs at least " +
                                     std::to_string(span_ + 1));

    const std::vector<PixelFeature> features = features_of(reference, "reference");
    for (int64_t last = span_; last < frame_count; last += ref.window_step) {
      clips_.push_back(clip_ending_at(features, last));
    }
    const int M = static_cast<int>(clips_.size());
    self_scores_.reserve(static_cast<size_t>(M) * M);
    for (const PixelClip& query : clips_) {
      const std::vector<float> row = score_row(query);
      self_scores_.insert(self_scores_.end(), row.begin(), row.end());
    }
    calibration_ = calibrate_gate(self_scores_, M, ref.slack.value_or(like.gate_slack),
                                  ref.slack_unit.value_or(like.gate_slack_unit));
  }

  const GateCalibration& calibration() const { return calibration_; }
  const std::vector<float>& self_scores() const { return self_scores_; }

  std::vector<Step> score(const std::vector<PixelFeature>& features) const {
    ProgressGate gate(calibration_.progress_labels, calibration_.thresholds, RewardMode::kBinary);
    std::vector<Step> steps(features.size());
    for (size_t t = 0; t < steps.size(); ++t) {
      Step& step = steps[t];
      step.frame_index = static_cast<int64_t>(t);
      if (!is_scored_frame(step.frame_index, span_, score_every_)) {
        gate.skip(step);
        continue;
      }
      std::vector<float> row = score_row(clip_ending_at(features, step.frame_index));
      gate.score(row.data(), step);
      step.scores = std::move(row);
    }
    return steps;
  }

 private:
  // The clip (f_{last−(T−1)s}, …, f_last), as RewardSession and Reference cut them.
  PixelClip clip_ending_at(const std::vector<PixelFeature>& features, int64_t last) const {
    std::vector<const PixelFeature*> frames;
    for (int64_t f = last - span_; f <= last; f += stride_) frames.push_back(&features[f]);
    return pixel_clip(frames);
  }

  std::vector<float> score_row(const PixelClip& query) const {
    std::vector<float> row;
    row.reserve(clips_.size());
    for (const PixelClip& clip : clips_) row.push_back(static_cast<float>(pixel_score(query, clip).total()));
    return row;
  }

  int stride_;
  int64_t span_;
  int score_every_;
  std::vector<PixelClip> clips_;
  std::vector<float> self_scores_;
  GateCalibration calibration_;
};

class PixelScorer : public RolloutScorer {
 public:
  PixelScorer(const std::vector<const std::vector<Image>*>& references, const ModelConfig& like,
              const ScoringOptions& options) {
    for (const std::vector<Image>* frames : references) references_.emplace_back(*frames, like, options);
  }

  size_t reference_count() const override { return references_.size(); }
  const GateCalibration& calibration(size_t r) const override { return references_.at(r).calibration(); }
  const std::vector<float>& self_scores(size_t r) const override { return references_.at(r).self_scores(); }

  std::vector<std::vector<Step>> score_each(const std::vector<Image>& frames) const override {
    const std::vector<PixelFeature> features = features_of(frames, "rollout");
    std::vector<std::vector<Step>> out;
    for (const PixelReference& reference : references_) out.push_back(reference.score(features));
    return out;
  }

 private:
  std::vector<PixelReference> references_;
};

}  // namespace

Comparator pixel_comparator(const ModelConfig& like) {
  return {"pixels", [like](const std::vector<const std::vector<Image>*>& references, const ScoringOptions& options) {
            return std::unique_ptr<RolloutScorer>(std::make_unique<PixelScorer>(references, like, options));
          }};
}

}  // namespace rarm::eval
