// SPDX-License-Identifier: Apache-2.0
#include "model/layers.h"

#include <cmath>

#include "kernels/kernel_set.h"
#include "util/check.h"

namespace rarm {
namespace {
// Tile of one threaded GEMM task. Any tiling gives bit-identical results (each output element is one
// fixed-order dot product), so tiles are sized for balance across threads and cache reuse only.
constexpr int64_t kRowTile = 32;
constexpr int64_t kColumnTile = 4 * kernels::kPanelWidth;
// Query rows per attention task; every query row's softmax is independent of the others.
constexpr int64_t kQueryRowTile = 16;
}  // namespace

void Linear::pack(Precision precision) {
  packed.clear();
  packed_bf16.clear();
  if (precision == Precision::kBF16) {
    packed_bf16.resize(static_cast<size_t>(kernels::packed_size_bf16(weight.rows(), weight.cols())));
    kernels::pack_weights_bf16(weight.rows(), weight.cols(), weight.data(), weight.cols(), packed_bf16.data());
  } else {
    packed.resize(static_cast<size_t>(kernels::packed_size(weight.rows(), weight.cols())));
    kernels::pack_weights(weight.rows(), weight.cols(), weight.data(), weight.cols(), packed.data());
  }
}

namespace {

// Columns [c0, c0 + cols) of rows × layer for `rows` rows of x, on the calling thread.
void linear_tile(const float* x, int64_t ldx, int64_t rows, const Linear& layer, int64_t c0, int64_t cols, float* out,
                 int64_t ldo) {
  const kernels::KernelSet& k = kernels::active();
  const int64_t depth = layer.in_dim();
  const float* bias = layer.bias.size() ? layer.bias.data() + c0 : nullptr;
  if (!layer.packed_bf16.empty()) {
    const int64_t padded = (depth + 1) / 2 * 2;  // bf16 panels hold whole input pairs
    k.gemm_packed_bf16(rows, cols, depth, x, ldx, layer.packed_bf16.data() + c0 * padded, bias, out + c0, ldo);
  } else {
    k.gemm_packed(rows, cols, depth, x, ldx, layer.packed.data() + c0 * depth, bias, out + c0, ldo);
  }
}

void check_packed(const Linear& layer, int64_t in_cols) {
  const bool bf16 = !layer.packed_bf16.empty();
  RARM_CHECK((bf16 || !layer.packed.empty()) && in_cols == layer.in_dim(), ErrorCode::kInternal,
             "linear: input has ", in_cols, " columns for a layer of ", layer.in_dim(),
             bf16 || !layer.packed.empty() ? "" : " that was never packed");
  RARM_CHECK(!bf16 || kernels::active().gemm_packed_bf16, ErrorCode::kInternal,
             "linear: bf16 weights but kernel set '", kernels::active().name, "' has no bf16 GEMM");
}

}  // namespace

void linear(const Mat& x, const Linear& layer, Mat& out, ThreadPool& pool) {
  check_packed(layer, x.cols());
  const int64_t m = x.rows(), n = layer.out_dim();
  out.resize(m, n);
  const int64_t row_tiles = (m + kRowTile - 1) / kRowTile, column_tiles = (n + kColumnTile - 1) / kColumnTile;
  pool.parallel_for(row_tiles * column_tiles, [&](int64_t task) {
    const int64_t r0 = task / column_tiles * kRowTile, c0 = task % column_tiles * kColumnTile;
    linear_tile(x.row(r0).data(), x.cols(), std::min(kRowTile, m - r0), layer, c0, std::min(kColumnTile, n - c0),
                out.row(r0).data(), out.cols());
  });
}

void linear_rows(const float* x, int64_t ldx, int64_t rows, const Linear& layer, float* out, int64_t ldo) {
  check_packed(layer, layer.in_dim());
  linear_tile(x, ldx, rows, layer, 0, layer.out_dim(), out, ldo);
}

void layer_norm(const Mat& x, const LayerNorm& norm, Mat& out) {
  if (&out != &x) out.resize(x.rows(), x.cols());
  kernels::active().layer_norm(x.rows(), x.cols(), x.data(), x.cols(), norm.weight.data(),
                               norm.bias.data(), norm.eps, out.data(), out.cols());
}

void layer_norm_rows(const Mat& x, int64_t first, int64_t count, const LayerNorm& norm, Mat& out) {
  kernels::active().layer_norm(count, x.cols(), x.row(first).data(), x.cols(), norm.weight.data(),
                               norm.bias.data(), norm.eps, out.row(first).data(), out.cols());
}

void gelu(Mat& x) { gelu_rows(x, 0, x.rows()); }

void gelu_rows(Mat& x, int64_t first, int64_t count) {
  kernels::active().gelu(count * x.cols(), x.row(first).data());
}

void add_residual(Mat& x, const Mat& y, const RowVec* scale) {
  kernels::active().add_scaled(x.rows(), x.cols(), x.data(), x.cols(), y.data(), y.cols(),
                               scale ? scale->data() : nullptr);
}

void apply_rope(Mat& x, int heads, const RopeTable& table, int first_row) {
  kernels::active().rope(table.cos.rows(), heads, static_cast<int>(x.cols()) / heads,
                         x.row(first_row).data(), x.cols(), table.cos.data(), table.sin.data(),
                         table.cos.cols());
}

void attention(const Mat& q, const Mat& k, const Mat& v, int heads, Mat& out, ThreadPool& pool,
               int sequences) {
  const int64_t head_dim = q.cols() / heads;
  RARM_CHECK(head_dim <= kernels::kMaxHeadDim, ErrorCode::kShape, "attention head dimension ",
             head_dim, " exceeds the supported maximum ", kernels::kMaxHeadDim);
  const int64_t n = q.rows() / sequences, m = k.rows() / sequences;
  const kernels::KernelSet& kernel = kernels::active();
  out.resize(q.rows(), q.cols());
  // Keys packed per (sequence, head) let both products run on the GEMM micro-kernel; packing costs one pass
  // over k, against the n_q passes the scores make.
  const bool packed_keys = head_dim % kernels::kPanelWidth == 0 && m <= kernels::kMaxPackedKeys;
  const int64_t per_head = kernels::packed_size(m, head_dim);
  thread_local std::vector<float> packed_scratch;
  std::vector<float>& packed = packed_scratch;  // this thread's, also inside the tasks below
  if (packed_keys) {
    packed.resize(static_cast<size_t>(per_head * sequences * heads));
    pool.parallel_for(int64_t{sequences} * heads, [&](int64_t task) {
      const int64_t s = task / heads, c0 = task % heads * head_dim;
      kernels::pack_weights(m, head_dim, k.data() + s * m * k.cols() + c0, k.cols(), packed.data() + task * per_head);
    });
  }
  const int64_t query_tiles = (n + kQueryRowTile - 1) / kQueryRowTile;
  pool.parallel_for(int64_t{sequences} * heads * query_tiles, [&](int64_t task) {
    const int64_t s = task / (heads * query_tiles), c0 = task / query_tiles % heads * head_dim;
    const int64_t q0 = task % query_tiles * kQueryRowTile;
    kernels::AttentionArgs args;
    args.n_q = std::min(kQueryRowTile, n - q0);
    args.n_k = m;
    args.head_dim = head_dim;
    args.q = q.data() + (s * n + q0) * q.cols() + c0;
    args.ldq = q.cols();
    args.k = k.data() + s * m * k.cols() + c0;
    args.ldk = k.cols();
    args.v = v.data() + s * m * v.cols() + c0;
    args.ldv = v.cols();
    args.out = out.data() + (s * n + q0) * out.cols() + c0;
    args.ldo = out.cols();
    args.scale = 1.0f / std::sqrt(static_cast<float>(head_dim));
    if (packed_keys) {
      kernel.attention_packed_keys(args, packed.data() + task / query_tiles * per_head);
    } else {
      kernel.attention(args);
    }
  });
}

}  // namespace rarm
