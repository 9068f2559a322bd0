// SPDX-License-Identifier: Apache-2.0
// The reward rule (model.md §3) on hand-made score rows: no model involved.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "rarm/error.h"
#include "rarm/progress_gate.h"

namespace rarm {
namespace {

// Four reference clips: π = 0, 1/3, 2/3, 1; every threshold 0.5.
ProgressGate make_gate(RewardMode mode) {
  return ProgressGate({0.0f, 1.0f / 3, 2.0f / 3, 1.0f}, {0.5f, 0.5f, 0.5f, 0.5f}, mode);
}

Step score(ProgressGate& gate, std::vector<float> row) {
  Step step;
  gate.score(row.data(), step);
  return step;
}

TEST(ProgressGate, ConfidentForwardProgressIsRewardedOnce) {
  ProgressGate gate = make_gate(RewardMode::kBinary);
  Step s = score(gate, {0.1f, 0.9f, 0.2f, 0.0f});  // confident match of clip 1
  EXPECT_TRUE(s.scored);
  EXPECT_EQ(s.matched_clip, 1);
  EXPECT_FLOAT_EQ(s.match_score, 0.9f);
  EXPECT_FLOAT_EQ(s.threshold, 0.5f);
  EXPECT_TRUE(s.confident);
  EXPECT_FLOAT_EQ(s.progress, 1.0f / 3);
  EXPECT_EQ(s.reward, 1.0f);
  s = score(gate, {0.1f, 0.9f, 0.2f, 0.0f});  // the same progress again earns nothing
  EXPECT_EQ(s.reward, 0.0f);
  EXPECT_FLOAT_EQ(s.progress, 1.0f / 3);
}

TEST(ProgressGate, ProgressNeverDecreases) {
  ProgressGate gate = make_gate(RewardMode::kBinary);
  score(gate, {0.0f, 0.0f, 0.9f, 0.0f});
  const Step back = score(gate, {0.9f, 0.0f, 0.0f, 0.0f});  // confidently back at the start
  EXPECT_EQ(back.matched_clip, 0);
  EXPECT_TRUE(back.confident);
  EXPECT_FLOAT_EQ(back.progress, 2.0f / 3);
  EXPECT_EQ(back.reward, 0.0f);
}

TEST(ProgressGate, LowConfidenceHoldsProgress) {
  ProgressGate gate = make_gate(RewardMode::kBinary);
  const Step s = score(gate, {0.0f, 0.1f, 0.2f, 0.45f});  // best is clip 3, below its threshold
  EXPECT_EQ(s.matched_clip, 3);
  EXPECT_FALSE(s.confident);
  EXPECT_EQ(s.progress, 0.0f);
  EXPECT_EQ(s.reward, 0.0f);
  EXPECT_TRUE(score(gate, {0.0f, 0.1f, 0.2f, 0.5f}).confident);  // ≥ threshold counts
}

TEST(ProgressGate, ThresholdsArePerClip) {
  ProgressGate gate({0.0f, 0.5f, 1.0f}, {0.1f, 0.8f, 0.3f}, RewardMode::kBinary);
  EXPECT_FALSE(score(gate, {0.0f, 0.7f, 0.2f}).confident);  // clip 1 needs 0.8
  EXPECT_TRUE(score(gate, {0.0f, 0.2f, 0.3f}).confident);   // clip 2 needs 0.3
}

TEST(ProgressGate, TiesPickTheLowestClip) {
  ProgressGate gate = make_gate(RewardMode::kBinary);
  const Step s = score(gate, {0.2f, 0.9f, 0.9f, 0.9f});
  EXPECT_EQ(s.matched_clip, 1);
  EXPECT_FLOAT_EQ(s.progress, 1.0f / 3);
}

TEST(ProgressGate, DeltaRewardsSumToFinalProgress) {
  ProgressGate gate = make_gate(RewardMode::kDelta);
  float total = 0;
  for (const std::vector<float>& row : std::vector<std::vector<float>>{
           {0, 0.9f, 0, 0}, {0, 0, 0.3f, 0.9f}, {0.9f, 0, 0, 0}, {0, 0, 0.9f, 0}}) {
    total += score(gate, row).reward;
  }
  EXPECT_FLOAT_EQ(total, 1.0f);
  EXPECT_FLOAT_EQ(gate.progress(), 1.0f);
}

TEST(ProgressGate, UngatedAcceptsEveryBestMatch) {
  ProgressGate gate = make_gate(RewardMode::kUngated);
  const Step s = score(gate, {-5.0f, -4.0f, -3.0f, -2.0f});  // far below every threshold
  EXPECT_TRUE(s.confident);
  EXPECT_EQ(s.progress, 1.0f);
  EXPECT_EQ(s.reward, 1.0f);
}

TEST(ProgressGate, SimilarityRewardIsTheBestScore) {
  ProgressGate gate = make_gate(RewardMode::kSimilarity);
  const Step s = score(gate, {0.1f, 0.3f, 0.2f, 0.0f});
  EXPECT_FLOAT_EQ(s.reward, 0.3f);
  EXPECT_FALSE(s.confident);   // progress is still gated and reported
  EXPECT_EQ(s.progress, 0.0f);
}

TEST(ProgressGate, ResetStartsFromZero) {
  ProgressGate gate = make_gate(RewardMode::kBinary);
  score(gate, {0, 0, 0, 0.9f});
  gate.reset();
  EXPECT_EQ(gate.progress(), 0.0f);
  EXPECT_EQ(score(gate, {0, 0, 0, 0.9f}).reward, 1.0f);
}

TEST(ProgressGate, UnscoredStepsCarryProgressAndNoReward) {
  ProgressGate gate = make_gate(RewardMode::kBinary);
  score(gate, {0, 0.9f, 0, 0});
  Step s;
  gate.skip(s);
  EXPECT_FALSE(s.scored);
  EXPECT_EQ(s.reward, 0.0f);
  EXPECT_FLOAT_EQ(s.progress, 1.0f / 3);
  EXPECT_EQ(s.matched_clip, -1);
}

TEST(ProgressGate, NanRowIsRejectedWithoutChangingState) {
  ProgressGate gate = make_gate(RewardMode::kBinary);
  score(gate, {0, 0.9f, 0, 0});
  std::vector<float> row = {0, 0, NAN, 0.9f};
  Step s;
  EXPECT_THROW(gate.score(row.data(), s), Error);
  EXPECT_FLOAT_EQ(gate.progress(), 1.0f / 3);
}

TEST(ProgressGate, SingleClipReferenceHasProgressOne) {
  ProgressGate gate({1.0f}, {0.0f}, RewardMode::kBinary);
  EXPECT_EQ(score(gate, {0.5f}).progress, 1.0f);
}

TEST(RewardMode, NamesRoundTrip) {
  for (RewardMode m : {RewardMode::kBinary, RewardMode::kDelta, RewardMode::kUngated,
                       RewardMode::kSimilarity}) {
    EXPECT_EQ(parse_reward_mode(reward_mode_name(m)), m);
  }
  EXPECT_THROW(parse_reward_mode("gated"), Error);
}

}  // namespace
}  // namespace rarm
