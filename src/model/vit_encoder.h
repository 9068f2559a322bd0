// SPDX-License-Identifier: Apache-2.0
// The frame encoder: DINOv3's ViT forward pass (docs/design.md).
#pragma once

#include <vector>

#include "model/frame_encoder.h"
#include "model/layers.h"
#include "model/weights.h"

namespace rarm {

/// The "dinov3_vit" frame encoder. Immutable after construction; every method is const and safe to call from
/// many threads at once (each call with its own ThreadPool).
class VitEncoder final : public FrameEncoder {
 public:
  VitEncoder(const ModelConfig& config, const EncoderWeights& weights);

  /// pixels: 3·S·S floats (CHW) → tokens [1 + R + HW, D]: CLS, registers, patch embeddings (row-major).
  Mat embed(const float* pixels, ThreadPool& pool) const;
  /// `embed` into rows [first_row, first_row + 1 + R + HW) of `tokens`.
  void embed_into(const float* pixels, Mat& tokens, int64_t first_row, ThreadPool& pool) const;
  /// One pre-norm block (attention with 2D RoPE on the patch tokens, MLP, LayerScale), in place, on the
  /// tokens of `frames` frames stacked frame after frame.
  void run_block(int layer, Mat& tokens, ThreadPool& pool, int frames = 1) const;
  /// Final LayerNorm; returns the patch tokens only, [HW, D].
  Mat finish(const Mat& tokens) const;
  /// embed → every block → finish.
  Mat encode(const float* pixels, ThreadPool& pool) const;
  /// The encoder and the spatial pooling (docs/design.md) of `frames` frames as one batch.
  void encode_pooled(const float* const* pixels, int frames, Mat* pooled, ThreadPool& pool) const override;

 private:
  const ModelConfig& config_;
  const EncoderWeights& weights_;
  RopeTable rope_;

  // Embeds and runs every block on the frames' tokens, then normalises their patch rows in place.
  void run(const float* const* pixels, int frames, Mat& tokens, ThreadPool& pool) const;
};

}  // namespace rarm
