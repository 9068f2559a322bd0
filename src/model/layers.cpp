// SPDX-License-Identifier: Apache-2.0
#include "model/layers.h"

#include <cmath>

#include "kernels/kernel_set.h"
#include "util/check.h"

namespace rarm {
namespace {
// Rows per task of a threaded GEMM. Fixed, so a row's result never depends on the thread count.
constexpr int64_t kRowChunk = 32;
}  // namespace

void Linear::pack() {
  packed.resize(static_cast<size_t>(kernels::packed_size(weight.rows(), weight.cols())));
  kernels::pack_weights(weight.rows(), weight.cols(), weight.data(), weight.cols(), packed.data());
}

void linear(const Mat& x, const Linear& layer, Mat& out, ThreadPool& pool, int64_t segment_rows) {
  const int64_t n = x.rows(), segment = segment_rows > 0 ? segment_rows : std::max<int64_t>(n, 1);
  out.resize(n, layer.out_dim());
  const kernels::KernelSet& k = kernels::active();
  const float* bias = layer.bias.size() ? layer.bias.data() : nullptr;
  const int64_t chunks_per_segment = (segment + kRowChunk - 1) / kRowChunk;
  pool.parallel_for(n / segment * chunks_per_segment, [&](int64_t task) {
    const int64_t s = task / chunks_per_segment, c = task % chunks_per_segment;
    const int64_t r0 = s * segment + c * kRowChunk, rows = std::min(kRowChunk, segment - c * kRowChunk);
    if (layer.packed.empty()) {
      k.gemm_nt(rows, out.cols(), x.cols(), x.row(r0).data(), x.cols(), layer.weight.data(),
                layer.weight.cols(), bias, out.row(r0).data(), out.cols());
    } else {
      k.gemm_packed(rows, out.cols(), x.cols(), x.row(r0).data(), x.cols(), layer.packed.data(), bias,
                    out.row(r0).data(), out.cols());
    }
  });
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

void gelu(Mat& x) { kernels::active().gelu(x.size(), x.data()); }

void add_residual(Mat& x, const Mat& y, const RowVec* scale) {
  kernels::active().add_scaled(x.rows(), x.cols(), x.data(), x.cols(), y.data(), y.cols(),
                               scale ? scale->data() : nullptr);
}

void add_residual_rows(Mat& x, int64_t first, const Mat& y) {
  kernels::active().add_scaled(y.rows(), x.cols(), x.row(first).data(), x.cols(), y.data(), y.cols(), nullptr);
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
  pool.parallel_for(int64_t{sequences} * heads, [&](int64_t task) {
    const int64_t s = task / heads, c0 = (task % heads) * head_dim;
    kernels::AttentionArgs args;
    args.n_q = n;
    args.n_k = m;
    args.head_dim = head_dim;
    args.q = q.data() + s * n * q.cols() + c0;
    args.ldq = q.cols();
    args.k = k.data() + s * m * k.cols() + c0;
    args.ldk = k.cols();
    args.v = v.data() + s * m * v.cols() + c0;
    args.ldv = v.cols();
    args.out = out.data() + s * n * out.cols() + c0;
    args.ldo = out.cols();
    args.scale = 1.0f / std::sqrt(static_cast<float>(head_dim));
    kernel.attention(args);
  });
}

}  // namespace rarm
