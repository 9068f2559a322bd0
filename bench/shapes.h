// SPDX-License-Identifier: Apache-2.0
// The model configurations the benchmarks time, with synthetic weights (random weights time the same).
#pragma once

#include <string>
#include <vector>

#include "rarm/config.h"

namespace rarm::bench {

struct Shape {
  const char* name;
  int image_size, dim, layers, heads, mlp_dim;
};

// The project's CPU-sized model, DINOv3 ViT-S/16 at 224 and the paper's ViT-B/16 at 384; the temporal
// processor and comparator keep the defaults of ModelConfig (C 128, T 5, G 4).
inline const std::vector<Shape>& shapes() {
  static const std::vector<Shape> all = {{"rarm-tiny", 128, 192, 6, 3, 768},
                                         {"vits16", 224, 384, 12, 6, 1536},
                                         {"vitb16-384", 384, 768, 12, 12, 3072}};
  return all;
}

/// The shape called `name`; throws rarm::Error(kArgument) listing the known names otherwise.
const Shape& find_shape(const std::string& name);
ModelConfig config_of(const Shape& shape);
/// Multiply-adds ×2 of one frame through the ViT (patch embedding, every block), for GFLOP/s figures.
double encoder_flops(const ModelConfig& config);

}  // namespace rarm::bench
