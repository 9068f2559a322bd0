// SPDX-License-Identifier: Apache-2.0
#include "model/vit_encoder.h"

#include "model/pooling.h"
#include "model/rope.h"

namespace rarm {

VitEncoder::VitEncoder(const ModelConfig& config, const EncoderWeights& weights)
    : config_(config), weights_(weights), rope_(encoder_rope_table(config, config.grid(), config.grid())) {}

void VitEncoder::embed_into(const float* pixels, Mat& tokens, int64_t first_row, ThreadPool& pool) const {
  const int S = config_.image_size, P = config_.patch_size, grid = config_.grid();
  const int prefix = config_.prefix_tokens();
  // im2col: one row per patch, ordered (channel, ky, kx) like the conv weight [D, 3, P, P].
  thread_local Mat patches, embedded;
  patches.resize(config_.patch_count(), 3 * P * P);
  for (int gy = 0; gy < grid; ++gy) {
    for (int gx = 0; gx < grid; ++gx) {
      float* row = patches.row(gy * grid + gx).data();
      for (int c = 0; c < 3; ++c) {
        for (int ky = 0; ky < P; ++ky) {
          const float* src = pixels + (static_cast<size_t>(c) * S + gy * P + ky) * S + gx * P;
          std::copy(src, src + P, row + (c * P + ky) * P);
        }
      }
    }
  }
  linear(patches, weights_.patch_embed, embedded, pool);
  tokens.row(first_row) = weights_.cls_token;
  if (config_.encoder_registers > 0) {
    tokens.middleRows(first_row + 1, config_.encoder_registers) = weights_.register_tokens;
  }
  tokens.middleRows(first_row + prefix, config_.patch_count()) = embedded;
}

Mat VitEncoder::embed(const float* pixels, ThreadPool& pool) const {
  Mat tokens(config_.prefix_tokens() + config_.patch_count(), config_.encoder_dim);
  embed_into(pixels, tokens, 0, pool);
  return tokens;
}

void VitEncoder::run_block(int layer, Mat& x, ThreadPool& pool, int frames) const {
  const EncoderLayerWeights& w = weights_.layers[layer];
  const int heads = config_.encoder_heads, prefix = config_.prefix_tokens();
  const int64_t L = prefix + config_.patch_count();
  // Every layer has the same shapes: after the first block nothing here allocates.
  thread_local Mat h, q, k, v, a, hidden, y;
  layer_norm(x, w.norm1, h);
  linear(h, w.q, q, pool);
  linear(h, w.k, k, pool);
  linear(h, w.v, v, pool);
  // CLS and registers carry no position: RoPE turns the patch tokens only.
  for (int f = 0; f < frames; ++f) {
    apply_rope(q, heads, rope_, static_cast<int>(f * L + prefix));
    apply_rope(k, heads, rope_, static_cast<int>(f * L + prefix));
  }
  attention(q, k, v, heads, a, pool, frames);
  linear(a, w.o, y, pool);
  add_residual(x, y, &w.layer_scale1);
  layer_norm(x, w.norm2, h);
  linear(h, w.up, hidden, pool);
  gelu(hidden);
  linear(hidden, w.down, y, pool);
  add_residual(x, y, &w.layer_scale2);
}

void VitEncoder::run(const float* const* pixels, int frames, Mat& tokens, ThreadPool& pool) const {
  const int64_t L = config_.prefix_tokens() + config_.patch_count();
  tokens.resize(frames * L, config_.encoder_dim);
  for (int f = 0; f < frames; ++f) embed_into(pixels[f], tokens, f * L, pool);
  for (int i = 0; i < config_.encoder_layers; ++i) run_block(i, tokens, pool, frames);
  for (int f = 0; f < frames; ++f) {
    layer_norm_rows(tokens, f * L + config_.prefix_tokens(), config_.patch_count(), weights_.norm, tokens);
  }
}

Mat VitEncoder::finish(const Mat& tokens) const {
  Mat patches = tokens.bottomRows(config_.patch_count());
  layer_norm(patches, weights_.norm, patches);
  return patches;
}

Mat VitEncoder::encode(const float* pixels, ThreadPool& pool) const {
  Mat tokens;
  run(&pixels, 1, tokens, pool);
  return tokens.bottomRows(config_.patch_count());
}

void VitEncoder::encode_pooled(const float* const* pixels, int frames, Mat* pooled, ThreadPool& pool) const {
  const int64_t L = config_.prefix_tokens() + config_.patch_count();
  thread_local Mat tokens;
  run(pixels, frames, tokens, pool);
  for (int f = 0; f < frames; ++f) {
    adaptive_avg_pool(tokens.middleRows(f * L + config_.prefix_tokens(), config_.patch_count()), config_.grid(),
                      config_.pool_grid, pooled[f]);
  }
}

}  // namespace rarm
