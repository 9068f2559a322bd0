// SPDX-License-Identifier: Apache-2.0
// What a rarm::Model holds: its config, weights and the stage objects built on them.
#pragma once

#include <functional>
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

/// Buffers of ModelImpl::encode_frames, reused by a caller that encodes often (a session), so that encoding
/// allocates nothing once they have their sizes.
struct EncodeScratch {
  std::vector<float> pixels;  // preprocessed frames of one batch
  std::vector<const float*> inputs;
};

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

  /// The one encode path of every caller (sessions, references, Model's API): `count` frames (already
  /// validated) → pooled frame tokens [G², D] in pooled[0…count), preprocessed and encoded kEncodeBatch at a
  /// time; `after_batch`, if set, is told how many are done after each batch. Each result is bit-identical
  /// however the frames are batched.
  void encode_frames(const FrameView* frames, size_t count, ThreadPool& pool, EncodeScratch& scratch, Mat* pooled,
                     const std::function<void(size_t done)>& after_batch = {}) const;
  /// The same, allocating: one Mat per frame.
  std::vector<Mat> encode_frames(const std::vector<FrameView>& frames, ThreadPool& pool) const;
};

/// `values` as a rows×cols matrix; throws rarm::Error(kShape) naming `what` when the count differs.
Mat to_mat(const std::vector<float>& values, int rows, int cols, const char* what);

}  // namespace rarm::detail
