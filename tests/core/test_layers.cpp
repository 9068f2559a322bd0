// SPDX-License-Identifier: Apache-2.0
// The building blocks against naive double-precision loops and hand-made cases.
#include <cmath>
#include <cstring>
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "model/layers.h"
#include "rarm/error.h"
#include "model/pooling.h"
#include "model/rope.h"

namespace rarm {
namespace {

Mat random_matrix(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> dist(0.0f, 1.0f);
  Mat m(rows, cols);
  for (int i = 0; i < m.size(); ++i) m.data()[i] = dist(rng);
  return m;
}

float max_abs_diff(const Mat& a, const Mat& b) { return (a - b).cwiseAbs().maxCoeff(); }

TEST(Layers, LinearMatchesNaiveLoopAndIsThreadCountInvariant) {
  // 77 rows: two full row tiles and a ragged one.
  const Mat x = random_matrix(77, 19, 1);
  Linear layer{random_matrix(13, 19, 2), random_matrix(1, 13, 3), {}, {}};
  EXPECT_THROW(linear(x, layer, *std::make_unique<Mat>(), *std::make_unique<ThreadPool>(1)), Error);
  layer.pack();
  Mat naive(77, 13);
  for (int r = 0; r < 77; ++r) {
    for (int o = 0; o < 13; ++o) {
      double acc = layer.bias(o);
      for (int i = 0; i < 19; ++i) acc += static_cast<double>(x(r, i)) * layer.weight(o, i);
      naive(r, o) = static_cast<float>(acc);
    }
  }
  ThreadPool one(1), two(2);
  Mat y1, y2;
  linear(x, layer, y1, one);
  linear(x, layer, y2, two);
  EXPECT_LT(max_abs_diff(y1, naive), 1e-4f);
  EXPECT_EQ(0, std::memcmp(y1.data(), y2.data(), y1.size() * sizeof(float)));
  // A row comes out the same whatever rows surround it (stacked sequences are computed as if alone).
  Mat alone;
  linear(x.middleRows(40, 5), layer, alone, two);
  EXPECT_EQ(0, std::memcmp(alone.data(), y1.row(40).data(), alone.size() * sizeof(float)));
  const RowVec bias = layer.bias;
  layer.bias.resize(0);  // a layer without bias
  linear(x, layer, y1, one);
  EXPECT_LT(max_abs_diff(y1, naive.rowwise() - bias), 1e-4f);
}

TEST(Layers, LayerNormMatchesDefinition) {
  const Mat x = random_matrix(5, 33, 4) * 3.0f + Mat::Constant(5, 33, 7.0f);
  const LayerNorm norm{random_matrix(1, 33, 5), random_matrix(1, 33, 6), 1e-5f};
  Mat y;
  layer_norm(x, norm, y);
  for (int r = 0; r < 5; ++r) {
    double mean = 0, var = 0;
    for (int c = 0; c < 33; ++c) mean += x(r, c) / 33.0;
    for (int c = 0; c < 33; ++c) var += (x(r, c) - mean) * (x(r, c) - mean) / 33.0;
    for (int c = 0; c < 33; ++c) {
      const double expected = (x(r, c) - mean) / std::sqrt(var + 1e-5) * norm.weight(c) + norm.bias(c);
      EXPECT_NEAR(y(r, c), expected, 1e-5) << r << "," << c;
    }
  }
}

TEST(Layers, GeluIsTheExactErfForm) {
  Mat x(1, 5);
  x << -3.0f, -0.5f, 0.0f, 0.7f, 4.0f;
  // torch.nn.functional.gelu(torch.tensor([-3, -.5, 0, .7, 4.]), approximate='none')
  const float expected[5] = {-0.00404969f, -0.15426877f, 0.0f, 0.53062544f, 3.99987332f};
  gelu(x);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(x(0, i), expected[i], 1e-6f);
}

TEST(Layers, AttentionMatchesNaiveSoftmax) {
  const int heads = 3, dh = 4, n = 7, m = 9;
  const Mat q = random_matrix(n, heads * dh, 7), k = random_matrix(m, heads * dh, 8);
  const Mat v = random_matrix(m, heads * dh, 9);
  ThreadPool pool(2);
  Mat out;
  attention(q, k, v, heads, out, pool);
  for (int h = 0; h < heads; ++h) {
    for (int i = 0; i < n; ++i) {
      std::vector<double> w(m);
      double total = 0;
      for (int j = 0; j < m; ++j) {
        double dot = 0;
        for (int d = 0; d < dh; ++d) dot += q(i, h * dh + d) * k(j, h * dh + d);
        w[j] = std::exp(dot / std::sqrt(static_cast<double>(dh)));
        total += w[j];
      }
      for (int d = 0; d < dh; ++d) {
        double acc = 0;
        for (int j = 0; j < m; ++j) acc += w[j] / total * v(j, h * dh + d);
        EXPECT_NEAR(out(i, h * dh + d), acc, 1e-5) << "head " << h << " row " << i;
      }
    }
  }
}

TEST(Rope, RotatesHalvesAndSkipsPrefixRows) {
  RopeTable table{Mat(1, 4), Mat(1, 4)};
  const double a0 = 0.3, a1 = 1.1;
  table.cos << std::cos(a0), std::cos(a1), std::cos(a0), std::cos(a1);
  table.sin << std::sin(a0), std::sin(a1), std::sin(a0), std::sin(a1);
  Mat x(2, 8);  // row 0 is a prefix token, row 1 is rotated; 2 heads of 4
  x << 1, 2, 3, 4, 5, 6, 7, 8, 1, 2, 3, 4, 5, 6, 7, 8;
  apply_rope(x, 2, table, /*first_row=*/1);
  EXPECT_FLOAT_EQ(x(0, 0), 1.0f);
  // Dim d pairs with d + 2 inside each head: (x_d, x_{d+2}) turns by the angle of d.
  EXPECT_NEAR(x(1, 0), 1 * std::cos(a0) - 3 * std::sin(a0), 1e-6);
  EXPECT_NEAR(x(1, 2), 3 * std::cos(a0) + 1 * std::sin(a0), 1e-6);
  EXPECT_NEAR(x(1, 5), 6 * std::cos(a1) - 8 * std::sin(a1), 1e-6);
  EXPECT_NEAR(x(1, 7), 8 * std::cos(a1) + 6 * std::sin(a1), 1e-6);
}

TEST(Rope, Dinov3PeriodsAreTheReleasedBf16Values) {
  ModelConfig c;
  c.encoder_dim = 384;
  c.encoder_heads = 6;
  const double released[16] = {1.0,     1.3359375, 1.78125, 2.375,  3.15625, 4.21875,
                               5.625,   7.5,       10.0,    13.3125, 17.75,  23.75,
                               31.625,  42.25,     56.25,   75.0};
  const std::vector<double> periods = encoder_rope_periods(c);
  ASSERT_EQ(periods.size(), 16u);
  for (int j = 0; j < 16; ++j) EXPECT_EQ(periods[j], released[j]) << j;
  c.encoder_rope_bf16_periods = false;
  EXPECT_NEAR(encoder_rope_periods(c)[4], std::pow(100.0, 0.25), 1e-12);
}

TEST(Rope, EncoderTableUsesYThenXPerHalf) {
  ModelConfig c;
  c.encoder_dim = 16;
  c.encoder_heads = 2;  // head_dim 8: dims 0-1 turn with y, 2-3 with x, then the same again
  const RopeTable t = encoder_rope_table(c, 2, 3);
  const double two_pi = 2 * M_PI;
  const std::vector<double> p = encoder_rope_periods(c);
  const int row = 1 * 3 + 2;  // patch (y 1, x 2): centres y = 0.5, x = 2/3
  const double y = (1 + 0.5) / 2 * 2 - 1, x = (2 + 0.5) / 3 * 2 - 1;
  EXPECT_NEAR(t.sin(row, 1), std::sin(two_pi * y / p[1]), 1e-6);
  EXPECT_NEAR(t.sin(row, 2), std::sin(two_pi * x / p[0]), 1e-6);
  EXPECT_NEAR(t.sin(row, 5), std::sin(two_pi * y / p[1]), 1e-6);
  EXPECT_NEAR(t.cos(row, 7), std::cos(two_pi * x / p[1]), 1e-6);
}

TEST(Rope, TemporalTableTurnsByFrameIndex) {
  const RopeTable t = temporal_rope_table(4, 3, 2, 10000.0);
  // Tokens 4 and 5 belong to frame 2; inv_freq = {1, 10000^-0.5}.
  EXPECT_NEAR(t.sin(4, 0), std::sin(2.0), 1e-6);
  EXPECT_NEAR(t.sin(5, 1), std::sin(2.0 / 100.0), 1e-6);
  EXPECT_NEAR(t.cos(5, 3), std::cos(2.0 / 100.0), 1e-6);
  EXPECT_FLOAT_EQ(t.cos(1, 0), 1.0f);
}

TEST(Rope, Bf16RoundingIsNearestEven) {
  EXPECT_EQ(round_to_bf16(1.0f), 1.0f);
  EXPECT_EQ(round_to_bf16(1.00390625f), 1.0f);       // exactly half way to the next: stays even
  EXPECT_EQ(round_to_bf16(1.01171875f), 1.015625f);  // half way from an odd value: rounds up
  EXPECT_EQ(round_to_bf16(1.0040f), 1.0078125f);
  EXPECT_TRUE(std::isinf(round_to_bf16(INFINITY)));
}

TEST(Pooling, OverlappingCellsFollowAdaptiveAvgPool) {
  // A 4×4 grid pooled to 3×3: cells cover rows/cols [0,2), [1,3), [2,4).
  Mat x(16, 1);
  for (int i = 0; i < 16; ++i) x(i, 0) = static_cast<float>(i);
  const Mat p = adaptive_avg_pool(x, 4, 3);
  EXPECT_FLOAT_EQ(p(0, 0), (0 + 1 + 4 + 5) / 4.0f);
  EXPECT_FLOAT_EQ(p(4, 0), (5 + 6 + 9 + 10) / 4.0f);
  EXPECT_FLOAT_EQ(p(8, 0), (10 + 11 + 14 + 15) / 4.0f);
  // 14 → 4 (ViT-S/16 at 224): cells [0,4), [3,7), [7,11), [10,14).
  Mat y = Mat::Zero(196, 1);
  y(3 * 14 + 3, 0) = 16.0f;  // patch (3, 3) lies in cells 0 and 1 on both axes
  const Mat q = adaptive_avg_pool(y, 14, 4);
  EXPECT_FLOAT_EQ(q(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(q(1, 0), 1.0f);
  EXPECT_FLOAT_EQ(q(5, 0), 1.0f);
  EXPECT_FLOAT_EQ(q(2, 0), 0.0f);
}

}  // namespace
}  // namespace rarm
