// SPDX-License-Identifier: Apache-2.0
#include "model/layers.h"

#include <cmath>

namespace rarm {
namespace {
// Rows per task of a threaded GEMM. Fixed, so a row's result never depends on the thread count.
constexpr int64_t kRowChunk = 32;
}  // namespace

void linear(const Mat& x, const Linear& layer, Mat& out, ThreadPool& pool, int64_t segment_rows) {
  const int64_t n = x.rows(), segment = segment_rows > 0 ? segment_rows : std::max<int64_t>(n, 1);
  out.resize(n, layer.out_dim());
  const int64_t chunks_per_segment = (segment + kRowChunk - 1) / kRowChunk;
  pool.parallel_for(n / segment * chunks_per_segment, [&](int64_t task) {
    const int64_t s = task / chunks_per_segment, c = task % chunks_per_segment;
    const int64_t r0 = s * segment + c * kRowChunk, rows = std::min(kRowChunk, segment - c * kRowChunk);
    auto y = out.middleRows(r0, rows);
    y.noalias() = x.middleRows(r0, rows) * layer.weight.transpose();
    if (layer.bias.size()) y.rowwise() += layer.bias;
  });
}

void layer_norm(const Mat& x, const LayerNorm& norm, Mat& out) {
  out.resize(x.rows(), x.cols());
  const float inv_n = 1.0f / static_cast<float>(x.cols());
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    const auto row = x.row(r);
    const float mean = row.sum() * inv_n;
    const float var = (row.array() - mean).square().sum() * inv_n;
    const float inv_std = 1.0f / std::sqrt(var + norm.eps);
    out.row(r) = ((row.array() - mean) * inv_std * norm.weight.array() + norm.bias.array()).matrix();
  }
}

void gelu(Mat& x) {
  constexpr float kInvSqrt2 = 0.70710678118654752f;
  x = x.unaryExpr([](float v) { return 0.5f * v * (1.0f + std::erf(v * kInvSqrt2)); });
}

void apply_rope(Mat& x, int heads, const RopeTable& table, int first_row) {
  const int head_dim = static_cast<int>(x.cols()) / heads, half = head_dim / 2;
  for (Eigen::Index r = 0; r < table.cos.rows(); ++r) {
    float* row = x.row(first_row + r).data();
    const float* cs = table.cos.row(r).data();
    const float* sn = table.sin.row(r).data();
    for (int h = 0; h < heads; ++h) {
      float* v = row + h * head_dim;
      for (int d = 0; d < half; ++d) {
        const float a = v[d], b = v[d + half];
        v[d] = a * cs[d] - b * sn[d];
        v[d + half] = b * cs[d + half] + a * sn[d + half];
      }
    }
  }
}

void attention(const Mat& q, const Mat& k, const Mat& v, int heads, Mat& out, ThreadPool& pool,
               int sequences) {
  const int head_dim = static_cast<int>(q.cols()) / heads;
  const int64_t n = q.rows() / sequences, m = k.rows() / sequences;
  const float scale = 1.0f / std::sqrt(static_cast<float>(head_dim));
  out.resize(q.rows(), q.cols());
  pool.parallel_for(int64_t{sequences} * heads, [&](int64_t task) {
    const int64_t s = task / heads;
    const int c0 = static_cast<int>(task % heads) * head_dim;
    const auto qh = q.block(s * n, c0, n, head_dim);
    const auto kh = k.block(s * m, c0, m, head_dim), vh = v.block(s * m, c0, m, head_dim);
    Mat scores = (qh * kh.transpose()) * scale;
    for (Eigen::Index r = 0; r < scores.rows(); ++r) {
      auto row = scores.row(r);
      row = (row.array() - row.maxCoeff()).exp().matrix();
      row /= row.sum();
    }
    out.block(s * n, c0, n, head_dim).noalias() = scores * vh;
  });
}

}  // namespace rarm
