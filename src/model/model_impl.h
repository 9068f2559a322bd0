// SPDX-License-Identifier: Apache-2.0
// What a rarm::Model holds: its config, weights and the stage objects built on them.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "model/clip_encoder.h"
#include "model/comparator.h"
#include "model/frame_encoder.h"
#include "model/weights.h"
#include "rarm/model.h"

namespace rarm::detail {

/// Frames encoded per call when many are at hand (a reference, push_all): enough rows for large GEMMs, few
/// enough to bound the activations' memory.
constexpr size_t kEncodeBatch = 8;

struct ModelImpl {
  // The stage objects keep references to `config` and `weights`: ModelImpl never moves (held by pointer).
  ModelImpl(std::string file_path, ModelConfig model_config, ModelWeights model_weights)
      : path(std::move(file_path)),
        config(std::move(model_config)),
        weights(std::move(model_weights)),
        encoder(make_frame_encoder(config, weights)),
        clip_encoder(config, weights.temporal),
        comparator(config, weights.comparator) {}
  ModelImpl(const ModelImpl&) = delete;
  ModelImpl& operator=(const ModelImpl&) = delete;

  std::string path;
  ModelConfig config;
  ModelWeights weights;
  std::unique_ptr<const FrameEncoder> encoder;  ///< the one `config.frame_encoder` names
  ClipEncoder clip_encoder;
  Comparator comparator;
  Precision precision = Precision::kF32;
  std::vector<TensorDescription> tensors;
  int64_t parameter_count = 0;

  /// Frame → pooled frame tokens [G², D].
  Mat encode_frame(const FrameView& frame, ThreadPool& pool) const;
  /// Several frames → pooled frame tokens, encoded as one batch; each result is bit-identical to
  /// `encode_frame` of that frame.
  std::vector<Mat> encode_frames(const std::vector<FrameView>& frames, ThreadPool& pool) const;
  /// Preprocessed frames (3·S·S floats each, see `preprocess_frame`) → pooled frame tokens, one batch.
  std::vector<Mat> encode_preprocessed(const std::vector<const float*>& pixels, ThreadPool& pool) const;
};

/// `values` as a rows×cols matrix; throws rarm::Error(kShape) naming `what` when the count differs.
Mat to_mat(const std::vector<float>& values, int rows, int cols, const char* what);

}  // namespace rarm::detail
