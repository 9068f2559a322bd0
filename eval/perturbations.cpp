// SPDX-License-Identifier: Apache-2.0
#include "perturbations.h"

#include <algorithm>
#include <random>

#include <opencv2/imgproc.hpp>

namespace rarm::eval {
namespace {

cv::Mat as_mat(Image& image) { return cv::Mat(image.height, image.width, CV_8UC3, image.rgb.data()); }

// Applies `edit` to a copy of every frame.
template <typename Edit>
std::vector<Image> map_frames(const std::vector<Image>& frames, Edit edit) {
  std::vector<Image> out = frames;
  for (Image& image : out) {
    cv::Mat m = as_mat(image);
    edit(m);
  }
  return out;
}

void glare(cv::Mat& m) {
  cv::Mat light(m.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  const cv::Point centres[2] = {{m.cols * 3 / 10, m.rows * 4 / 10}, {m.cols * 7 / 10, m.rows * 6 / 10}};
  for (const cv::Point& c : centres) {
    cv::ellipse(light, c, cv::Size(m.cols / 8, m.rows / 12), 20, 0, 360, cv::Scalar(255, 255, 240),
                cv::FILLED);
  }
  cv::GaussianBlur(light, light, cv::Size(0, 0), std::max(1.0, m.cols / 40.0));
  cv::add(m, light, m);  // saturates, like an over-exposed highlight
}

void colour_shift(cv::Mat& m) {
  m.convertTo(m, CV_8UC3, 0.8, 20);  // lower contrast
  std::vector<cv::Mat> channels;
  cv::split(m, channels);
  channels[1] += cv::Scalar(35);  // green tint (RGB order)
  cv::merge(channels, m);
}

void occlusion(cv::Mat& m) {
  cv::rectangle(m, cv::Rect(m.cols / 4, m.rows / 4, m.cols / 2, m.rows / 2), cv::Scalar(128, 128, 128),
                cv::FILLED);
}

void warp(cv::Mat& m) {
  const float w = static_cast<float>(m.cols), h = static_cast<float>(m.rows);
  const cv::Point2f from[4] = {{0, 0}, {w, 0}, {w, h}, {0, h}};
  const cv::Point2f to[4] = {{0.08f * w, 0.05f * h}, {0.95f * w, 0}, {w, 0.92f * h}, {0.02f * w, h}};
  cv::Mat out;
  cv::warpPerspective(m, out, cv::getPerspectiveTransform(from, to), m.size(), cv::INTER_LINEAR,
                      cv::BORDER_REPLICATE);
  out.copyTo(m);
}

std::vector<Image> with_pauses(const std::vector<Image>& frames) {
  const size_t hold = std::max<size_t>(1, frames.size() / 4);
  std::vector<Image> out;
  for (size_t i = 0; i < frames.size(); ++i) {
    out.push_back(frames[i]);
    if (i == frames.size() / 3 || i == 2 * frames.size() / 3) {
      for (size_t k = 0; k < hold; ++k) out.push_back(frames[i]);
    }
  }
  return out;
}

}  // namespace

const std::vector<Perturbation>& all_perturbations() {
  static const std::vector<Perturbation> all = {
      Perturbation::kGlare, Perturbation::kColourShift, Perturbation::kOcclusion, Perturbation::kWarp,
      Perturbation::kSlower, Perturbation::kFaster, Perturbation::kPauses};
  return all;
}

const char* perturbation_name(Perturbation p) {
  switch (p) {
    case Perturbation::kNone: return "clean";
    case Perturbation::kGlare: return "glare";
    case Perturbation::kColourShift: return "colour-shift";
    case Perturbation::kOcclusion: return "occlusion";
    case Perturbation::kWarp: return "warp";
    case Perturbation::kSlower: return "2x-slower";
    case Perturbation::kFaster: return "2x-faster";
    case Perturbation::kPauses: return "pauses";
  }
  return "unknown";
}

std::vector<Image> perturb(const std::vector<Image>& frames, Perturbation p) {
  switch (p) {
    case Perturbation::kNone: return frames;
    case Perturbation::kGlare: return map_frames(frames, glare);
    case Perturbation::kColourShift: return map_frames(frames, colour_shift);
    case Perturbation::kOcclusion: return map_frames(frames, occlusion);
    case Perturbation::kWarp: return map_frames(frames, warp);
    case Perturbation::kSlower: {
      std::vector<Image> out;
      for (const Image& f : frames) out.insert(out.end(), 2, f);
      return out;
    }
    case Perturbation::kFaster: {
      std::vector<Image> out;
      for (size_t i = 0; i < frames.size(); i += 2) out.push_back(frames[i]);
      return out;
    }
    case Perturbation::kPauses: return with_pauses(frames);
  }
  return frames;
}

std::vector<Image> reversed(const std::vector<Image>& frames) { return {frames.rbegin(), frames.rend()}; }

std::vector<Image> frozen(const std::vector<Image>& frames) {
  if (frames.empty()) return {};
  return std::vector<Image>(frames.size(), frames[frames.size() / 2]);
}

std::vector<Image> shuffled(const std::vector<Image>& frames, unsigned seed) {
  std::vector<Image> out = frames;
  std::mt19937 rng(seed);
  std::shuffle(out.begin(), out.end(), rng);
  return out;
}

}  // namespace rarm::eval
