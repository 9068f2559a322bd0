// SPDX-License-Identifier: Apache-2.0
#include "model/clip_encoder.h"

#include "model/rope.h"
#include "util/check.h"

namespace rarm {

ClipEncoder::ClipEncoder(const ModelConfig& config, const ClipEncoderWeights& weights)
    : config_(config),
      weights_(weights),
      rope_(temporal_rope_table(config.temporal_dim / config.temporal_heads, config.clip_length,
                                config.pooled_tokens(), config.temporal_rope_base)) {}

Mat ClipEncoder::encode(const std::vector<const Mat*>& frames, ThreadPool& pool) const {
  Mat x;
  encode(frames, pool, x);
  return x;
}

void ClipEncoder::encode(const std::vector<const Mat*>& frames, ThreadPool& pool, Mat& x) const {
  const int T = config_.clip_length, g2 = config_.pooled_tokens();
  RARM_CHECK(static_cast<int>(frames.size()) == T, ErrorCode::kArgument, "a clip needs ", T,
             " frames, got ", frames.size());
  thread_local Mat tokens, h, q, k, v, a, hidden, y;
  tokens.resize(T * g2, config_.encoder_dim);
  for (int t = 0; t < T; ++t) {
    RARM_CHECK(frames[t]->rows() == g2 && frames[t]->cols() == config_.encoder_dim,
               ErrorCode::kShape, "clip frame ", t, " is ", frames[t]->rows(), "×", frames[t]->cols(),
               ", expected ", g2, "×", config_.encoder_dim);
    tokens.middleRows(t * g2, g2) = *frames[t];
  }
  const ClipEncoderWeights& w = weights_;
  const int heads = config_.temporal_heads;
  linear(tokens, w.in_proj, x, pool);
  layer_norm(x, w.norm1, h);
  linear(h, w.q, q, pool);
  linear(h, w.k, k, pool);
  linear(h, w.v, v, pool);
  apply_rope(q, heads, rope_, 0);
  apply_rope(k, heads, rope_, 0);
  attention(q, k, v, heads, a, pool);
  linear(a, w.o, y, pool);
  add_residual(x, y);
  layer_norm(x, w.norm2, h);
  linear(h, w.up, hidden, pool);
  gelu(hidden);
  linear(hidden, w.down, y, pool);
  add_residual(x, y);
  layer_norm(x, w.norm_out, x);
}

}  // namespace rarm
