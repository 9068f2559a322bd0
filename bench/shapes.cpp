// SPDX-License-Identifier: Apache-2.0
#include "shapes.h"

#include "util/check.h"

namespace rarm::bench {

const Shape& find_shape(const std::string& name) {
  std::string known;
  for (const Shape& s : shapes()) {
    if (name == s.name) return s;
    known += std::string(known.empty() ? "" : ", ") + s.name;
  }
  fail(ErrorCode::kArgument, "unknown configuration '", name, "' (known: ", known, ")");
}

ModelConfig config_of(const Shape& shape) {
  ModelConfig config;
  config.image_size = shape.image_size;
  config.patch_size = 16;
  config.encoder_dim = shape.dim;
  config.encoder_layers = shape.layers;
  config.encoder_heads = shape.heads;
  config.encoder_mlp_dim = shape.mlp_dim;
  return config;
}

double encoder_flops(const ModelConfig& c) {
  const double tokens = c.prefix_tokens() + c.patch_count(), d = c.encoder_dim;
  const double patch_embed = 2.0 * c.patch_count() * 3.0 * c.patch_size * c.patch_size * d;
  const double projections = 2.0 * tokens * d * (4.0 * d + 2.0 * c.encoder_mlp_dim);
  const double attention = 4.0 * tokens * tokens * d;  // q·kᵀ and p·v over all heads
  return patch_embed + c.encoder_layers * (projections + attention);
}

}  // namespace rarm::bench
