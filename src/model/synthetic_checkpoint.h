// SPDX-License-Identifier: Apache-2.0
// Synthetic weights, bit-identical to tools/rarm_ref/synthetic.py (docs/checkpoint-format.md): for
// tests that need a model too large to commit, and for benchmarks (random weights time the same).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/safetensors.h"
#include "rarm/config.h"

namespace rarm {

std::vector<float> synthetic_tensor(const std::string& name, const std::vector<int64_t>& shape,
                                    uint64_t seed);

/// Writes a checkpoint of `config` with every tensor of its table (optional ones included) synthetic,
/// stored as `dtype`: F32 exactly, BF16 rounded to nearest even, F16 truncated (normal range only).
void write_synthetic_checkpoint(const std::string& path, const ModelConfig& config, uint64_t seed,
                                io::DType dtype = io::DType::kF32);

}  // namespace rarm
