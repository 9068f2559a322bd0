// SPDX-License-Identifier: Apache-2.0
// Synthetic videos with known motion for the eval tests: a bright square sliding left to right.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "rarm/video.h"

namespace rarm::testing {

constexpr int kSide = 32, kFrames = 40, kSquare = 8;
constexpr uint8_t kBackground = 30;

// The square with its left edge at `left` and top row `top` on a kSide × kSide frame, its edge columns
// shaded by coverage so that every frame of a slide differs from the last.
inline Image square_at(double left, int top = 12) {
  Image image{kSide, kSide, std::vector<uint8_t>(kSide * kSide * 3, kBackground)};
  for (int x = 0; x < kSide; ++x) {
    const double coverage = std::max(0.0, std::min(x + 1.0, left + kSquare) - std::max<double>(x, left));
    const auto value = static_cast<uint8_t>(std::lround(kBackground + coverage * (255 - kBackground)));
    for (int y = top; y < top + kSquare; ++y) {
      for (int c = 0; c < 3; ++c) image.rgb[(y * kSide + x) * 3 + c] = value;
    }
  }
  return image;
}

// kFrames frames of the square sliding across at row `top`.
inline std::vector<Image> moving_square(int top = 12) {
  std::vector<Image> frames;
  for (int t = 0; t < kFrames; ++t) frames.push_back(square_at(t * (kSide - kSquare) / (kFrames - 1.0), top));
  return frames;
}

inline std::vector<Image> reversed_video(std::vector<Image> frames) {
  std::reverse(frames.begin(), frames.end());
  return frames;
}

}  // namespace rarm::testing
