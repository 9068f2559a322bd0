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

/// Cached projections of a reference clip: K with temporal RoPE, and V; packed per head for the attention
/// kernels when the shapes allow it: K in f32 (kernels::attention_packed_keys), or K and V in bf16 for a
/// bf16 model (kernels::attention_bf16).
struct ReferenceClip {
  Mat k;
  Mat v;
  std::vector<float> k_packed;
  std::vector<uint16_t> k_bf16, v_bf16;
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
  float score(const QueryClip& query, const ReferenceClip& ref, ThreadPool& pool,
              PairTrace* trace = nullptr) const;
  /// g(query, refs[j]) for every j in one batch: the pairs' tails run as GEMMs over all of them.
  std::vector<float> score_all(const QueryClip& query, const std::vector<const ReferenceClip*>& refs,
                               ThreadPool& pool) const;
  /// The same into `scores` (resized to refs.size()). Allocates nothing once `scores` and this thread's
  /// scratch have the sizes of an earlier call with as many references.
  void score_all(const QueryClip& query, const std::vector<const ReferenceClip*>& refs, ThreadPool& pool,
                 std::vector<float>& scores) const;

 private:
  const ModelConfig& config_;
  const ComparatorWeights& weights_;
  RopeTable rope_;

  // Whether the model was loaded with bf16 linear layers (Precision::kBF16); it then attends in bf16 too.
  bool bf16() const { return !weights_.q.packed_bf16.empty(); }
  // Pairs per task of score_all.
  static constexpr int64_t kPairBlock = 4;
  // Attention of every query row to `ref` for one head, into that head's columns of out_rows [n, C].
  void attend(const QueryClip& query, const ReferenceClip& ref, int head, float* out_rows) const;
  // The head on rows [first, first + rows) of GELU(down(LN(z))): the pair's score.
  float head(const Mat& u, int64_t first, int64_t rows) const;
};

}  // namespace rarm
