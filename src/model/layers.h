// SPDX-License-Identifier: Apache-2.0
// The building blocks every stage uses: row-major f32 matrices (one token per row), Linear, LayerNorm,
// GELU, multi-head attention and rotary embeddings, computed by the active kernel set (kernels/kernel_set.h).
// Work is split into tiles whose results do not depend on the split, so the result is the same for any
// thread count.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "rarm/model.h"
#include "rarm/thread_pool.h"

namespace rarm {

using Mat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowVec = Eigen::Matrix<float, 1, Eigen::Dynamic>;

/// y = x·Wᵀ + b, weight [out, in] as stored in the checkpoint; `bias` empty when the layer has none.
struct Linear {
  Mat weight;
  RowVec bias;
  /// `weight` in the GEMM's panel order (kernels::pack_weights), f32 or bf16: `pack` fills one of them.
  std::vector<float> packed;
  std::vector<uint16_t> packed_bf16;
  int in_dim() const { return static_cast<int>(weight.cols()); }
  int out_dim() const { return static_cast<int>(weight.rows()); }
  /// Packs `weight` for `precision`'s GEMM (and drops the other packing); again after changing `weight`.
  void pack(Precision precision = Precision::kF32);
};

struct LayerNorm {
  RowVec weight;
  RowVec bias;
  float eps = 1e-5f;
};

/// Rotation tables for rotate-half RoPE: row r rotates row (first_row + r) of its input; [rows, head_dim].
struct RopeTable {
  Mat cos;
  Mat sin;
};

/// out = x·Wᵀ + b (out is resized); the layer must be packed. Every row comes out bit-identical whatever
/// the thread count and whatever other rows x holds (stacked sequences are computed as if alone).
void linear(const Mat& x, const Linear& layer, Mat& out, ThreadPool& pool);
/// The same for `rows` rows of x (leading dimension ldx) into out (ldo), on the calling thread alone: for
/// work that is already split across threads. Bit-identical to `linear`'s rows.
void linear_rows(const float* x, int64_t ldx, int64_t rows, const Linear& layer, float* out, int64_t ldo);
/// Row-wise LayerNorm (biased variance), out may alias x.
void layer_norm(const Mat& x, const LayerNorm& norm, Mat& out);
/// LayerNorm of rows [first, first + count) of x into the same rows of out, which must have x's shape
/// (or be x).
void layer_norm_rows(const Mat& x, int64_t first, int64_t count, const LayerNorm& norm, Mat& out);
/// Exact (erf) GELU in place.
void gelu(Mat& x);
/// GELU of rows [first, first + count) of x, in place.
void gelu_rows(Mat& x, int64_t first, int64_t count);
/// x += y, or x += y ⊙ scale per column when `scale` is given (LayerScale).
void add_residual(Mat& x, const Mat& y, const RowVec* scale = nullptr);
/// Applies rotate-half RoPE to every head of rows [first_row, first_row + table rows) of x, in place.
void apply_rope(Mat& x, int heads, const RopeTable& table, int first_row);
/// softmax(q_h·k_hᵀ/√d_h)·v_h for every head h; q [n, C], k and v [m, C] → out [n, C]. With
/// `sequences` > 1, q, k and v each stack that many independent sequences of equal length, and each
/// attends only within its own.
void attention(const Mat& q, const Mat& k, const Mat& v, int heads, Mat& out, ThreadPool& pool,
               int sequences = 1);

}  // namespace rarm
