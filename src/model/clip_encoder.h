// SPDX-License-Identifier: Apache-2.0
// The clip encoder (temporal processor, model.md §2.4), shared by rollout and reference clips.
#pragma once

#include <vector>

#include "model/layers.h"
#include "model/weights.h"

namespace rarm {

class ClipEncoder {
 public:
  ClipEncoder(const ModelConfig& config, const ClipEncoderWeights& weights);

  /// T pooled frames, each [G², D], in time order → the clip representation [T·G², C].
  Mat encode(const std::vector<const Mat*>& frames, ThreadPool& pool) const;
  /// The same into `out`; allocates nothing once `out` and this thread's scratch have the clip's size.
  void encode(const std::vector<const Mat*>& frames, ThreadPool& pool, Mat& out) const;

 private:
  const ModelConfig& config_;
  const ClipEncoderWeights& weights_;
  RopeTable rope_;
};

}  // namespace rarm
