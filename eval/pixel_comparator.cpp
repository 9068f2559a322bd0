// SPDX-License-Identifier: Apache-2.0
#include "pixel_comparator.h"

#include <memory>
#include <string>

#include "pixel_features.h"
#include "rarm/error.h"
#include "rarm/score_source.h"
#include "rarm/session.h"

namespace rarm::eval {
namespace {

void require(bool condition, const std::string& message) {
  if (!condition) throw Error(ErrorCode::kArgument, message);
}

// A view of `image` reads width × height × 3 bytes: refuse one that holds fewer (or more).
void require_whole(const Image& image) {
  require(image.width > 0 && image.height > 0 &&
              image.rgb.size() == static_cast<size_t>(image.width) * static_cast<size_t>(image.height) * 3,
          "the frame is " + std::to_string(image.width) + "×" + std::to_string(image.height) + " but holds " +
              std::to_string(image.rgb.size()) + " bytes");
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

// One reference's pixel clips and gate calibration, as a ScoreSource: a frame's encoding is its PixelFeature.
class PixelSource final : public ScoreSource {
 public:
  PixelSource(const std::vector<Image>& reference, const ModelConfig& like, const ReferenceOptions& options)
      : clip_length_(like.clip_length),
        stride_(options.frame_stride > 0 ? options.frame_stride : like.frame_stride),
        window_step_(options.window_step) {
    require(options.frame_stride >= 0, "frame_stride must be >= 0 (0 = the model's default), got " +
                                           std::to_string(options.frame_stride));
    require(window_step_ >= 1, "window_step must be >= 1, got " + std::to_string(window_step_));
    const int64_t span = static_cast<int64_t>(clip_length_ - 1) * stride_;
    const auto frame_count = static_cast<int64_t>(reference.size());
    require(frame_count > span, "the reference has " + std::to_string(frame_count) + " frames; a clip of " +
                                    std::to_string(clip_length_) + " frames at stride " + std::to_string(stride_) +
                                    " needs at least " + std::to_string(span + 1));

    const std::vector<PixelFeature> features = features_of(reference, "reference");
    std::vector<const PixelFeature*> frames;
    for (int64_t last = span; last < frame_count; last += window_step_) {
      frames.clear();
      for (int64_t f = last - span; f <= last; f += stride_) frames.push_back(&features[f]);
      clips_.push_back(pixel_clip(frames));
    }
    const int M = static_cast<int>(clips_.size());
    self_scores_.reserve(static_cast<size_t>(M) * M);
    std::vector<float> row;
    for (const PixelClip& query : clips_) {
      score_row(query, row);
      self_scores_.insert(self_scores_.end(), row.begin(), row.end());
    }
    calibration_ = calibrate_gate(self_scores_, M, options.slack.value_or(like.gate_slack),
                                  options.slack_unit.value_or(like.gate_slack_unit));
  }

  int clip_length() const override { return clip_length_; }
  int frame_stride() const override { return stride_; }
  int window_step() const override { return window_step_; }
  const GateCalibration& calibration() const override { return calibration_; }
  std::vector<float> encode(const FrameView& frame) const override { return pixel_feature(frame); }
  void score(const std::vector<const std::vector<float>*>& clip, std::vector<float>& row) const override {
    score_row(pixel_clip(clip), row);
  }

  const std::vector<float>& self_scores() const { return self_scores_; }

 private:
  void score_row(const PixelClip& query, std::vector<float>& row) const {
    row.clear();
    for (const PixelClip& clip : clips_) row.push_back(static_cast<float>(pixel_score(query, clip).total()));
  }

  int clip_length_;
  int stride_;
  int window_step_;
  std::vector<PixelClip> clips_;
  std::vector<float> self_scores_;
  GateCalibration calibration_;
};

// Scores rollouts through binary-mode RewardSessions on each reference's PixelSource, as a learned model's
// references are scored through sessions on them.
class PixelScorer : public RolloutScorer {
 public:
  PixelScorer(const std::vector<const std::vector<Image>*>& references, const ModelConfig& like,
              const ScoringOptions& options) {
    require(options.score_every >= 1, "score_every must be >= 1, got " + std::to_string(options.score_every));
    session_options_.score_every = options.score_every;
    session_options_.keep_scores = true;
    for (const std::vector<Image>* frames : references) {
      references_.push_back(std::make_shared<const PixelSource>(*frames, like, options.reference));
    }
  }

  size_t reference_count() const override { return references_.size(); }
  const GateCalibration& calibration(size_t r) const override { return references_.at(r)->calibration(); }
  const std::vector<float>& self_scores(size_t r) const override { return references_.at(r)->self_scores(); }

  std::vector<std::vector<Step>> score_each(const std::vector<Image>& frames) const override {
    std::vector<std::vector<Step>> out;
    for (const auto& reference : references_) {
      RewardSession session(reference, session_options_);
      std::vector<Step> steps;
      for (size_t f = 0; f < frames.size(); ++f) {
        try {
          require_whole(frames[f]);
          steps.push_back(session.push(frames[f].view()));
        } catch (const Error& e) {
          throw Error(e.code(), "rollout frame " + std::to_string(f) + ": " + e.message());
        }
      }
      out.push_back(std::move(steps));
    }
    return out;
  }

 private:
  SessionOptions session_options_;
  std::vector<std::shared_ptr<const PixelSource>> references_;
};

}  // namespace

std::shared_ptr<const ScoreSource> pixel_score_source(const std::vector<Image>& reference, const ModelConfig& like,
                                                      const ReferenceOptions& options) {
  return std::make_shared<const PixelSource>(reference, like, options);
}

NamedComparator pixel_comparator(const ModelConfig& like) {
  return {"pixels", [like](const std::vector<const std::vector<Image>*>& references, const ScoringOptions& options) {
            return std::unique_ptr<RolloutScorer>(std::make_unique<PixelScorer>(references, like, options));
          }};
}

}  // namespace rarm::eval
