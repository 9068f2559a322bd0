// SPDX-License-Identifier: Apache-2.0
#include "model/comparator.h"

#include "model/rope.h"
#include "util/check.h"

namespace rarm {

Comparator::Comparator(const ModelConfig& config, const ComparatorWeights& weights)
    : config_(config),
      weights_(weights),
      rope_(temporal_rope_table(config.temporal_dim / config.comparator_heads, config.clip_length,
                                config.pooled_tokens(), config.temporal_rope_base)) {}

QueryClip Comparator::query(const Mat& clip, ThreadPool& pool) const {
  RARM_CHECK(clip.rows() == config_.clip_tokens() && clip.cols() == config_.temporal_dim,
             ErrorCode::kShape, "query clip is ", clip.rows(), "×", clip.cols(), ", expected ",
             config_.clip_tokens(), "×", config_.temporal_dim);
  QueryClip out{clip, Mat()};
  Mat h;
  layer_norm(clip, weights_.norm_q, h);
  linear(h, weights_.q, out.q, pool);
  apply_rope(out.q, config_.comparator_heads, rope_, 0);
  return out;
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
  return out;
}

float Comparator::score(const QueryClip& query, const ReferenceClip& ref, ThreadPool& pool,
                        PairTrace* trace) const {
  Mat a, z, h;
  attention(query.q, ref.k, ref.v, config_.comparator_heads, a, pool);
  linear(a, weights_.o, z, pool);
  z += query.x;
  layer_norm(z, weights_.norm_z, h);
  Mat u;
  linear(h, weights_.down, u, pool);
  gelu(u);
  const RowVec u_mean = u.colwise().mean();
  if (trace) {
    trace->z = z;
    trace->u_mean = u_mean;
  }
  return u_mean.dot(weights_.head.weight.row(0)) + weights_.head.bias(0);
}

std::vector<float> Comparator::score_all(const QueryClip& query,
                                         const std::vector<const ReferenceClip*>& refs,
                                         ThreadPool& pool) const {
  const int64_t M = static_cast<int64_t>(refs.size()), n = query.q.rows();
  const int heads = config_.comparator_heads;
  // Attention outputs of all pairs stacked: rows [j·n, (j+1)·n) belong to reference j.
  Mat a(M * n, config_.temporal_dim);
  // Pairs run in parallel; inside a task, the per-head split of attention() runs serially.
  pool.parallel_for(M, [&](int64_t j) {
    Mat aj;
    attention(query.q, refs[j]->k, refs[j]->v, heads, aj, pool);
    a.middleRows(j * n, n) = aj;
  });
  // Segmented by pair, so each score is bit-identical to score() of that pair alone.
  Mat z, h, u;
  linear(a, weights_.o, z, pool, n);
  for (int64_t j = 0; j < M; ++j) z.middleRows(j * n, n) += query.x;
  layer_norm(z, weights_.norm_z, h);
  linear(h, weights_.down, u, pool, n);
  gelu(u);
  std::vector<float> scores(M);
  for (int64_t j = 0; j < M; ++j) {
    const RowVec u_mean = u.middleRows(j * n, n).colwise().mean();
    scores[j] = u_mean.dot(weights_.head.weight.row(0)) + weights_.head.bias(0);
  }
  return scores;
}

}  // namespace rarm
