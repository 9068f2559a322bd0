// SPDX-License-Identifier: Apache-2.0
// The frame encoder's interface, and the architectures this build has, chosen by the config's
// `frame_encoder` key. A new architecture is a class implementing FrameEncoder in a file of its own, its
// tensors in the tensor table (model/tensor_table.cpp, which lists only the ViT's so far) and one entry in the
// registry of frame_encoder.cpp.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "model/layers.h"
#include "model/weights.h"

namespace rarm {

/// Preprocessed frames to pooled frame tokens. Immutable; every method is const and safe to call from many
/// threads at once (each call with its own ThreadPool).
class FrameEncoder {
 public:
  virtual ~FrameEncoder() = default;
  /// `frames` frames of 3·S·S floats (CHW, see preprocess_frame) → pooled[f] of [G², D], one batch; each
  /// result is bit-identical to encoding that frame alone. Allocates nothing once `pooled` and this thread's
  /// scratch have the sizes of an earlier call.
  virtual void encode_pooled(const float* const* pixels, int frames, Mat* pooled, ThreadPool& pool) const = 0;
};

/// The values the config's `frame_encoder` may take in this build (the first is the default).
const std::vector<std::string>& frame_encoder_names();

/// The encoder `config.frame_encoder` names, on `weights` (which must outlive it).
std::unique_ptr<const FrameEncoder> make_frame_encoder(const ModelConfig& config, const ModelWeights& weights);

}  // namespace rarm
