// SPDX-License-Identifier: Apache-2.0
#include "model/comparator.h"

#include <cmath>

#include "kernels/kernel_set.h"
#include "model/rope.h"
#include "util/check.h"

namespace rarm {
namespace {

// What the folded-attention kernels read (kernels::FoldedAttentionArgs): each head's keys packed one after
// another, and F packed as an [C, heads·n_k] weight, by `pack` (pack_weights or pack_weights_bf16) into
// `size(n, k)` elements each.
template <typename T, typename Pack, typename Size>
void pack_pair_operands(const Mat& k, const Mat& folded, int64_t heads, Pack pack, Size size, std::vector<T>& keys,
                        std::vector<T>& folded_packed) {
  const int64_t head_dim = k.cols() / heads, per_head = size(k.rows(), head_dim);
  keys.resize(static_cast<size_t>(per_head * heads));
  for (int64_t head = 0; head < heads; ++head) {
    pack(k.rows(), head_dim, k.data() + head * head_dim, k.cols(), keys.data() + head * per_head);
  }
  folded_packed.resize(static_cast<size_t>(size(folded.rows(), folded.cols())));
  pack(folded.rows(), folded.cols(), folded.data(), folded.cols(), folded_packed.data());
}

}  // namespace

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
  const int64_t C = config_.temporal_dim, heads = config_.comparator_heads, head_dim = C / heads;
  const int64_t keys = out.k.rows();
  // The output projection is linear, so it folds into each reference clip's values once:
  // softmax(q·kᵀ)·v·W_oᵀ = softmax(q·kᵀ)·(v·W_oᵀ), which leaves the pair one GEMM instead of two.
  Mat folded(C, heads * keys);
  for (int64_t head = 0; head < heads; ++head) {
    folded.middleCols(head * keys, keys).noalias() =
        weights_.o.weight.middleCols(head * head_dim, head_dim) * out.v.middleCols(head * head_dim, head_dim).transpose();
  }
  if (bf16()) {
    pack_pair_operands(out.k, folded, heads, kernels::pack_weights_bf16, kernels::packed_size_bf16, out.k_bf16,
                       out.folded_bf16);
  } else {
    pack_pair_operands(out.k, folded, heads, kernels::pack_weights, kernels::packed_size, out.k_packed,
                       out.folded_packed);
  }
  return out;
}

void Comparator::attend(const QueryClip& query, const ReferenceClip& ref, float* z_rows) const {
  const int64_t C = config_.temporal_dim;
  kernels::FoldedAttentionArgs args;
  args.n_q = query.q.rows();
  args.n_k = ref.k.rows();
  args.heads = config_.comparator_heads;
  args.head_dim = C / args.heads;
  args.out_dim = C;
  args.q = query.q.data();
  args.ldq = C;
  args.bias = weights_.o.bias.size() ? weights_.o.bias.data() : nullptr;
  args.out = z_rows;
  args.ldo = C;
  args.scale = 1.0f / std::sqrt(static_cast<float>(args.head_dim));
  const kernels::KernelSet& kernel = kernels::active();
  if (!ref.k_bf16.empty()) {
    kernel.folded_attention_bf16(args, ref.k_bf16.data(), ref.folded_bf16.data());
  } else {
    kernel.folded_attention(args, ref.k_packed.data(), ref.folded_packed.data());
  }
  kernel.add_scaled(args.n_q, C, z_rows, C, query.x.data(), query.x.cols(), nullptr);
}

void Comparator::size_scratch(const QueryClip& query, PairScratch& scratch) const {
  const int64_t rows = kPairBlock * query.q.rows();
  scratch.z.resize(rows, config_.temporal_dim);
  scratch.h.resize(rows, config_.temporal_dim);
  scratch.u.resize(rows, config_.comparator_proj_dim);
}

void Comparator::score_block(const QueryClip& query, const ReferenceClip* const* refs, int64_t pairs, float* scores,
                             PairScratch& scratch, PairTrace* trace) const {
  const int64_t n = query.q.rows(), C = config_.temporal_dim, c = config_.comparator_proj_dim;
  Mat &z = scratch.z, &h = scratch.h, &u = scratch.u;
  for (int64_t j = 0; j < pairs; ++j) {
    attend(query, *refs[j], z.row(j * n).data());
    layer_norm_rows(z, j * n, n, weights_.norm_z, h);
  }
  linear_rows(h.data(), C, pairs * n, weights_.down, u.data(), c);
  gelu_rows(u, 0, pairs * n);
  for (int64_t j = 0; j < pairs; ++j) scores[j] = head(u, j * n, n);
  if (trace) {
    trace->z = z.topRows(n);
    trace->u_mean = u.topRows(n).colwise().mean();
  }
}

float Comparator::score(const QueryClip& query, const ReferenceClip& ref, PairTrace* trace) const {
  const ReferenceClip* refs[] = {&ref};
  PairScratch scratch;
  size_scratch(query, scratch);
  float g = 0.0f;
  score_block(query, refs, 1, &g, scratch, trace);
  return g;
}

std::vector<float> Comparator::score_all(const QueryClip& query,
                                         const std::vector<const ReferenceClip*>& refs,
                                         ThreadPool& pool) const {
  std::vector<float> scores;
  std::vector<PairScratch> scratch;
  score_all(query, refs, pool, scores, scratch);
  return scores;
}

void Comparator::score_all(const QueryClip& query, const std::vector<const ReferenceClip*>& refs,
                           ThreadPool& pool, std::vector<float>& scores,
                           std::vector<PairScratch>& scratch) const {
  const int64_t M = static_cast<int64_t>(refs.size());
  scores.resize(M);
  scratch.resize(static_cast<size_t>(pool.size()));
  for (PairScratch& s : scratch) size_scratch(query, s);
  // Blocks of pairs run start to end in one task, so their intermediates (kPairBlock·n rows) stay in cache:
  // staged over all M pairs at once, the step moved ~60 MB through memory and ran at memory speed.
  // Every pair is computed the same way whatever its block, so each score equals score() of its pair.
  pool.parallel_for_slots((M + kPairBlock - 1) / kPairBlock, [&](int64_t block, int slot) {
    const int64_t j0 = block * kPairBlock;
    score_block(query, refs.data() + j0, std::min(kPairBlock, M - j0), scores.data() + j0, scratch[slot], nullptr);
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
