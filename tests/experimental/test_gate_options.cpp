// SPDX-License-Identifier: Apache-2.0
// The gate's options beyond the paper that follow an episode's change of appearance (GateOptions::start_offset,
// GateOptions::relative_slack), on hand-made score rows: no model involved.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "rarm/error.h"
#include "rarm/progress_gate.h"

namespace rarm {
namespace {

// Eleven reference clips (π = 0, 0.1, …, 1; the first two are the start clips) whose self-scores fall by 1/16
// per clip apart: g(r_j, r_k) = 1 − |j − k| / 16. Slack 1/8 in score units: every threshold is 7/8. Every
// value here is exact in float.
constexpr int kClips = 11;

GateCalibration calibration() {
  std::vector<float> self(kClips * kClips);
  for (int j = 0; j < kClips; ++j) {
    for (int k = 0; k < kClips; ++k) self[j * kClips + k] = 1.0f - static_cast<float>(std::abs(j - k)) / 16;
  }
  return calibrate_gate(self, kClips, 0.125, SlackUnit::kScore);
}

// Reference clip j's own row, each score times `scale` and then less `drop`: what a rollout at clip j gives
// when its appearance lowers (and narrows) every score alike.
std::vector<float> row_at(int j, float drop, float scale = 1.0f) {
  std::vector<float> row(kClips);
  for (int k = 0; k < kClips; ++k) row[k] = scale * (1.0f - static_cast<float>(std::abs(j - k)) / 16) - drop;
  return row;
}

Step score(ProgressGate& gate, const std::vector<float>& row, bool blank = false) {
  Step step;
  gate.score(row.data(), step, blank);
  return step;
}

ProgressGate gate_with(const GateOptions& options) {
  return ProgressGate(calibration(), RewardMode::kBinary, options, /*score_every=*/1, /*window_step=*/1);
}

GateOptions offset_of(double spreads) {
  GateOptions options;
  options.start_offset = spreads;
  return options;
}

TEST(StartOffset, TheFirstClipsShortfallLowersEveryThresholdOfTheEpisode) {
  ProgressGate paper = gate_with({}), offset = gate_with(offset_of(100));
  // Every score 1/4 lower: the first clip falls 1/8 short of its threshold 7/8.
  const Step first = score(offset, row_at(0, 0.25f));
  EXPECT_FLOAT_EQ(offset.offset(), 0.125f);
  EXPECT_TRUE(first.confident);
  EXPECT_FLOAT_EQ(first.threshold, 0.75f);
  const Step later = score(offset, row_at(5, 0.25f));
  EXPECT_TRUE(later.confident);
  EXPECT_FLOAT_EQ(later.progress, 0.5f);
  EXPECT_EQ(later.reward, 1.0f);
  // The paper's gate pays neither.
  EXPECT_FALSE(score(paper, row_at(0, 0.25f)).confident);
  EXPECT_FALSE(score(paper, row_at(5, 0.25f)).confident);
  EXPECT_EQ(paper.offset(), 0.0f);
}

TEST(StartOffset, IsBoundedInSpreads) {
  const GateCalibration c = calibration();
  ASSERT_GT(c.score_spread, 0.0f);
  const double spreads = 0.0625 / c.score_spread;  // a limit of 1/16 in score units
  ProgressGate gate = gate_with(offset_of(spreads));
  score(gate, row_at(0, 0.25f));
  EXPECT_FLOAT_EQ(gate.offset(), static_cast<float>(spreads * c.score_spread));
  EXPECT_FALSE(score(gate, row_at(5, 0.25f)).confident);  // 1/8 short, 1/16 forgiven
  EXPECT_TRUE(score(gate, row_at(6, 0.0625f)).confident);
}

TEST(StartOffset, AFirstClipThatPassesChangesNothing) {
  ProgressGate gate = gate_with(offset_of(100));
  EXPECT_TRUE(score(gate, row_at(0, 0.0f)).confident);
  EXPECT_EQ(gate.offset(), 0.0f);
  // Only the first scored clip sets the offset: a later drop is judged against the paper's thresholds.
  EXPECT_FALSE(score(gate, row_at(5, 0.25f)).confident);
  EXPECT_EQ(gate.offset(), 0.0f);
}

TEST(StartOffset, IsMeasuredOnTheReferencesFirstClipsOnly) {
  // A first clip that looks like the end of the demonstration (a rollout played backwards, another task)
  // scores low against the first clips: the offset follows those scores, not the row's best.
  ProgressGate gate = gate_with(offset_of(100));
  const Step first = score(gate, row_at(10, 0.0f));
  EXPECT_EQ(first.matched_clip, 10);
  EXPECT_FLOAT_EQ(gate.offset(), 0.875f - (1.0f - 9.0f / 16));  // clip 1, the better start clip, is 9 apart
}

TEST(StartOffset, ResetAndBlankClips) {
  ProgressGate gate = gate_with(offset_of(100));
  score(gate, row_at(0, 0.25f), /*blank=*/true);  // a blank clip measures nothing
  EXPECT_EQ(gate.offset(), 0.0f);
  score(gate, row_at(0, 0.1875f));
  EXPECT_FLOAT_EQ(gate.offset(), 0.0625f);
  gate.reset();
  EXPECT_EQ(gate.offset(), 0.0f);
  score(gate, row_at(0, 0.25f));
  EXPECT_FLOAT_EQ(gate.offset(), 0.125f);
}

TEST(RelativeCriterion, AcceptsARowThatDroppedAndNarrowedAsAWhole) {
  GateOptions options;
  options.relative_slack = 1e-3;
  ProgressGate relative = gate_with(options), paper = gate_with({});
  const std::vector<float> row = row_at(4, 0.25f, 0.5f);  // half the contrast, and lower
  const Step step = score(relative, row);
  EXPECT_EQ(step.matched_clip, 4);
  EXPECT_TRUE(step.confident);
  EXPECT_FLOAT_EQ(step.progress, 0.4f);
  EXPECT_FALSE(score(paper, row).confident);
}

TEST(RelativeCriterion, RefusesAFlatRowAndAMatchThatStandsOutLessThanTheReferences) {
  GateOptions options;
  options.relative_slack = 0.1;
  ProgressGate gate = gate_with(options);
  EXPECT_FALSE(score(gate, std::vector<float>(kClips, 0.5f)).confident);
  // Clip 4 stays the best match of this row but stands out of it less than clip 4 of the reference does of its
  // own, by more than the slack.
  std::vector<float> row = row_at(4, 0.25f);
  row[4] -= 1.0f / 32;
  const Step step = score(gate, row);
  EXPECT_EQ(step.matched_clip, 4);
  EXPECT_FALSE(step.confident);
}

TEST(GateOptions, OutOfRangeValuesAreRejected) {
  GateOptions negative_offset, infinite_offset, negative_slack, nan_slack;
  negative_offset.start_offset = -1;
  infinite_offset.start_offset = INFINITY;
  negative_slack.relative_slack = -0.5;
  nan_slack.relative_slack = NAN;
  for (const GateOptions& options : {negative_offset, infinite_offset, negative_slack, nan_slack}) {
    EXPECT_THROW(gate_with(options), Error);
  }
  GateCalibration without_standout = calibration();
  without_standout.self_standout.clear();
  GateOptions relative;
  relative.relative_slack = 1.0;
  EXPECT_THROW(ProgressGate(without_standout, RewardMode::kBinary, relative, 1, 1), Error);
}

TEST(CalibrateGate, SelfStandoutIsEachSelfMatchsZScoreInItsRow) {
  const GateCalibration c = calibration();
  ASSERT_EQ(c.self_standout.size(), static_cast<size_t>(kClips));
  const std::vector<float> row = row_at(0, 0.0f);
  double mean = 0, squares = 0;
  for (float v : row) mean += v / kClips;
  for (float v : row) squares += (v - mean) * (v - mean) / kClips;
  EXPECT_NEAR(c.self_standout[0], (1.0 - mean) / std::sqrt(squares), 1e-5);
  EXPECT_GT(c.self_standout[5], c.self_standout[0]);  // a middle clip stands out more: it has more far clips
}

}  // namespace
}  // namespace rarm
