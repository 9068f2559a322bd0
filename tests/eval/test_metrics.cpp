// SPDX-License-Identifier: Apache-2.0
// The reward-quality metrics, perturbations, means and reports of `rarm eval`, on hand-made inputs.
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "evaluation.h"
#include "metrics.h"
#include "perturbations.h"
#include "report.h"

namespace rarm::eval {
namespace {

TEST(Spearman, PerfectAndReversedOrder) {
  EXPECT_DOUBLE_EQ(spearman({1, 2, 3, 4}, {10, 20, 30, 40}), 1.0);
  EXPECT_DOUBLE_EQ(spearman({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0);
  EXPECT_DOUBLE_EQ(spearman({1, 2, 3, 4}, {1, 4, 9, 16}), 1.0);  // any monotone map
}

TEST(Spearman, TiesGetAverageRanks) {
  // x ranks 1, 2.5, 2.5, 4 against y ranks 1..4: Pearson of the ranks.
  const double rx[4] = {1, 2.5, 2.5, 4}, ry[4] = {1, 2, 3, 4};
  double mx = 2.5, my = 2.5, sxy = 0, sxx = 0, syy = 0;
  for (int i = 0; i < 4; ++i) {
    sxy += (rx[i] - mx) * (ry[i] - my);
    sxx += (rx[i] - mx) * (rx[i] - mx);
    syy += (ry[i] - my) * (ry[i] - my);
  }
  EXPECT_NEAR(spearman({0.1, 0.5, 0.5, 0.9}, {1, 2, 3, 4}), sxy / std::sqrt(sxx * syy), 1e-12);
  EXPECT_NEAR(spearman({0.1, 0.5, 0.5, 0.9}, {1, 2, 3, 4}), 0.9486832980505138, 1e-12);
}

TEST(Spearman, ConstantOrTooShortIsZero) {
  EXPECT_EQ(spearman({0.3, 0.3, 0.3}, {1, 2, 3}), 0.0);
  EXPECT_EQ(spearman({1}, {1}), 0.0);
  EXPECT_EQ(spearman({}, {}), 0.0);
  EXPECT_EQ(spearman({1, 2}, {1, 2, 3}), 0.0);  // mismatched lengths
}

TEST(ValueOrderCorrelation, ProgressAgainstTime) {
  EXPECT_DOUBLE_EQ(value_order_correlation({0, 0.2, 0.4, 1.0}), 1.0);
  EXPECT_DOUBLE_EQ(value_order_correlation({1.0, 0.5, 0.0}), -1.0);
  EXPECT_EQ(value_order_correlation({0, 0, 0, 0}), 0.0);  // a model that never moves
  // Monotone but stepwise progress (RARM's shape) is still strongly ordered.
  EXPECT_GT(value_order_correlation({0, 0, 0.5, 0.5, 1, 1}), 0.9);
}

TEST(RocAuc, SeparationTiesAndEmptySets) {
  EXPECT_DOUBLE_EQ(roc_auc({0.9, 0.8}, {0.1, 0.2}), 1.0);
  EXPECT_DOUBLE_EQ(roc_auc({0.1, 0.2}, {0.9, 0.8}), 0.0);
  EXPECT_DOUBLE_EQ(roc_auc({0.5}, {0.5}), 0.5);
  EXPECT_DOUBLE_EQ(roc_auc({1.0, 0.5}, {0.5, 0.0}), (1 + 1 + 0.5 + 1) / 4.0);
  EXPECT_TRUE(std::isnan(roc_auc({}, {0.5})));
}

TEST(FailureSuccessRatio, MeansAndUndefinedCase) {
  EXPECT_DOUBLE_EQ(failure_success_ratio({2, 4}, {6, 6}), 0.5);
  EXPECT_TRUE(std::isnan(failure_success_ratio({1}, {0, 0})));  // successes earned nothing
  EXPECT_DOUBLE_EQ(mean_defined({1, NAN, 3}), 2.0);
  EXPECT_TRUE(std::isnan(mean_defined({NAN})));
}

std::vector<Image> numbered_frames(int n) {
  std::vector<Image> frames;
  for (int i = 0; i < n; ++i) {
    Image img{16, 12, std::vector<uint8_t>(16 * 12 * 3, static_cast<uint8_t>(10 * i))};
    frames.push_back(img);
  }
  return frames;
}

TEST(Perturbations, TimeWarpsChangeLengthAndOrder) {
  const auto frames = numbered_frames(8);
  EXPECT_EQ(perturb(frames, Perturbation::kSlower).size(), 16u);
  EXPECT_EQ(perturb(frames, Perturbation::kSlower)[3].rgb[0], 10);
  EXPECT_EQ(perturb(frames, Perturbation::kFaster).size(), 4u);
  EXPECT_EQ(perturb(frames, Perturbation::kFaster)[1].rgb[0], 20);
  EXPECT_EQ(perturb(frames, Perturbation::kPauses).size(), 12u);  // two holds of 8/4 = 2 frames
  EXPECT_EQ(reversed(frames).front().rgb[0], 70);
  for (const Image& f : frozen(frames)) EXPECT_EQ(f.rgb[0], 40);
  auto s = shuffled(frames, 7);
  EXPECT_EQ(s.size(), 8u);
  EXPECT_EQ(shuffled(frames, 7)[0].rgb[0], s[0].rgb[0]);  // seeded
}

TEST(Perturbations, AppearanceChangesKeepSizeAndChangePixels) {
  const auto frames = numbered_frames(2);
  for (Perturbation p : {Perturbation::kGlare, Perturbation::kColourShift, Perturbation::kOcclusion,
                         Perturbation::kWarp}) {
    const auto out = perturb(frames, p);
    ASSERT_EQ(out.size(), 2u) << perturbation_name(p);
    EXPECT_EQ(out[1].width, 16);
    EXPECT_EQ(out[1].rgb.size(), frames[1].rgb.size());
    if (p != Perturbation::kWarp) {  // a warp of a uniform image is the same image
      EXPECT_NE(out[1].rgb, frames[1].rgb) << perturbation_name(p);
    }
  }
  EXPECT_EQ(frames[1].rgb[0], 10);  // inputs untouched
}

// One task's result under the binary mode, clean only, with the given VOC.
TaskResult task_result(const std::string& task, const std::string& comparator, double voc) {
  TaskResult r;
  r.task = task;
  r.comparator = comparator;
  ModeResult m;
  m.clean.voc = voc;
  m.clean.progress_voc = 0.5;
  r.modes.push_back(m);
  return r;
}

const std::vector<TaskResult> kTwoComparators = {
    task_result("open", "model", 0.2), task_result("open", "pixels", 1.0),  //
    task_result("push", "model", 0.4), task_result("push", "pixels", NAN)};

TEST(MeanOverTasks, OneMeanPerComparatorInTheirOrder) {
  const std::vector<TaskResult> means = mean_over_tasks(kTwoComparators);
  ASSERT_EQ(means.size(), 2u);
  EXPECT_EQ(means[0].task, "mean");
  EXPECT_EQ(means[0].comparator, "model");
  EXPECT_DOUBLE_EQ(means[0].modes[0].clean.voc, 0.3);
  EXPECT_DOUBLE_EQ(means[0].modes[0].clean.progress_voc, 0.5);
  EXPECT_EQ(means[1].comparator, "pixels");
  EXPECT_DOUBLE_EQ(means[1].modes[0].clean.voc, 1.0);  // the undefined task is skipped
  EXPECT_TRUE(mean_over_tasks({}).empty());
}

TEST(Report, EveryRowNamesItsComparatorAndTheMeansStandTogether) {
  const std::string markdown = markdown_report(kTwoComparators);
  EXPECT_NE(markdown.find("| task | comparator | VOC ↑ | reversed VOC ↓ | progress VOC |"),
            std::string::npos);
  EXPECT_NE(markdown.find("| open | pixels | 1.00 |"), std::string::npos);
  EXPECT_NE(markdown.find("| push | pixels | — |"), std::string::npos);
  EXPECT_NE(markdown.find("| mean | model | 0.30 |"), std::string::npos);
  const size_t model_mean = markdown.find("| mean | model |");
  const size_t row_end = markdown.find('\n', model_mean);
  EXPECT_EQ(markdown.compare(row_end + 1, 17, "| mean | pixels |"), 0) << markdown;

  const nlohmann::json json = nlohmann::json::parse(json_report(kTwoComparators));
  std::vector<std::string> rows;
  for (const auto& t : json["tasks"]) {
    rows.push_back(t["task"].get<std::string>() + "/" + t["comparator"].get<std::string>());
  }
  EXPECT_EQ(rows, (std::vector<std::string>{"open/model", "open/pixels", "push/model", "push/pixels",
                                            "mean/model", "mean/pixels"}));
  EXPECT_EQ(json["tasks"][0]["modes"]["binary"]["clean"]["progress_voc"], 0.5);
  EXPECT_TRUE(json["tasks"][3]["modes"]["binary"]["clean"]["voc"].is_null());
}

}  // namespace
}  // namespace rarm::eval
