// SPDX-License-Identifier: Apache-2.0
#include "model/comparator.h"

#include <cmath>

#include "kernels/kernel_set.h"
#include "model/rope.h"
#include "util/check.h"

namespace rarm {

Comparator::Comparator(const ModelConfig& config, const ComparatorWeights& weights)
    : config_(config),
      weights_(weights),
      rope_(temporal_rope_table(config.temporal_dim / config.comparator_heads, config.clip_length,
                                config.pooled_tokens(), config.temporal_rope_base)) {}

QueryClip Comparator::query(const Mat& clip, ThreadPool& pool) const {
  QueryClip out;
  query(clip, pool, out);
  return out;
}

void Comparator::query(const Mat& clip, ThreadPool& pool, QueryClip& out) const {
  RARM_CHECK(clip.rows() == config_.clip_tokens() && clip.cols() == config_.temporal_dim,
             ErrorCode::kShape, "query clip is ", clip.rows(), "×", clip.cols(), ", expected ",
             config_.clip_tokens(), "×", config_.temporal_dim);
  out.x = clip;
  thread_local Mat h;
  layer_norm(clip, weights_.norm_q, h);
  linear(h, weights_.q, out.q, pool);
  apply_rope(out.q, config_.comparator_heads, rope_, 0);
}

ReferenceClip Comparator::reference(const Mat& clip, ThreadPool& pool) const {
  RARM_CHECK(clip.rows() == config_.clip_tokens() && clip.cols() == config_.temporal_dim,
             ErrorCode::kShape, "reference clip is ", clip.rows(), "×", clip.cols(), ", expected ",
             config_.clip_tokens(), "×", config_.temporal_dim);
  ReferenceClip out;
  Mat h;
  layer_norm(clip, weights_.norm_kv, h);
  linear(h, weights_.k, out.k, pool);
  linear(h, weights_.v, out.v, pool);
  apply_rope(out.k, config_.comparator_heads, rope_, 0);
  const int64_t head_dim = config_.temporal_dim / config_.comparator_heads, keys = out.k.rows();
  const int heads = config_.comparator_heads;
  if (bf16() && keys <= kernels::kMaxPackedKeys) {
    // A bf16 model attends in bf16 too: keys and values packed per head for the bf16 GEMM.
    const int64_t k_size = kernels::packed_size_bf16(keys, head_dim), v_size = kernels::packed_size_bf16(head_dim, keys);
    out.k_bf16.resize(static_cast<size_t>(k_size * heads));
    out.v_bf16.resize(static_cast<size_t>(v_size * heads));
    for (int head = 0; head < heads; ++head) {
      kernels::pack_weights_bf16(keys, head_dim, out.k.data() + head * head_dim, out.k.cols(),
                                 out.k_bf16.data() + head * k_size);
      kernels::pack_transposed_bf16(head_dim, keys, out.v.data() + head * head_dim, out.v.cols(),
                                    out.v_bf16.data() + head * v_size);
    }
  } else if (head_dim % kernels::kPanelWidth == 0 && keys <= kernels::kMaxPackedKeys) {
    const int64_t per_head = kernels::packed_size(keys, head_dim);
    out.k_packed.resize(static_cast<size_t>(per_head * heads));
    for (int head = 0; head < heads; ++head) {
      kernels::pack_weights(keys, head_dim, out.k.data() + head * head_dim, out.k.cols(),
                            out.k_packed.data() + head * per_head);
    }
  }
  return out;
}

void Comparator::attend(const QueryClip& query, const ReferenceClip& ref, int head, float* out_rows) const {
  const int64_t C = config_.temporal_dim, head_dim = C / config_.comparator_heads, c0 = head * head_dim;
  kernels::AttentionArgs args;
  args.n_q = query.q.rows();
  args.n_k = ref.k.rows();
  args.head_dim = head_dim;
  args.q = query.q.data() + c0;
  args.ldq = C;
  args.k = ref.k.data() + c0;
  args.ldk = C;
  args.v = ref.v.data() + c0;
  args.ldv = C;
  args.out = out_rows + c0;
  args.ldo = C;
  args.scale = 1.0f / std::sqrt(static_cast<float>(head_dim));
  const kernels::KernelSet& kernel = kernels::active();
  if (!ref.k_bf16.empty()) {
    kernel.attention_bf16(args, ref.k_bf16.data() + head * kernels::packed_size_bf16(args.n_k, head_dim),
                          ref.v_bf16.data() + head * kernels::packed_size_bf16(head_dim, args.n_k));
  } else if (!ref.k_packed.empty()) {
    kernel.attention_packed_keys(args, ref.k_packed.data() + head * kernels::packed_size(args.n_k, head_dim));
  } else {
    kernel.attention(args);
  }
}

float Comparator::score(const QueryClip& query, const ReferenceClip& ref, ThreadPool& pool,
                        PairTrace* trace) const {
  Mat a(query.q.rows(), config_.temporal_dim), z, h, u;
  for (int head = 0; head < config_.comparator_heads; ++head) attend(query, ref, head, a.data());
  linear(a, weights_.o, z, pool);
  add_residual(z, query.x);
  layer_norm(z, weights_.norm_z, h);
  linear(h, weights_.down, u, pool);
  gelu(u);
  if (trace) {
    trace->z = z;
    trace->u_mean = u.colwise().mean();
  }
  return head(u, 0, u.rows());
}

std::vector<float> Comparator::score_all(const QueryClip& query,
                                         const std::vector<const ReferenceClip*>& refs,
                                         ThreadPool& pool) const {
  std::vector<float> scores;
  score_all(query, refs, pool, scores);
  return scores;
}

void Comparator::score_all(const QueryClip& query, const std::vector<const ReferenceClip*>& refs,
                           ThreadPool& pool, std::vector<float>& scores) const {
  const int64_t M = static_cast<int64_t>(refs.size()), n = query.q.rows(), C = config_.temporal_dim;
  const int64_t c = config_.comparator_proj_dim, rows = kPairBlock * n;
  scores.resize(M);
  // Blocks of pairs run start to end in one task, so their intermediates (kPairBlock·n rows) stay in cache:
  // staged over all M pairs at once, the step moved ~60 MB through memory and ran at memory speed.
  pool.parallel_for((M + kPairBlock - 1) / kPairBlock, [&](int64_t block) {
    const int64_t j0 = block * kPairBlock, pairs = std::min(kPairBlock, M - j0);
    thread_local Mat a, z, h, u;  // the running thread's own, sized once
    a.resize(rows, C);
    z.resize(rows, C);
    h.resize(rows, C);
    u.resize(rows, c);
    for (int64_t j = 0; j < pairs; ++j) {
      for (int head = 0; head < config_.comparator_heads; ++head) attend(query, *refs[j0 + j], head, a.row(j * n).data());
    }
    // linear_rows computes each row as linear() would, so every score is bit-identical to score() of its pair.
    linear_rows(a.data(), C, pairs * n, weights_.o, z.data(), C);
    for (int64_t j = 0; j < pairs; ++j) {
      add_residual_rows(z, j * n, query.x);
      layer_norm_rows(z, j * n, n, weights_.norm_z, h);
    }
    linear_rows(h.data(), C, pairs * n, weights_.down, u.data(), c);
    gelu_rows(u, 0, pairs * n);
    for (int64_t j = 0; j < pairs; ++j) scores[j0 + j] = head(u, j * n, n);
  });
}

float Comparator::head(const Mat& u, int64_t first, int64_t rows) const {
  // mean_rows(u)·w + b, summed row by row so that no temporary is needed.
  const auto w = weights_.head.weight.row(0);
  float total = 0.0f;
  for (int64_t r = first; r < first + rows; ++r) total += u.row(r).dot(w);
  return total / static_cast<float>(rows) + weights_.head.bias(0);
}

}  // namespace rarm
