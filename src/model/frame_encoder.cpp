// SPDX-License-Identifier: Apache-2.0
#include "model/frame_encoder.h"

#include "model/vit_encoder.h"
#include "util/check.h"

namespace rarm {

const std::vector<std::string>& frame_encoder_names() {
  static const std::vector<std::string> names = {"dinov3_vit"};
  return names;
}

std::unique_ptr<const FrameEncoder> make_frame_encoder(const ModelConfig& config, const ModelWeights& weights) {
  if (config.frame_encoder == "dinov3_vit") return std::make_unique<VitEncoder>(config, weights.encoder);
  fail(ErrorCode::kConfig, "rarm.config: 'frame_encoder' names '", config.frame_encoder,
       "', which this build has no encoder for");
}

}  // namespace rarm
