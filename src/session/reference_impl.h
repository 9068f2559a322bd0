// SPDX-License-Identifier: Apache-2.0
// What a rarm::Reference holds.
#pragma once

#include <memory>
#include <vector>

#include "model/comparator.h"
#include "model/model_impl.h"
#include "rarm/progress_gate.h"
#include "rarm/reference.h"
#include "util/impl_access.h"

namespace rarm::detail {

struct ReferenceImpl {
  std::shared_ptr<const Model> model;
  int frame_count = 0;
  int frame_stride = 1;
  int window_step = 1;
  std::vector<ReferenceClip> clips;  // cached K/V of r_j
  std::vector<float> self_scores;  // M×M, row = query clip
  GateCalibration gate;            // from self_scores
  std::vector<PreparedTransform> transforms;

  const ModelImpl& model_impl() const { return impl_of(*model); }
  int clip_count() const { return static_cast<int>(clips.size()); }
};

/// Frame t (0 = oldest) of the clip of `clip_length` frames ending at frame `last` with `stride`.
inline int64_t clip_frame(int64_t last, int t, int clip_length, int stride) {
  return last - static_cast<int64_t>(clip_length - 1 - t) * stride;
}

}  // namespace rarm::detail
