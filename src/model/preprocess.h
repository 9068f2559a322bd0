// SPDX-License-Identifier: Apache-2.0
// Frame preprocessing (model.md §2.1), bit-identical to tools/rarm_ref/preprocess.py.
#pragma once

#include "rarm/config.h"
#include "rarm/frame.h"

namespace rarm {

/// Square resize to S×S (cv::resize, INTER_AREA when neither side grows, INTER_LINEAR otherwise),
/// /255, per-channel (x − mean)/std; writes 3·S·S floats, channel-major (CHW, RGB), to `out`.
void preprocess_frame(const FrameView& frame, const ModelConfig& config, float* out);

/// validate_frame, its error prefixed with "`what` `index`: " (e.g. "reference frame 7: …").
void validate_numbered_frame(const FrameView& frame, size_t index, const char* what);

}  // namespace rarm
