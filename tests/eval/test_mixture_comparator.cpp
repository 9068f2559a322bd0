// SPDX-License-Identifier: Apache-2.0
// The mixture comparator of `rarm eval` on hand-made members (known self-scores and score rows) and on the
// pixel baseline mixed with itself.
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "mixture_comparator.h"
#include "testutil/moving_square.h"
#include "pixel_comparator.h"
#include "rarm/error.h"

namespace rarm::eval {
namespace {

// One reference of M clips with the given self-scores; frame t of any rollout gets rows[t] (empty: unscored).
class FixedScorer : public RolloutScorer {
 public:
  FixedScorer(std::vector<float> self_scores, int clips, std::vector<std::vector<float>> rows,
              const ScoringOptions& options)
      : self_scores_(std::move(self_scores)), rows_(std::move(rows)) {
    calibration_ = calibrate_gate(self_scores_, clips, options.reference.slack.value_or(0.0),
                                  options.reference.slack_unit.value_or(SlackUnit::kScore));
  }
  size_t reference_count() const override { return 1; }
  const GateCalibration& calibration(size_t) const override { return calibration_; }
  const std::vector<float>& self_scores(size_t) const override { return self_scores_; }
  std::vector<std::vector<Step>> score_each(const std::vector<Image>& frames) const override {
    std::vector<Step> steps(frames.size());
    for (size_t t = 0; t < steps.size(); ++t) {
      steps[t].frame_index = static_cast<int64_t>(t);
      steps[t].scored = !rows_[t].empty();
      steps[t].scores = rows_[t];
    }
    return {steps};
  }

