// SPDX-License-Identifier: Apache-2.0
#include "model/frame_encoder.h"

#include "model/vit_encoder.h"
#include "util/check.h"

namespace rarm {
namespace {

using EncoderFactory = std::unique_ptr<const FrameEncoder> (*)(const ModelConfig&, const ModelWeights&);

struct Architecture {
  std::string name;
  EncoderFactory make;
};

// The one list of architectures: the config's check and the factory both read it.
const std::vector<Architecture>& architectures() {
  static const std::vector<Architecture> list = {
      {"dinov3_vit",
       [](const ModelConfig& c, const ModelWeights& w) -> std::unique_ptr<const FrameEncoder> {
         return std::make_unique<VitEncoder>(c, w.encoder);
       }},
  };
  return list;
}

}  // namespace

const std::vector<std::string>& frame_encoder_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const Architecture& a : architectures()) out.push_back(a.name);
    return out;
  }();
  return names;
}

std::unique_ptr<const FrameEncoder> make_frame_encoder(const ModelConfig& config, const ModelWeights& weights) {
  for (const Architecture& a : architectures()) {
    if (a.name == config.frame_encoder) return a.make(config, weights);
  }
  // ModelConfig::validate refuses such a name, naming the architectures there are.
  fail(ErrorCode::kInternal, "frame encoder '", config.frame_encoder, "' of an unvalidated config");
}

}  // namespace rarm
