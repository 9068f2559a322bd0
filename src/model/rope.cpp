// SPDX-License-Identifier: Apache-2.0
#include "model/rope.h"

#include <cmath>
#include <cstdint>
#include <cstring>

namespace rarm {

float round_to_bf16(float x) {
  uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  if ((bits & 0x7f800000u) != 0x7f800000u) {  // leave inf and nan alone
    bits += 0x7fffu + ((bits >> 16) & 1u);
  }
  bits &= 0xffff0000u;
  float out;
  std::memcpy(&out, &bits, sizeof out);
  return out;
}

std::vector<double> encoder_rope_periods(const ModelConfig& config) {
  const int head_dim = config.encoder_dim / config.encoder_heads;
  std::vector<double> periods(head_dim / 4);
  for (size_t j = 0; j < periods.size(); ++j) {
    periods[j] = std::pow(config.encoder_rope_base, 4.0 * static_cast<double>(j) / head_dim);
    if (config.encoder_rope_bf16_periods) {
      periods[j] = round_to_bf16(static_cast<float>(periods[j]));
    }
  }
  return periods;
}

RopeTable encoder_rope_table(const ModelConfig& config, int grid_h, int grid_w) {
  const std::vector<double> periods = encoder_rope_periods(config);
  const int quarter = static_cast<int>(periods.size()), head_dim = 4 * quarter;
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  RopeTable t{Mat(grid_h * grid_w, head_dim), Mat(grid_h * grid_w, head_dim)};
  for (int i = 0; i < grid_h; ++i) {
    for (int j = 0; j < grid_w; ++j) {
      const double coord[2] = {(i + 0.5) / grid_h * 2.0 - 1.0, (j + 0.5) / grid_w * 2.0 - 1.0};
      const int row = i * grid_w + j;
      for (int d = 0; d < head_dim; ++d) {
        const int e = d % (2 * quarter);
        const double angle = kTwoPi * coord[e / quarter] / periods[e % quarter];
        t.cos(row, d) = static_cast<float>(std::cos(angle));
        t.sin(row, d) = static_cast<float>(std::sin(angle));
      }
    }
  }
  return t;
}

RopeTable temporal_rope_table(int head_dim, int frames, int tokens_per_frame, double base) {
  const int half = head_dim / 2, rows = frames * tokens_per_frame;
  RopeTable t{Mat(rows, head_dim), Mat(rows, head_dim)};
  for (int r = 0; r < rows; ++r) {
    const double frame = r / tokens_per_frame;
    for (int i = 0; i < half; ++i) {
      const double angle = frame * std::pow(base, -2.0 * i / head_dim);
      t.cos(r, i) = t.cos(r, i + half) = static_cast<float>(std::cos(angle));
      t.sin(r, i) = t.sin(r, i + half) = static_cast<float>(std::sin(angle));
    }
  }
  return t;
}

}  // namespace rarm
