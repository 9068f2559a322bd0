// SPDX-License-Identifier: Apache-2.0
#include "slack_choice.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include <opencv2/imgproc.hpp>

#include "rarm/error.h"

namespace rarm::eval {

std::vector<Image> changed_copy(const std::vector<Image>& frames, uint32_t seed) {
  if (frames.empty()) return {};
  std::mt19937 rng(seed);
  auto uniform = [&rng](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  const int w = frames[0].width, h = frames[0].height;
  const double area = w * h * uniform(0.8, 1.0), ratio = std::exp(uniform(std::log(0.75), std::log(4.0 / 3.0)));
  const int cw = std::clamp(static_cast<int>(std::lround(std::sqrt(area * ratio))), 1, w);
  const int ch = std::clamp(static_cast<int>(std::lround(std::sqrt(area / ratio))), 1, h);
  const int x0 = std::uniform_int_distribution<int>(0, w - cw)(rng), y0 = std::uniform_int_distribution<int>(0, h - ch)(rng);
  const double brightness = 1 + uniform(-0.15, 0.15), contrast = 1 + uniform(-0.15, 0.15);
  const double saturation = 1 + uniform(-0.15, 0.15);
  const cv::Scalar tint(uniform(-0.05, 0.05), uniform(-0.05, 0.05), uniform(-0.05, 0.05));

  std::vector<Image> out = frames;
  for (Image& image : out) {
    cv::Mat frame(image.height, image.width, CV_8UC3, image.rgb.data()), x;
    cv::resize(frame(cv::Rect(x0, y0, cw, ch)), x, frame.size(), 0, 0, cv::INTER_LINEAR);
    x.convertTo(x, CV_32FC3, 1.0 / 255.0);
    cv::Mat gray;
    cv::cvtColor(x, gray, cv::COLOR_RGB2GRAY);
    cv::cvtColor(gray, gray, cv::COLOR_GRAY2RGB);
    x = gray + (x - gray) * saturation;
    const cv::Scalar channel_means = cv::mean(x);
    const double mean = (channel_means[0] + channel_means[1] + channel_means[2]) / 3.0;
    x = (x - cv::Scalar::all(mean)) * contrast + cv::Scalar::all(mean);
    x = x * brightness + tint;
    x.convertTo(frame, CV_8UC3, 255.0);  // saturates to [0, 255]
  }
  return out;
}

std::vector<double> accept_rates(const std::vector<Step>& steps, const GateCalibration& calibration,
                                 const std::vector<double>& slacks, int tolerance,
                                 const std::vector<int64_t>* expected_clip) {
  std::vector<double> accepted(slacks.size(), 0.0);
  int64_t scored = 0;
  for (const Step& step : steps) {
    if (!step.scored) continue;
    ++scored;
    if (expected_clip &&
        std::abs(step.matched_clip - (*expected_clip)[static_cast<size_t>(step.frame_index)]) > tolerance) {
      continue;
    }
    const double margin = calibration.self_max[static_cast<size_t>(step.matched_clip)] - step.match_score;
    for (size_t k = 0; k < slacks.size(); ++k) accepted[k] += margin <= slacks[k] * calibration.score_spread;
  }
  for (double& rate : accepted) rate = scored > 0 ? rate / static_cast<double>(scored) : 0.0;
  return accepted;
}

SlackChoice choose_slack(const NamedComparator& comparator, const std::vector<std::vector<Image>>& videos,
                         const SlackChoiceOptions& options) {
  if (videos.size() < 2) {
    throw Error(ErrorCode::kArgument, "choosing a slack needs at least 2 videos long enough for a clip, got " +
                                          std::to_string(videos.size()));
  }
  SlackChoice choice;
  for (int k = 1; k <= 24; ++k) choice.slacks.push_back(0.25 * k);
  const size_t grid = choice.slacks.size();
  choice.changed.assign(grid, 0.0);
  choice.reversed.assign(grid, 0.0);
  choice.other.assign(grid, 0.0);
  ScoringOptions scoring = options.scoring;
  scoring.reference.window_step = 1;
  scoring.reference.slack = 0.0;  // thresholds unused: every κ of the grid is applied to the raw margins
  scoring.reference.slack_unit = SlackUnit::kScore;
  scoring.score_every = 1;
  auto add = [](std::vector<double>& total, const std::vector<double>& rates) {
    for (size_t k = 0; k < total.size(); ++k) total[k] += rates[k];
  };
  for (size_t i = 0; i < videos.size(); ++i) {
    const std::unique_ptr<RolloutScorer> scorer = comparator.calibrate({&videos[i]}, scoring);
    const GateCalibration& calibration = scorer->calibration();
    // With a clip at every frame, the clip ending at frame t of the copy is reference clip t − span.
    const int64_t clips = static_cast<int64_t>(calibration.self_max.size());
    const int64_t span = static_cast<int64_t>(videos[i].size()) - clips;
    std::vector<int64_t> expected(videos[i].size());
    for (size_t t = 0; t < expected.size(); ++t) expected[t] = static_cast<int64_t>(t) - span;

    add(choice.changed, accept_rates(scorer->score(changed_copy(videos[i], options.seed + static_cast<uint32_t>(i))),
                                     calibration, choice.slacks, options.tolerance, &expected));
    add(choice.reversed, accept_rates(scorer->score({videos[i].rbegin(), videos[i].rend()}), calibration,
                                      choice.slacks, options.tolerance, nullptr));
    add(choice.other, accept_rates(scorer->score(videos[(i + 1) % videos.size()]), calibration, choice.slacks,
                                   options.tolerance, nullptr));
    if (options.progress) options.progress(static_cast<int64_t>(i + 1), static_cast<int64_t>(videos.size()));
  }
  double best = -1e300;
  for (size_t k = 0; k < grid; ++k) {
    for (std::vector<double>* rates : {&choice.changed, &choice.reversed, &choice.other}) {
      (*rates)[k] /= static_cast<double>(videos.size());
    }
    const double gain = choice.changed[k] - (choice.reversed[k] + choice.other[k]) / 2;
    if (gain > best) {
      best = gain;
      choice.chosen = static_cast<int>(k);
    }
  }
  return choice;
}

}  // namespace rarm::eval
