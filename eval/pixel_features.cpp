// SPDX-License-Identifier: Apache-2.0
#include "pixel_features.h"

#include <cmath>
#include <numeric>
#include <string>

#include <opencv2/imgproc.hpp>

#include "rarm/error.h"

namespace rarm::eval {
namespace {

// Below this norm (pixel values in [0, 1]) a zero-mean frame is rounding error of a uniform one.
constexpr double kFrameNormFloor = 1e-4;
// Below this norm (frames have unit norm) a difference counts as no motion: a still scene or codec noise.
// Real motion is larger: between the frames of a simulated benchmark clip the median is 0.01–0.02.
constexpr double kDifferenceNormFloor = 1e-3;

// Scales `v` to unit norm, or zeroes it when its norm is at most `floor`.
void normalise(std::vector<float>& v, double floor) {
  const double norm = std::sqrt(std::inner_product(v.begin(), v.end(), v.begin(), 0.0));
  const float scale = norm > floor ? static_cast<float>(1.0 / norm) : 0.0f;
  for (float& x : v) x *= scale;
}

double dot(const PixelFeature& a, const PixelFeature& b) {
  return std::inner_product(a.begin(), a.end(), b.begin(), 0.0);
}

double mean_dot(const std::vector<PixelFeature>& a, const std::vector<PixelFeature>& b) {
  if (a.empty()) return 0.0;
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += dot(a[i], b[i]);
  return sum / static_cast<double>(a.size());
}

}  // namespace

PixelFeature pixel_feature(const Image& frame) {
  if (frame.width <= 0 || frame.height <= 0 ||
      frame.rgb.size() != static_cast<size_t>(frame.width) * static_cast<size_t>(frame.height) * 3) {
    throw Error(ErrorCode::kArgument,
                "pixel_feature needs a non-empty frame of width × height × 3 bytes, got " +
                    std::to_string(frame.width) + "×" + std::to_string(frame.height) + " with " +
                    std::to_string(frame.rgb.size()) + " bytes");
  }
  return pixel_feature(frame.view());
}

PixelFeature pixel_feature(const FrameView& frame) {
  validate_frame(frame);
  const size_t stride = frame.row_stride ? frame.row_stride : static_cast<size_t>(frame.width) * 3;
  const cv::Mat image(frame.height, frame.width, CV_8UC3, const_cast<uint8_t*>(frame.data), stride);
  cv::Mat small;
  cv::resize(image, small, cv::Size(kPixelFeatureSide, kPixelFeatureSide), 0, 0, cv::INTER_AREA);
  if (frame.format == PixelFormat::kBGR) cv::cvtColor(small, small, cv::COLOR_BGR2RGB);
  PixelFeature feature(small.data, small.data + small.total() * small.elemSize());
  const double sum = std::accumulate(feature.begin(), feature.end(), 0.0);
  const auto mean = static_cast<float>(sum / static_cast<double>(feature.size()));
  for (float& x : feature) x = (x - mean) / 255.0f;
  normalise(feature, kFrameNormFloor);
  return feature;
}

PixelClip pixel_clip(const std::vector<const PixelFeature*>& frames) {
  PixelClip clip;
  for (const PixelFeature* frame : frames) clip.frames.push_back(*frame);
  for (size_t t = 1; t < clip.frames.size(); ++t) {
    PixelFeature difference(clip.frames[t].size());
    for (size_t i = 0; i < difference.size(); ++i) difference[i] = clip.frames[t][i] - clip.frames[t - 1][i];
    normalise(difference, kDifferenceNormFloor);
    clip.differences.push_back(std::move(difference));
  }
  return clip;
}

PixelScore pixel_score(const PixelClip& query, const PixelClip& reference) {
  if (query.frames.size() != reference.frames.size()) {
    throw Error(ErrorCode::kArgument, "pixel_score compares clips of equal length, got " +
                                      std::to_string(query.frames.size()) + " and " +
                                      std::to_string(reference.frames.size()) + " frames");
  }
  return {mean_dot(query.frames, reference.frames), mean_dot(query.differences, reference.differences)};
}

}  // namespace rarm::eval
