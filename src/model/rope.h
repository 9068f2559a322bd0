// SPDX-License-Identifier: Apache-2.0
// Rotary position tables: DINOv3's axial 2D RoPE for patch tokens and the 1D temporal RoPE by frame index.
#pragma once

#include <vector>

#include "model/layers.h"
#include "rarm/config.h"

namespace rarm {

/// DINOv3's periods base^(4j/d_h), j < d_h/4, optionally rounded to bfloat16 like the official release.
std::vector<double> encoder_rope_periods(const ModelConfig& config);

/// 2D table for a grid_h × grid_w patch grid (row-major patches); coordinates are patch centres scaled to
/// (-1, 1) per axis. In each half of a head, the first d_h/4 dims turn with y, the next d_h/4 with x.
RopeTable encoder_rope_table(const ModelConfig& config, int grid_h, int grid_w);

/// 1D table over frame-major tokens: row t·tokens_per_frame + g rotates by frame t,
/// inv_freq_i = base^(−2i/d_h).
RopeTable temporal_rope_table(int head_dim, int frames, int tokens_per_frame, double base);

/// Round-to-nearest-even of an f32 to bfloat16 precision, returned as f32.
float round_to_bf16(float x);

}  // namespace rarm