 private:
  std::vector<float> self_scores_;
  std::vector<std::vector<float>> rows_;
  GateCalibration calibration_;
};

NamedComparator fixed(std::string name, std::vector<float> self_scores, int clips,
                      std::vector<std::vector<float>> rows) {
  return {std::move(name), [=](const std::vector<const std::vector<Image>*>&, const ScoringOptions& options) {
            return std::unique_ptr<RolloutScorer>(std::make_unique<FixedScorer>(self_scores, clips, rows, options));
          }};
}

ModelConfig slack_in_spreads(double slack) {
  ModelConfig like;
  like.gate_slack = slack;
  like.gate_slack_unit = SlackUnit::kSpread;
  return like;
}

// Member a: off-diagonal self-scores three 0s and three 2s (spread 1); member b: ten times a's scale plus 5
// (spread 10).
const std::vector<float> kSelfA = {4, 0, 0, 2, 4, 0, 2, 2, 4};
std::vector<float> scaled(const std::vector<float>& v, float scale, float offset) {
  std::vector<float> out;
  for (float x : v) out.push_back(x * scale + offset);
  return out;
}

TEST(MixtureComparator, AveragesTheMembersScoresEachInUnitsOfItsSpread) {
  // Frame 0 is not scored. At frame 1 a prefers clip 0 by 1 spread, b clip 2 by 3 spreads: b wins.
  const std::vector<std::vector<float>> rows_a = {{}, {3, 2, 2}, {0, 1, 4}};
  const std::vector<std::vector<float>> rows_b = {{}, {5, 5, 35}, {5, 15, 45}};
  const NamedComparator mix = mixture_comparator(
      "a+b", {fixed("a", kSelfA, 3, rows_a), fixed("b", scaled(kSelfA, 10, 5), 3, rows_b)}, slack_in_spreads(0.5));
  const std::vector<Image> frames(3);
  const auto scorer = mix.calibrate({&frames}, {});
  ASSERT_EQ(scorer->reference_count(), 1u);

  const GateCalibration& calibration = scorer->calibration(0);
  EXPECT_NEAR(calibration.score_spread, 1.0, 1e-6);  // both members' self-scores are 1 spread apart
  const std::vector<float> expected_self = scaled(kSelfA, 1.0f, 0.25f);  // (a/1 + (10a+5)/10)/2
  ASSERT_EQ(scorer->self_scores(0).size(), expected_self.size());
  for (size_t i = 0; i < expected_self.size(); ++i) EXPECT_NEAR(scorer->self_scores(0)[i], expected_self[i], 1e-6);
  for (float threshold : calibration.thresholds) EXPECT_NEAR(threshold, 4.25 - 0.5, 1e-6);

  const std::vector<Step> steps = scorer->score(frames);
  ASSERT_EQ(steps.size(), 3u);
  EXPECT_FALSE(steps[0].scored);
  EXPECT_EQ(steps[0].reward, 0.0f);
  ASSERT_TRUE(steps[1].scored);
  const std::vector<float> expected_row = {1.75f, 1.25f, 2.75f};  // ((3,2,2) + (0.5,0.5,3.5))/2
  ASSERT_EQ(steps[1].scores.size(), 3u);
  for (size_t j = 0; j < 3; ++j) EXPECT_NEAR(steps[1].scores[j], expected_row[j], 1e-6);
  EXPECT_EQ(steps[1].matched_clip, 2);
  EXPECT_FALSE(steps[1].confident);  // 2.75 < 3.75
  EXPECT_EQ(steps[2].matched_clip, 2);
  EXPECT_NEAR(steps[2].match_score, 4.25, 1e-6);  // (4 + 4.5)/2
  EXPECT_TRUE(steps[2].confident);
  EXPECT_EQ(steps[2].progress, 1.0f);
}

TEST(MixtureComparator, RefusesFewerThanTwoMembersAndMembersWithOtherClips) {
  EXPECT_THROW(mixture_comparator("a", {fixed("a", kSelfA, 3, {})}, ModelConfig{}), Error);
  const NamedComparator mix = mixture_comparator("a+c", {fixed("a", kSelfA, 3, {}), fixed("c", {1, 0, 0, 1}, 2, {})},
                                            ModelConfig{});
  const std::vector<Image> frames;
  try {
    mix.calibrate({&frames}, {});
    FAIL() << "members with 3 and 2 clips were mixed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("3 and 2 clips"), std::string::npos) << e.what();
  }
}

TEST(MixtureComparator, RefusesMembersThatScoreOtherFrames) {
  const std::vector<std::vector<float>> scored = {{}, {1, 0, 0}}, unscored = {{}, {}};
  const std::vector<Image> frames(2);
  for (const auto& [first, second] : {std::pair{scored, unscored}, std::pair{unscored, scored}}) {
    const NamedComparator mix =
        mixture_comparator("a+b", {fixed("a", kSelfA, 3, first), fixed("b", kSelfA, 3, second)}, ModelConfig{});
    const auto scorer = mix.calibrate({&frames}, {});
    try {
      scorer->score(frames);
      FAIL() << "a frame only one member scores was mixed";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("frame 1"), std::string::npos) << e.what();
    }
  }
}

// Mixing a comparator with itself divides its scores by their spread: with the slack in spread units, every
// decision of the gate stays the same.
TEST(MixtureComparator, APixelBaselineMixedWithItselfDecidesAsItDoes) {
  ModelConfig like = slack_in_spreads(0.5);
  like.clip_length = 3;
  like.frame_stride = 2;
  const std::vector<Image> video = testing::moving_square(), backwards = testing::reversed_video(video);
  const auto pixels = pixel_comparator(like).calibrate({&video}, {});
  const auto mixed = mixture_comparator("p+p", {pixel_comparator(like), pixel_comparator(like)}, like)
                         .calibrate({&video}, {});
  for (const std::vector<Image>* rollout : {&video, &backwards}) {
    const std::vector<Step> alone = pixels->score(*rollout), both = mixed->score(*rollout);
    ASSERT_EQ(alone.size(), both.size());
    for (size_t t = 0; t < alone.size(); ++t) {
      SCOPED_TRACE("frame " + std::to_string(t));
      EXPECT_EQ(alone[t].scored, both[t].scored);
      EXPECT_EQ(alone[t].matched_clip, both[t].matched_clip);
      EXPECT_EQ(alone[t].confident, both[t].confident);
      EXPECT_FLOAT_EQ(alone[t].reward, both[t].reward);
    }
  }
}

}  // namespace
}  // namespace rarm::eval
