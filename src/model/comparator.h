// SPDX-License-Identifier: Apache-2.0
// The cross-attention comparator and head (model.md §2.5): g(X, Y), how well rollout clip X matches
// reference clip Y. Q(X) is computed once per rollout clip, K/V(Y) once per reference clip; per pair only
// the attention and the small tail remain.
#pragma once

#include <vector>

#include "model/layers.h"
#include "model/weights.h"

namespace rarm {

/// Projections of a rollout clip: the clip itself (for the residual) and Q with temporal RoPE.
struct QueryClip {
  Mat x;
  Mat q;
};

/// Cached projections of a reference clip: K with temporal RoPE and V (kept for tests and debugging), and
/// what the pair kernel reads: each head's keys packed, and the values with the output projection folded in
/// (kernels::FoldedAttentionArgs), in f32 or, for a bf16 model, in bf16.
struct ReferenceClip {
  Mat k;
  Mat v;
  std::vector<float> k_packed, folded_packed;
  std::vector<uint16_t> k_bf16, folded_bf16;
};

/// What one thread of score_all works in: a block of pairs' intermediates. The caller keeps one per pool
/// slot, so that score_all sizes them on the calling thread and a later call allocates nothing.
struct PairScratch {
  Mat z, h, u;
};

/// Intermediate values of one pair, for tests and debugging.
struct PairTrace {
  Mat z;       // [n, C] after the residual
  RowVec u_mean;  // [c] mean over tokens of GELU(down_proj(LN_z(Z)))
};

class Comparator {
 public:
  Comparator(const ModelConfig& config, const ComparatorWeights& weights);

  QueryClip query(const Mat& clip, ThreadPool& pool) const;
  /// The same into `out` (no allocation once `out` has a clip's sizes).
  void query(const Mat& clip, ThreadPool& pool, QueryClip& out) const;
  ReferenceClip reference(const Mat& clip, ThreadPool& pool) const;
  /// g for one pair.
  float score(const QueryClip& query, const ReferenceClip& ref, PairTrace* trace = nullptr) const;
  /// g(query, refs[j]) for every j in one batch, blocks of pairs spread over the pool.
  std::vector<float> score_all(const QueryClip& query, const std::vector<const ReferenceClip*>& refs,
                               ThreadPool& pool) const;
  /// The same into `scores` (resized to refs.size()), working in `scratch` (resized to pool.size()).
  /// Allocates nothing once both have the sizes of an earlier call with as many references and this pool.
  void score_all(const QueryClip& query, const std::vector<const ReferenceClip*>& refs, ThreadPool& pool,
                 std::vector<float>& scores, std::vector<PairScratch>& scratch) const;

 private:
  const ModelConfig& config_;
  const ComparatorWeights& weights_;
  RopeTable rope_;

  // Whether the model was loaded with bf16 linear layers (Precision::kBF16); it then attends in bf16 too.
  bool bf16() const { return !weights_.q.packed_bf16.empty(); }
  // Pairs per task of score_all.
  static constexpr int64_t kPairBlock = 4;
  // z = x + o_proj(attention of every query row to `ref`), into z_rows [n, C].
  void attend(const QueryClip& query, const ReferenceClip& ref, float* z_rows) const;
  // Sizes `scratch` for blocks of kPairBlock pairs with `query`.
  void size_scratch(const QueryClip& query, PairScratch& scratch) const;
  // Scores of `pairs` consecutive references into scores[0, pairs), each pair start to end on this thread.
  void score_block(const QueryClip& query, const ReferenceClip* const* refs, int64_t pairs, float* scores,
                   PairScratch& scratch, PairTrace* trace) const;
  // The head on rows [first, first + rows) of GELU(down(LN(z))): the pair's score.
  float head(const Mat& u, int64_t first, int64_t rows) const;
};

}  // namespace rarm
