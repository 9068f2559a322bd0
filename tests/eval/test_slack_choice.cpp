// SPDX-License-Identifier: Apache-2.0
// rarm choose-slack's rule (eval/slack_choice.h): accept rates on hand-made steps, the changed copy, and the
// choice on synthetic videos whose right answer is known.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "testutil/moving_square.h"
#include "pixel_comparator.h"
#include "rarm/error.h"
#include "slack_choice.h"

namespace rarm::eval {
namespace {

Step scored(int64_t frame, int matched, float score) {
  Step step;
  step.frame_index = frame;
  step.scored = true;
  step.matched_clip = matched;
  step.match_score = score;
  return step;
}

GateCalibration three_clips() {
  GateCalibration c;
  c.self_max = {1.0f, 2.0f, 1.0f};
  c.score_spread = 0.1f;
  return c;
}

TEST(AcceptRates, CountScoredStepsWhoseMarginIsWithinTheSlack) {
  // Margins m_j* − score: 0.02, 0.04, 0.25 (clear of the slacks' edges in float); one step unscored.
  const std::vector<Step> steps = {scored(0, 0, 0.98f), scored(1, 1, 1.96f), Step{}, scored(3, 2, 0.75f)};
  // κ·spread = 0.01, 0.025, 0.05, 0.3
  const std::vector<double> rates = accept_rates(steps, three_clips(), {0.1, 0.25, 0.5, 3.0}, 0, nullptr);
  ASSERT_EQ(rates.size(), 4u);
  EXPECT_DOUBLE_EQ(rates[0], 0.0);
  EXPECT_DOUBLE_EQ(rates[1], 1.0 / 3);
  EXPECT_NEAR(rates[2], 2.0 / 3, 1e-12);
  EXPECT_DOUBLE_EQ(rates[3], 1.0);
}

TEST(AcceptRates, AMatchTooFarFromTheExpectedClipIsNeverAccepted) {
  const std::vector<Step> steps = {scored(0, 0, 1.0f), scored(1, 2, 1.0f), scored(2, 2, 1.0f)};
  const std::vector<int64_t> expected = {0, 0, 1};  // step 1 is off by 2, step 2 by 1
  EXPECT_NEAR(accept_rates(steps, three_clips(), {6.0}, 1, &expected)[0], 2.0 / 3, 1e-12);
  EXPECT_NEAR(accept_rates(steps, three_clips(), {6.0}, 0, &expected)[0], 1.0 / 3, 1e-12);
  EXPECT_DOUBLE_EQ(accept_rates({}, three_clips(), {6.0}, 0, nullptr)[0], 0.0);
}

TEST(ChangedCopy, KeepsTheShapeChangesThePixelsAndDependsOnlyOnTheSeed) {
  const std::vector<Image> video = testing::moving_square();
  const std::vector<Image> a = changed_copy(video, 3), b = changed_copy(video, 3), c = changed_copy(video, 4);
  ASSERT_EQ(a.size(), video.size());
  for (size_t f = 0; f < a.size(); ++f) {
    EXPECT_EQ(a[f].width, video[f].width);
    EXPECT_EQ(a[f].height, video[f].height);
    EXPECT_EQ(a[f].rgb, b[f].rgb) << "frame " << f;
  }
  EXPECT_NE(a[5].rgb, video[5].rgb);
  EXPECT_NE(a[5].rgb, c[5].rgb);
}

// Two slides of the square at different heights, clips of 3 frames at stride 2, through the pixel baseline:
// the copies match themselves in the right place, so some slack accepts them while rejecting most of the
// reversed and other videos, and a wider slack accepts at least as much of everything.
TEST(ChooseSlack, OnSyntheticVideosAcceptsCopiesAndRejectsReversedAndOtherVideos) {
  ModelConfig like;
  like.clip_length = 3;
  like.frame_stride = 2;
  const std::vector<std::vector<Image>> videos = {testing::moving_square(4), testing::moving_square(20)};
  SlackChoiceOptions options;
  const SlackChoice choice = choose_slack(pixel_comparator(like), videos, options);
  ASSERT_EQ(choice.slacks.size(), 24u);
  EXPECT_DOUBLE_EQ(choice.slacks.front(), 0.25);
  EXPECT_DOUBLE_EQ(choice.slacks.back(), 6.0);
  for (size_t k = 1; k < choice.slacks.size(); ++k) {
    EXPECT_GE(choice.changed[k], choice.changed[k - 1]);
    EXPECT_GE(choice.reversed[k], choice.reversed[k - 1]);
    EXPECT_GE(choice.other[k], choice.other[k - 1]);
  }
  const size_t k = static_cast<size_t>(choice.chosen);
  EXPECT_GT(choice.changed[k], 0.5);
  EXPECT_LT((choice.reversed[k] + choice.other[k]) / 2, 0.25);
  for (size_t j = 0; j < choice.slacks.size(); ++j) {
    EXPECT_LE(choice.changed[j] - (choice.reversed[j] + choice.other[j]) / 2,
              choice.changed[k] - (choice.reversed[k] + choice.other[k]) / 2);
  }
}

TEST(ChooseSlack, NeedsTwoVideos) {
  ModelConfig like;
  like.clip_length = 3;
  like.frame_stride = 2;
  EXPECT_THROW(choose_slack(pixel_comparator(like), {testing::moving_square()}, {}), Error);
}

}  // namespace
}  // namespace rarm::eval
