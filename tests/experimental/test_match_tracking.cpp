// SPDX-License-Identifier: Apache-2.0
// Match tracking (SessionOptions::track_pace, beyond the paper) on hand-made score rows: a lone outlier row
// is not followed, a rollout played backwards is, a window as wide as the reference changes nothing, reset
// starts over, bad rows and settings are rejected.
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "rarm/error.h"
#include "rarm/progress_gate.h"

namespace rarm {
namespace {

// Eight reference clips, π_j = j/7, every match confident (thresholds below every score).
ProgressGate make_gate(int tracking) {
  std::vector<float> labels;
  for (int j = 0; j < 8; ++j) labels.push_back(static_cast<float>(j) / 7);
  return ProgressGate(labels, std::vector<float>(8, -1.0f), RewardMode::kBinary, tracking);
}

// A row scoring 1 at clip `peak`, `second` at clip `runner_up` and 0 elsewhere.
std::vector<float> row(int peak, int runner_up = -1, float second = 0.0f) {
  std::vector<float> r(8, 0.0f);
  if (runner_up >= 0) r[runner_up] = second;
  r[peak] = 1.0f;
  return r;
}

std::vector<int> matches(ProgressGate& gate, const std::vector<std::vector<float>>& rows) {
  std::vector<int> out;
  for (const std::vector<float>& r : rows) {
    Step step;
    gate.score(r.data(), step);
    out.push_back(step.matched_clip);
  }
  return out;
}

constexpr int kTracking = 1;  // one clip either way between scored steps

// Clips 1 and 2, then a row whose best is clip 7 but which also scores clip 3 (0.8) near the match.
const std::vector<std::vector<float>> kOutlier = {row(1), row(2), row(7, 3, 0.8f), row(4)};

TEST(MatchTracking, OneOutlierRowIsNotFollowed) {
  ProgressGate untracked = make_gate(0);
  EXPECT_EQ(matches(untracked, kOutlier), (std::vector<int>{1, 2, 7, 4}));
  EXPECT_FLOAT_EQ(untracked.progress(), 1.0f);  // the outlier latched full progress
  ProgressGate tracked = make_gate(kTracking);
  EXPECT_EQ(matches(tracked, kOutlier), (std::vector<int>{1, 2, 3, 4}));
  EXPECT_FLOAT_EQ(tracked.progress(), 4.0f / 7);
}

// Each row's best clip is one below the last, which still scores half as much: a path that may only move
// forwards would stay behind at the last clip.
TEST(MatchTracking, FollowsARolloutBackwards) {
  ProgressGate gate = make_gate(kTracking);
  EXPECT_EQ(matches(gate, {row(6), row(5, 6, 0.5f), row(4, 5, 0.5f), row(3, 4, 0.5f), row(2, 3, 0.5f)}),
            (std::vector<int>{6, 5, 4, 3, 2}));
}

TEST(MatchTracking, AWindowAsWideAsTheReferenceIsTheRowsBest) {
  ProgressGate gate = make_gate(7);
  EXPECT_EQ(matches(gate, kOutlier), (std::vector<int>{1, 2, 7, 4}));
}

TEST(MatchTracking, ResetStartsOver) {
  ProgressGate gate = make_gate(kTracking);
  matches(gate, {row(1), row(2)});
  gate.reset();
  EXPECT_EQ(gate.progress(), 0.0f);
  EXPECT_EQ(matches(gate, {row(7, 3, 0.8f)}), std::vector<int>{7});  // a first row may match anywhere
}

TEST(MatchTracking, NonFiniteRowIsRejectedWithoutChangingState) {
  ProgressGate gate = make_gate(kTracking);
  matches(gate, {row(1), row(2)});
  for (float bad : {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN()}) {
    std::vector<float> r = row(6);
    r[5] = bad;
    Step step;
    EXPECT_THROW(gate.score(r.data(), step), Error);
  }
  EXPECT_FLOAT_EQ(gate.progress(), 2.0f / 7);
  EXPECT_EQ(matches(gate, {row(7, 3, 0.8f)}), std::vector<int>{3});  // the paths still end near clip 2
}

TEST(MatchTracking, WindowIsTheClipsARolloutAtThePaceCovers) {
  // At twice the pace a rollout moves 2·5/4 = 2.5 reference clips between scored steps: window 3.
  EXPECT_EQ(tracking_window(2, 5, 4), 3);
  EXPECT_EQ(tracking_window(2, 1, 1), 2);
  EXPECT_EQ(tracking_window(1, 1, 4), 1);
  EXPECT_EQ(tracking_window(0, 5, 4), 0);  // off
  EXPECT_EQ(tracking_window(1e300, 1, 1), 1000000);
}

TEST(MatchTracking, BadSettingsAreRejected) {
  EXPECT_THROW(tracking_window(-1, 5, 4), Error);
  EXPECT_THROW(tracking_window(std::nan(""), 5, 4), Error);
  EXPECT_THROW(tracking_window(INFINITY, 5, 4), Error);
  EXPECT_THROW(tracking_window(2, 0, 4), Error);
  EXPECT_THROW(tracking_window(2, 5, 0), Error);
  EXPECT_THROW(make_gate(-1), Error);
}

}  // namespace
}  // namespace rarm
